#!/usr/bin/env python3
"""Compare the outputs of two rodflow binaries on every shipped scenario.

Usage:

    .venv/bin/python scripts/compare_outputs.py OLD_BIN NEW_BIN \
        [--scenarios GLOB ...] [--out DIR] [--rtol R] [--atol A] [--cells N] \
        [--ignore-attribute NAME ...] [--ignore-dataset PATH ...] [--verbose]

For every scenario, both binaries run `rodflow steady SCEN -o FILE --force
--quiet` and `rodflow run SCEN -o FILE --force --quiet`, writing
DIR/old/<label>.steady.h5, DIR/new/<label>.steady.h5, ... .run.h5 (DIR
defaults to out/compare; <label> is the scenario's path below the scenario
directory, without `.json`). Then, per scenario and command:

- The exit codes must be equal, and so must stderr (with the output path
  replaced by a placeholder). A scenario may legitimately end with exit
  code 3 (a diagnosis: no steady flow exists), and a homogeneous scene
  refuses `steady` with exit code 2: the same code and message from both
  binaries is then the expected behaviour.
- Where both wrote a file: the same groups and datasets, the same attributes
  on each, the same shapes, dtypes and maxshapes; string attributes and
  integer data equal; every float dataset and attribute equal within
  |old - new| <= atol + rtol * max(|old|, |new|), NaN equal to NaN. The
  default tolerance is zero: exact equality (the steady solver and the
  transient driver are deterministic, so the same code gives the same bits).
  For floats the largest absolute and relative differences are reported.
- The attributes in IGNORED_ATTRIBUTES (and datasets in IGNORED_DATASETS)
  below differ between two runs of the same binary and are not compared;
  --ignore-attribute / --ignore-dataset add more.

One line per scenario and command: `same`; `same to tolerance` with the worst
difference found within it; or `DIFFERENT` with the worst differences
(datasets named; --verbose lists all of them below the line). The exit code
is 1 if anything differs beyond the tolerance, 2 for a usage error, else 0.

Scenarios: --scenarios takes glob patterns (`**` recurses; relative patterns
are relative to the current directory); the default is every
scenarios/**/*.json of this checkout. A JSON file is a scenario if it is an
object with `geometry` and `grains` and without the sweep keys `base` and
`vary`; other files (sweeps, fit files, anything else) are listed as skipped.
--cells N runs a copy of each scenario with `numerics.cells = N` (not for
homogeneous scenes, which have no grid), written to DIR/scenarios/, for a
quick check.

scripts/compare-revisions.sh BASE_REV builds both binaries and runs this;
scripts/paired_timing.py times two binaries on one scenario.
"""

import argparse
import dataclasses
import glob
import json
import math
import os
import pathlib
import subprocess
import sys
import time

import h5py
import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
SCENARIO_DIR = REPO / "scenarios"

# Attributes (by name, on any group or dataset) that differ between two runs
# of the same binary and so between any two builds. Found by running every
# shipped scenario twice with one binary (f3ed862) and diffing the files:
# this is the only one. (`rodflow_version` is CARGO_PKG_VERSION, no git
# revision, so it is compared: a version bump is reported.)
IGNORED_ATTRIBUTES = {
    "wall_time_s": "root attribute of a `rodflow run` file: the wall time of the run (s)",
}

# Datasets (by full path) not compared. None: at f3ed862 no dataset holds a
# wall time or other per-run data (/transient/steps/time is simulated time).
IGNORED_DATASETS = {}

# How many of the worst differences go on a scenario's line.
WORST_ON_LINE = 3


# ---------------------------------------------------------------------------
# Comparing two files


@dataclasses.dataclass
class Difference:
    """One difference between two files."""

    name: str  # dataset path, or PATH@ATTRIBUTE for an attribute
    what: str  # human-readable description
    max_abs: float = math.inf  # largest absolute difference (inf: structural)
    max_rel: float = math.inf  # largest relative difference
    beyond: bool = True  # beyond the tolerance?

    def __str__(self):
        return f"{self.name}: {self.what}"


@dataclasses.dataclass
class Comparison:
    """The result of comparing two files (or two runs)."""

    differences: list = dataclasses.field(default_factory=list)

    @property
    def beyond(self):
        """The differences beyond the tolerance, worst first."""
        return worst_first([d for d in self.differences if d.beyond])

    @property
    def within(self):
        """The non-zero differences within the tolerance, worst first."""
        return worst_first([d for d in self.differences if not d.beyond])

    @property
    def same(self):
        return not self.beyond

    def add(self, name, what, **kw):
        self.differences.append(Difference(name, what, **kw))

    def verdict(self):
        """`same`, `same to tolerance (...)` or `DIFFERENT: ...`."""
        if self.beyond:
            worst = self.beyond
            more = f"; +{len(worst) - WORST_ON_LINE} more" if len(worst) > WORST_ON_LINE else ""
            return "DIFFERENT: " + "; ".join(map(str, worst[:WORST_ON_LINE])) + more
        if self.within:
            w = self.within[0]
            return f"same to tolerance (worst {w}; {len(self.within)} not bit-equal)"
        return "same"


def worst_first(differences):
    """Structural differences first, then by relative, then absolute size."""
    return sorted(differences, key=lambda d: (-d.max_rel, -d.max_abs, d.name))


def compare_values(name, old, new, rtol, atol, result):
    """Compare two values (numpy arrays, scalars or strings) into `result`."""
    if isinstance(old, (str, bytes)) or isinstance(new, (str, bytes)):
        if old != new:
            result.add(name, f"{short(old)!r} vs {short(new)!r}")
        return
    if isinstance(old, h5py.Empty) or isinstance(new, h5py.Empty):
        if not (isinstance(old, h5py.Empty) and isinstance(new, h5py.Empty)):
            result.add(name, "empty vs non-empty")
        return
    a, b = np.asarray(old), np.asarray(new)
    if a.shape != b.shape:
        result.add(name, f"shape {a.shape} vs {b.shape}")
        return
    if a.dtype.kind in "fc" and b.dtype.kind in "fc":
        compare_floats(name, a, b, rtol, atol, result)
    elif a.dtype.kind in "iub" and b.dtype.kind in "iub":
        unequal = a != b
        if unequal.any():
            d = np.abs(a.astype(np.float64) - b.astype(np.float64))
            scale = np.maximum(np.abs(a.astype(np.float64)), np.abs(b.astype(np.float64)))
            result.add(
                name,
                f"{int(unequal.sum())} of {a.size} integers differ (max abs {d.max():.6g}"
                + (f", e.g. {a.flat[np.argmax(unequal)]} vs {b.flat[np.argmax(unequal)]})"),
                max_abs=float(d.max()),
                max_rel=float((d / scale)[unequal].max()),
            )
    else:
        # Strings, compound or other data: exact equality.
        if a.dtype.kind == "O" or b.dtype.kind == "O":
            equal = a.shape == b.shape and all(x == y for x, y in zip(a.flat, b.flat))
        else:
            equal = a.dtype == b.dtype and a.tobytes() == b.tobytes()
        if not equal:
            result.add(name, f"{a.dtype} data differ")


def compare_floats(name, a, b, rtol, atol, result):
    """Floats: NaN equals NaN; max abs and max rel difference; tolerance."""
    a = a.astype(np.complex128 if "c" in a.dtype.kind + b.dtype.kind else np.float64)
    b = b.astype(a.dtype)
    equal = (a == b) | (np.isnan(a) & np.isnan(b))
    if equal.all():
        return
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        d = np.abs(a - b)
        scale = np.maximum(np.abs(a), np.abs(b))
        rel = d / scale
        # NaN against a number, or inf against anything else: infinite.
        d = np.where(np.isnan(d), np.inf, d)
        rel = np.where(np.isnan(rel), np.inf, rel)
        d, rel = np.where(equal, 0.0, d), np.where(equal, 0.0, rel)
        ok = equal | (np.isfinite(d) & (d <= atol + rtol * scale))
    count = int((~equal).sum())
    nan_mismatch = int((np.isnan(a) != np.isnan(b)).sum())
    worst = np.unravel_index(int(np.argmax(rel)), a.shape) if a.ndim else ()
    at = f" at {list(map(int, worst))}" if a.ndim else ""
    what = (
        f"max abs {d.max():.3g}, max rel {rel.max():.3g}{at} "
        f"({count} of {a.size} values differ"
        + (f", {nan_mismatch} NaN against a number" if nan_mismatch else "")
        + ")"
    )
    result.add(name, what, max_abs=float(d.max()), max_rel=float(rel.max()), beyond=not bool(ok.all()))


def short(s, n=120):
    """A string shortened for a report line."""
    s = s.decode("utf-8", "replace") if isinstance(s, bytes) else str(s)
    return s if len(s) <= n else s[: n - 3] + "..."


def type_signature(dtype):
    """A dtype as compared between files (h5py's vlen strings are `O`)."""
    info = h5py.check_string_dtype(dtype)
    if info is not None:
        return f"string({info.encoding}, {'vlen' if info.length is None else info.length})"
    return str(dtype)


def objects(f):
    """{path: h5py object} of every group and dataset, the root included."""
    found = {"/": f}

    def visit(name, obj):
        found["/" + name] = obj  # (returning None: visititems goes on)

    f.visititems(visit)
    return found


def dereferenced(value, f):
    """`value` with every HDF5 object reference replaced by the path it points
    to: references (DIMENSION_LIST, REFERENCE_LIST of dimension scales) hold
    file addresses, which differ between two files of the same content."""
    if isinstance(value, h5py.Reference):
        return f[value].name if value else None
    if isinstance(value, np.ndarray):
        if value.dtype.names:
            return [tuple(dereferenced(x, f) for x in row) for row in value.tolist()]
        if value.dtype.kind == "O":
            return [dereferenced(x, f) for x in value.tolist()]
        return value
    if isinstance(value, (list, tuple)):
        return [dereferenced(x, f) for x in value]
    return value


def holds_references(dtype):
    """Whether a dtype holds object references (directly, in a vlen or a compound)."""
    if not isinstance(dtype, np.dtype):
        return False  # the base type of a vlen string
    if dtype.names:
        return any(holds_references(dtype.fields[n][0]) for n in dtype.names)
    return h5py.check_dtype(ref=dtype) is not None or (
        h5py.check_dtype(vlen=dtype) is not None and holds_references(h5py.check_dtype(vlen=dtype))
    )


def compare_attributes(path, old, new, rtol, atol, ignore, result):
    where = "" if path == "/" else path
    names_old, names_new = set(old.attrs), set(new.attrs)
    for name in sorted(names_old ^ names_new):
        if name not in ignore:
            side = "old" if name in names_old else "new"
            result.add(f"{where}@{name}", f"attribute only in {side}")
    for name in sorted(names_old & names_new):
        if name in ignore:
            continue
        t_old = type_signature(old.attrs.get_id(name).dtype)
        t_new = type_signature(new.attrs.get_id(name).dtype)
        if t_old != t_new:
            result.add(f"{where}@{name}", f"type {t_old} vs {t_new}")
            continue
        if holds_references(old.attrs.get_id(name).dtype):
            a, b = dereferenced(old.attrs[name], old.file), dereferenced(new.attrs[name], new.file)
            if repr(a) != repr(b):
                result.add(f"{where}@{name}", f"references {short(repr(a))} vs {short(repr(b))}")
            continue
        compare_values(f"{where}@{name}", old.attrs[name], new.attrs[name], rtol, atol, result)


def compare_files(old_path, new_path, rtol=0.0, atol=0.0, ignore_attributes=None, ignore_datasets=None):
    """Compare two HDF5 files: structure, attributes and data.

    Returns a Comparison; its `same` is False if anything differs beyond
    |old - new| <= atol + rtol * max(|old|, |new|) (NaN equals NaN).
    """
    ignore_attributes = set(IGNORED_ATTRIBUTES if ignore_attributes is None else ignore_attributes)
    ignore_datasets = set(IGNORED_DATASETS if ignore_datasets is None else ignore_datasets)
    result = Comparison()
    with h5py.File(old_path, "r") as fo, h5py.File(new_path, "r") as fn:
        old, new = objects(fo), objects(fn)
        for path in sorted(set(old) ^ set(new)):
            if path not in ignore_datasets:
                result.add(path, f"only in {'old' if path in old else 'new'}")
        for path in sorted(set(old) & set(new)):
            o, n = old[path], new[path]
            if type(o) is not type(n):
                result.add(path, f"{type(o).__name__} vs {type(n).__name__}")
                continue
            compare_attributes(path, o, n, rtol, atol, ignore_attributes, result)
            if not isinstance(o, h5py.Dataset) or path in ignore_datasets:
                continue
            if type_signature(o.dtype) != type_signature(n.dtype):
                result.add(path, f"dtype {type_signature(o.dtype)} vs {type_signature(n.dtype)}")
                continue
            if o.shape != n.shape:
                result.add(path, f"shape {o.shape} vs {n.shape}")
                continue
            if o.maxshape != n.maxshape:
                result.add(path, f"maxshape {o.maxshape} vs {n.maxshape}")
            compare_values(path, o[()], n[()], rtol, atol, result)
    return result


# ---------------------------------------------------------------------------
# Running the binaries


@dataclasses.dataclass
class Run:
    code: int
    stderr: str
    seconds: float
    output: pathlib.Path
    wrote: bool


def run_binary(binary, command, scenario, output, timeout):
    """`BINARY COMMAND SCENARIO -o OUTPUT --force --quiet`, from a clean slate."""
    output.parent.mkdir(parents=True, exist_ok=True)
    for stale in [output, *output.parent.glob(output.name + "*.tmp")]:
        stale.unlink(missing_ok=True)
    # No test hooks (RODFLOW_STOP_AFTER_SNAPSHOTS) from the caller's environment.
    env = {k: v for k, v in os.environ.items() if not k.startswith("RODFLOW_")}
    cmd = [str(binary), command, str(scenario), "-o", str(output), "--force", "--quiet"]
    start = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, stdin=subprocess.DEVNULL)
        code, stderr = p.returncode, p.stderr
    except subprocess.TimeoutExpired as e:
        code = "timeout"
        stderr = (e.stderr or b"").decode("utf-8", "replace") if isinstance(e.stderr, bytes) else (e.stderr or "")
    seconds = time.perf_counter() - start
    # The output paths differ between the two binaries; nothing else may.
    stderr = stderr.replace(str(output), "<OUT.h5>").replace(str(output.parent), "<OUTDIR>")
    return Run(code, stderr.strip(), seconds, output, output.exists())


def compare_runs(old, new, rtol, atol, ignore_attributes, ignore_datasets):
    """Compare the exit codes, stderr and output files of two runs."""
    result = Comparison()
    if old.code != new.code:
        result.add("exit code", f"{old.code} vs {new.code} (stderr {last_line(old.stderr)!r} vs {last_line(new.stderr)!r})")
        return result
    if old.stderr != new.stderr:
        result.add("stderr", f"{short(old.stderr, 200)!r} vs {short(new.stderr, 200)!r}")
    if old.wrote != new.wrote:
        result.add("output file", f"written by {'old' if old.wrote else 'new'} only")
    elif old.wrote:
        try:
            result.differences += compare_files(
                old.output, new.output, rtol, atol, ignore_attributes, ignore_datasets
            ).differences
        except OSError as e:
            result.add("output file", f"unreadable: {e}")
    elif old.code == 0:
        result.add("output file", "exit code 0 but no file from either binary")
    return result


def last_line(stderr):
    """The last line of stderr, where rodflow says why it stopped."""
    return short(stderr.splitlines()[-1], 160) if stderr else ""


def verdict_line(label, command, old, new, result, width):
    v = result.verdict()
    if old.code != 0 and old.code == new.code and result.same:
        v += f" (both exit {old.code}: {last_line(old.stderr)})"
    return f"{label:<{width}} {command:<6} {v}  [old {old.seconds:.2f} s, new {new.seconds:.2f} s]"


# ---------------------------------------------------------------------------
# Finding the scenarios


def classify(path):
    """None for a scenario, else why the file is skipped."""
    try:
        data = json.loads(pathlib.Path(path).read_text())
    except (OSError, ValueError) as e:
        return f"not readable JSON ({e})"
    if not isinstance(data, dict):
        return "not a JSON object"
    if "base" in data or "vary" in data:
        return "sweep file (top-level base/vary)"
    if "geometry" not in data or "grains" not in data:
        return "not a scenario (no top-level geometry and grains)"
    return None


def find_scenarios(patterns):
    """(scenarios, skipped): sorted scenario paths, and [(path, reason)]."""
    paths = set()
    for pattern in patterns:
        matched = glob.glob(pattern, recursive=True)
        if not matched:
            raise SystemExit(f"compare_outputs: no file matches {pattern!r}")
        paths.update(pathlib.Path(p).resolve() for p in matched if os.path.isfile(p))
    scenarios, skipped = [], []
    for path in sorted(paths):
        reason = classify(path)
        (skipped.append((path, reason)) if reason else scenarios.append(path))
    return scenarios, skipped


def labels(paths):
    """Short unique names: the path below the scenario directory (or below
    the scenarios' common directory), without `.json`."""
    if not paths:
        return []
    root = SCENARIO_DIR if all(SCENARIO_DIR in p.parents for p in paths) else None
    if root is None:
        root = pathlib.Path(os.path.commonpath([p.parent for p in paths]))
    return [str(p.relative_to(root).with_suffix("")) for p in paths]


def with_cells(scenario, label, cells, out):
    """A copy of the scenario with numerics.cells = cells (homogeneous scenes,
    which have no grid, are used as they are)."""
    data = json.loads(scenario.read_text())
    if data.get("geometry", {}).get("kind") == "homogeneous":
        return scenario
    data.setdefault("numerics", {})["cells"] = cells
    copy = out / "scenarios" / (label + ".json")
    copy.parent.mkdir(parents=True, exist_ok=True)
    copy.write_text(json.dumps(data, indent=2) + "\n")
    return copy


def display(path):
    try:
        return str(path.relative_to(REPO))
    except ValueError:
        return str(path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old", type=pathlib.Path, help="the old rodflow binary")
    ap.add_argument("new", type=pathlib.Path, help="the new rodflow binary")
    ap.add_argument("--scenarios", nargs="+", metavar="GLOB", default=[str(SCENARIO_DIR / "**" / "*.json")])
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/compare"), help="output directory")
    ap.add_argument("--rtol", type=float, default=0.0, help="relative tolerance (default 0)")
    ap.add_argument("--atol", type=float, default=0.0, help="absolute tolerance (default 0)")
    ap.add_argument("--cells", type=int, help="run copies of the scenarios with numerics.cells = N")
    ap.add_argument("--commands", nargs="+", choices=["steady", "run"], default=["steady", "run"])
    ap.add_argument("--ignore-attribute", action="append", default=[], metavar="NAME")
    ap.add_argument("--ignore-dataset", action="append", default=[], metavar="PATH")
    ap.add_argument("--timeout", type=float, default=1800, help="seconds per run (default 1800)")
    ap.add_argument("-v", "--verbose", action="store_true", help="list every difference")
    args = ap.parse_args(argv)
    for b in (args.old, args.new):
        if not (b.is_file() and os.access(b, os.X_OK)):
            ap.error(f"{b}: not an executable file")
    if args.rtol < 0 or args.atol < 0:
        ap.error("tolerances must be >= 0")
    ignore_attributes = {**IGNORED_ATTRIBUTES, **{n: "--ignore-attribute" for n in args.ignore_attribute}}
    ignore_datasets = {**IGNORED_DATASETS, **{n: "--ignore-dataset" for n in args.ignore_dataset}}

    out = args.out.resolve()
    scenarios, skipped = find_scenarios(args.scenarios)
    names = labels(scenarios)
    old_bin, new_bin = args.old.resolve(), args.new.resolve()
    print(f"old: {old_bin}\nnew: {new_bin}")
    print(f"tolerance: |old - new| <= {args.atol:g} + {args.rtol:g} * max(|old|, |new|); output in {out}")
    print("not compared: " + "; ".join(f"@{k}: {v}" for k, v in ignore_attributes.items())
          + "".join(f"; {k}: {v}" for k, v in ignore_datasets.items()))
    for path, reason in skipped:
        print(f"skipped {display(path)}: {reason}")
    print(f"{len(scenarios)} scenarios x {len(args.commands)} commands" + (f", at {args.cells} cells" if args.cells else ""))
    sys.stdout.flush()

    width = max((len(n) for n in names), default=10)
    start = time.perf_counter()
    counts = {"same": 0, "tolerance": 0, "different": 0}
    for scenario, label in zip(scenarios, names):
        if args.cells:
            scenario = with_cells(scenario, label, args.cells, out)
        for command in args.commands:
            runs = [
                run_binary(binary, command, scenario, out / side / f"{label}.{command}.h5", args.timeout)
                for binary, side in ((old_bin, "old"), (new_bin, "new"))
            ]
            result = compare_runs(*runs, args.rtol, args.atol, ignore_attributes, ignore_datasets)
            print(verdict_line(label, command, *runs, result, width))
            if args.verbose:
                for d in worst_first(result.differences):
                    print(f"    {'beyond' if d.beyond else 'within'}: {d}")
            sys.stdout.flush()
            counts["different" if not result.same else "tolerance" if result.within else "same"] += 1
    total = time.perf_counter() - start
    print(
        f"{counts['same']} same, {counts['tolerance']} same to tolerance, {counts['different']} different"
        f" ({len(scenarios)} scenarios, {len(skipped)} files skipped) in {total:.1f} s"
    )
    return 1 if counts["different"] else 0


if __name__ == "__main__":
    sys.exit(main())
