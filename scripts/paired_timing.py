#!/usr/bin/env python3
"""Paired wall-time comparison of two rodflow binaries on one scenario.

Usage:

    python3 scripts/paired_timing.py OLD_BIN NEW_BIN SCENARIO \
        [--command steady|run] [--rounds N] [--warmup K] [--max-ratio R] [--verbose]

Times whole processes (`BIN COMMAND SCENARIO -o FILE --force --quiet`,
time.perf_counter around subprocess.run, so start-up and writing the HDF5
file are included) in N paired rounds (default 11). The order alternates,
old-new, new-old, old-new, ..., so that a drift of the shared host (another
build starting, a frequency change) hits both binaries alike, and each
round's ratio new/old compares two runs taken back to back. Before the
rounds, each binary runs K times untimed (default 1) to warm the page cache.

Reports the median (and min, max) wall time of each binary, and the median
of the per-round ratios new/old with their min and max: a median ratio near
1 whose min-max range spans 1 is no change beyond the host's noise. Every
run must exit with the same code (a diagnosis, exit 3, is timed too, with a
warning). With --max-ratio R the exit code is 1 if the median ratio exceeds
R. Needs only the standard library.

scripts/compare_outputs.py checks that the two binaries give the same results.
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time


def timed_run(binary, command, scenario, output):
    """Wall time (s) and exit code of one whole process."""
    cmd = [str(binary), command, str(scenario), "-o", str(output), "--force", "--quiet"]
    env = {k: v for k, v in os.environ.items() if not k.startswith("RODFLOW_")}
    start = time.perf_counter()
    p = subprocess.run(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    seconds = time.perf_counter() - start
    return seconds, p.returncode, p.stderr.decode("utf-8", "replace").strip()


def order(k):
    """The binaries of round k: old first in even rounds, new first in odd ones."""
    return ("old", "new") if k % 2 == 0 else ("new", "old")


def fmt(seconds):
    return f"{seconds * 1e3:.2f} ms" if seconds < 10 else f"{seconds:.2f} s"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old", type=pathlib.Path, help="the old rodflow binary")
    ap.add_argument("new", type=pathlib.Path, help="the new rodflow binary")
    ap.add_argument("scenario", type=pathlib.Path, help="scenario file")
    ap.add_argument("--command", choices=["steady", "run"], default="steady")
    ap.add_argument("--rounds", type=int, default=11, help="paired rounds (default 11)")
    ap.add_argument("--warmup", type=int, default=1, help="untimed runs of each binary first (default 1)")
    ap.add_argument("--max-ratio", type=float, help="exit 1 if the median ratio new/old exceeds this")
    ap.add_argument("-v", "--verbose", action="store_true", help="print every round")
    args = ap.parse_args(argv)
    binaries = {"old": args.old.resolve(), "new": args.new.resolve()}
    for b in binaries.values():
        if not (b.is_file() and os.access(b, os.X_OK)):
            ap.error(f"{b}: not an executable file")
    if not args.scenario.is_file():
        ap.error(f"{args.scenario}: no such file")
    if args.rounds < 1 or args.warmup < 0:
        ap.error("--rounds must be >= 1 and --warmup >= 0")

    times = {"old": [], "new": []}
    ratios = []
    codes = set()
    with tempfile.TemporaryDirectory(prefix="rodflow-timing-") as tmp:
        outputs = {side: pathlib.Path(tmp) / f"{side}.h5" for side in binaries}

        def run(side):
            seconds, code, stderr = timed_run(binaries[side], args.command, args.scenario, outputs[side])
            codes.add(code)
            if code not in (0, 3):
                sys.exit(f"paired_timing: {side} binary exited with {code}: {stderr}")
            return seconds

        for _ in range(args.warmup):
            for side in ("old", "new"):
                run(side)
        for k in range(args.rounds):
            pair = {side: run(side) for side in order(k)}
            for side, seconds in pair.items():
                times[side].append(seconds)
            ratios.append(pair["new"] / pair["old"])
            if args.verbose:
                print(f"round {k + 1:3d} ({'-'.join(order(k))}): old {fmt(pair['old'])}, "
                      f"new {fmt(pair['new'])}, new/old {ratios[-1]:.3f}")
    if len(codes) > 1:
        sys.exit(f"paired_timing: the runs exited with different codes {sorted(codes)}")
    if codes != {0}:
        print(f"warning: every run exited with {codes.pop()} (a diagnosis)", file=sys.stderr)

    print(f"rodflow {args.command} {args.scenario}: {args.rounds} paired rounds, "
          f"alternating order, {args.warmup} warm-up run(s) of each")
    for side in ("old", "new"):
        t = times[side]
        print(f"{side}: median {fmt(statistics.median(t))} (min {fmt(min(t))}, max {fmt(max(t))})  {binaries[side]}")
    median = statistics.median(ratios)
    print(f"new/old per round: median {median:.3f} (min {min(ratios):.3f}, max {max(ratios):.3f})")
    if args.max_ratio is not None and median > args.max_ratio:
        print(f"median ratio {median:.3f} exceeds --max-ratio {args.max_ratio}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
