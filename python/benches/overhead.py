"""The cost of calling rodflow from Python (docs/python.md, "Cost").

1. Per-call overhead: `rodflow.steady` (as an xarray Dataset, and as a
   dict of arrays) against the same steady request in Rust alone, timed in
   the same process (`rodflow._core._time_steady`), in paired rounds; the
   paper case at 400 cells, with and without the error estimate. Rust alone
   is the solve, and the solve with the description of the result (the
   file's layout with its orientation measures, which the CLI's writer
   computes too); the binding's own cost is the call against the latter.
2. Throughput of a threaded scan: 16 values of `orientation.alpha_bar`,
   serial calls against a ThreadPoolExecutor with as many threads as cores.

Medians over the rounds; ratios are medians of the per-round ratios.
Run: .venv/bin/python python/benches/overhead.py [--rounds N]
"""

import argparse
import concurrent.futures
import os
import pathlib
import statistics
import subprocess
import time

import rodflow
from rodflow import _core

REPO = pathlib.Path(__file__).resolve().parents[2]
CASE = REPO / "scenarios" / "paper" / "alpha-0.01_nu-0.05.json"


def timed(f, *args, **kwargs):
    start = time.perf_counter()
    f(*args, **kwargs)
    return time.perf_counter() - start


def overhead(scenario, rounds, repeats, error_estimate):
    solve, rust, xr_ratio, dict_ratio, xr_t, dict_t = [], [], [], [], [], []
    for _ in range(rounds):
        solve.append(statistics.median(_core._time_steady(scenario, repeats, error_estimate=error_estimate)))
        r = statistics.median(
            _core._time_steady(scenario, repeats, error_estimate=error_estimate, describe=True)
        )
        x = statistics.median(
            timed(rodflow.steady, scenario, error_estimate=error_estimate) for _ in range(repeats)
        )
        d = statistics.median(
            timed(rodflow.steady, scenario, error_estimate=error_estimate, xarray=False)
            for _ in range(repeats)
        )
        rust.append(r)
        xr_t.append(x)
        dict_t.append(d)
        xr_ratio.append(x / r)
        dict_ratio.append(d / r)
    m = statistics.median
    return m(solve), m(rust), m(xr_t), m(dict_t), m(xr_ratio), m(dict_ratio)


def scan(base, threads, rounds, use_xarray):
    cases = [base.with_values({"orientation.alpha_bar": 0.001 + 0.0006 * k}) for k in range(16)]
    serial, pooled, speedup = [], [], []

    def solve(c):
        return rodflow.steady(c, xarray=use_xarray)

    for _ in range(rounds):
        s = timed(lambda: [solve(c) for c in cases])
        with concurrent.futures.ThreadPoolExecutor(threads) as pool:
            p = timed(lambda: list(pool.map(solve, cases)))
        serial.append(s)
        pooled.append(p)
        speedup.append(s / p)
    m = statistics.median
    return len(cases), m(serial), m(pooled), m(speedup)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=9)
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    revision = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    base = rodflow.Scenario.from_file(CASE)
    print(f"# rodflow Python overhead, revision {revision}, {os.cpu_count()} cores")
    print(f"# {args.rounds} paired rounds of {args.repeats} calls; paper case, 400 cells")
    print(
        "| request | Rust solve (ms) | Rust solve + description (ms) | rodflow.steady → dict (ms) "
        "| ratio | → Dataset (ms) | ratio |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for estimate in (True, False):
        sv, r, x, d, xr_ratio, dict_ratio = overhead(base, args.rounds, args.repeats, estimate)
        label = "steady + error estimate" if estimate else "steady, no estimate"
        print(
            f"| {label} | {sv * 1e3:.3f} | {r * 1e3:.3f} | {d * 1e3:.3f} | {dict_ratio:.3f} "
            f"| {x * 1e3:.3f} | {xr_ratio:.3f} |"
        )
    threads = os.cpu_count() or 1
    print()
    print(f"| scan of 16 cases (alpha_bar 0.001…0.01) | serial (s) | {threads} threads (s) | speedup | cases/s threaded |")
    print("| --- | --- | --- | --- | --- |")
    for use_xarray in (True, False):
        n, s, p, speedup = scan(base, threads, args.rounds, use_xarray)
        label = "→ Dataset" if use_xarray else "→ dict"
        print(f"| {label} | {s:.3f} | {p:.3f} | {speedup:.2f} | {n / p:.0f} |")


if __name__ == "__main__":
    main()
