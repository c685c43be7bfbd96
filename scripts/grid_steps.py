#!/usr/bin/env python3
"""Steps and wall time of `rodflow run` from rest over grids.

For every shipped paper, paper-dense and scene scenario, run it at each
grid size (numerics.cells) with the given binary and print one Markdown row:
the steps, the wall time of the integration (the file's `wall_time_s`), the
ratio of steps to those at 400 cells, and the distance of the end state
from the steady solver's `/steady` (max |ΔA| and max |Δv| / max |v|).

    .venv/bin/python scripts/grid_steps.py target/release/rodflow [--cells 100,400,1600,4000]
        [--only SUBSTRING] [--skip SUBSTRING,...]

The revision of the binary is printed first; the table is what
docs/hard-cases.md quotes.
"""

import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

import h5py
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
GROUPS = ["paper", "paper-dense", "scenes"]


def run(binary, scenario, cells, workdir):
    spec = json.loads(scenario.read_text())
    homogeneous = spec.get("geometry", {}).get("kind") == "homogeneous"
    if not homogeneous:
        spec.setdefault("numerics", {})["cells"] = cells
    path = workdir / f"{scenario.stem}-{cells}.json"
    path.write_text(json.dumps(spec))
    out = workdir / f"{scenario.stem}-{cells}.h5"
    proc = subprocess.run(
        [binary, "run", str(path), "-o", str(out), "--force", "--quiet"],
        capture_output=True,
        text=True,
    )
    row = {"exit": proc.returncode, "stderr": proc.stderr.strip()}
    if not out.exists():
        return row
    with h5py.File(out, "r") as f:
        row["status"] = f.attrs["status"]
        row["steps"] = int(f.attrs.get("steps", -1))
        row["wall_s"] = float(f.attrs.get("wall_time_s", float("nan")))
        if "steady" in f and "A" in f["steady"]:
            a_end = f["transient/A"][-1]
            row["dA"] = float(np.max(np.abs(a_end - f["steady/A"][...])))
            if "v" in f["steady"]:
                v = f["steady/v"][...]
                scale = max(np.max(np.abs(v)), 1e-300)
                row["dv"] = float(np.max(np.abs(f["transient/v"][-1] - v)) / scale)
    out.unlink()
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary")
    parser.add_argument("--cells", default="100,400,1600,4000")
    parser.add_argument("--only", default="", help="substring of the scenario paths to keep")
    parser.add_argument(
        "--skip", default="", help="comma-separated substrings of the scenario paths to leave out"
    )
    args = parser.parse_args()
    grids = [int(c) for c in args.cells.split(",")]
    version = subprocess.run([args.binary, "--version"], capture_output=True, text=True)
    revision = subprocess.run(
        ["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True, text=True
    )
    print(f"binary: {version.stdout.strip()}, tree at {revision.stdout.strip()}")
    header = " | ".join(f"{c} cells" for c in grids)
    print(f"| scenario | {header} | max steps / steps at 400 | end vs steady (ΔA, Δv/v) |")
    print("|---" * (len(grids) + 3) + "|")
    with tempfile.TemporaryDirectory() as tmp:
        workdir = pathlib.Path(tmp)
        for group in GROUPS:
            for scenario in sorted((ROOT / "scenarios" / group).glob("*.json")):
                name = f"{group}/{scenario.stem}"
                if args.only and args.only not in name:
                    continue
                if any(part and part in name for part in args.skip.split(",")):
                    continue
                rows = {c: run(args.binary, scenario, c, workdir) for c in grids}
                cells = []
                for c in grids:
                    r = rows[c]
                    if "steps" in r:
                        cells.append(f"{r['steps']} ({r['wall_s']:.2f} s, {r['status']})")
                    else:
                        cells.append(f"exit {r['exit']}: {r['stderr'][:60]}")
                base = rows.get(400, {}).get("steps")
                worst = max((r.get("steps", 0) for r in rows.values()), default=0)
                ratio = f"{worst / base:.2f}" if base else "—"
                da = max((r.get("dA", 0.0) for r in rows.values()), default=0.0)
                dv = max((r.get("dv", 0.0) for r in rows.values()), default=0.0)
                print(f"| {name} | {' | '.join(cells)} | {ratio} | {da:.1e}, {dv:.1e} |")
                sys.stdout.flush()


if __name__ == "__main__":
    main()
