#!/usr/bin/env python3
"""Estimated against true discretisation errors of `rodflow steady`.

For each shipped paper and paper-dense scenario (and the layer scenes), solve
it on its own grid with the error estimate (attributes `<name>_error` of
`/steady`) and on a reference grid (default 6400 cells), and print one
Markdown row per headline number: the value, the estimated error, the true
error `Q_N − Q_ref` and their ratio. docs/accuracy.md quotes the table.

    .venv/bin/python scripts/error_estimates.py target/release/rodflow [--reference 6400]
"""

import argparse
import json
import pathlib
import subprocess
import tempfile

import h5py

ROOT = pathlib.Path(__file__).resolve().parent.parent
NAMES = ["surface_velocity_m_s", "top_shear_stress_pa", "top_wall_velocity_m_s", "bed_a3", "theta_max_deg"]


def peak(y, theta):
    """The θ peak between the nodes, as rodflow's theta_peak_between_nodes."""
    finite = [(t, i) for i, t in enumerate(theta) if t == t]
    t1, k = max(finite, key=lambda p: (p[0], p[1]))
    if k == 0 or k + 1 >= len(theta) or theta[k - 1] != theta[k - 1] or theta[k + 1] != theta[k + 1]:
        return t1
    (y0, y1, y2), (t0, t2) = y[k - 1 : k + 2], (theta[k - 1], theta[k + 1])
    d01, d12 = (t1 - t0) / (y1 - y0), (t2 - t1) / (y2 - y1)
    c = (d12 - d01) / (y2 - y0)
    if c >= 0:
        return t1
    b = d01 + c * (y1 - y0)
    return t1 - b * b / (4 * c)


def solve(binary, spec, cells, path, estimate):
    spec = json.loads(json.dumps(spec))
    if cells is not None:
        spec.setdefault("numerics", {})["cells"] = cells
    scenario = path.with_suffix(".json")
    scenario.write_text(json.dumps(spec))
    args = [binary, "steady", str(scenario), "-o", str(path), "--force", "--quiet"]
    if not estimate:
        args.append("--no-error-estimate")
    subprocess.run(args, check=True)
    with h5py.File(path, "r") as f:
        attrs = dict(f["steady"].attrs)
        cells = len(f["steady/y"]) - 1
    return attrs, cells


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary")
    parser.add_argument("--reference", type=int, default=6400)
    parser.add_argument("--cells", type=int, default=None, help="grid of the estimate (default: the scenario's)")
    args = parser.parse_args()
    revision = subprocess.run(
        ["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True, text=True
    ).stdout.strip()
    print(f"tree at {revision}; reference grid {args.reference} cells")
    print("| scenario | cells | quantity | value | estimated error | true error | estimated / true |")
    print("|---|---|---|---|---|---|---|")
    worst = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        files = []
        for group in ["paper", "paper-dense", "scenes"]:
            files += sorted((ROOT / "scenarios" / group).glob("*.json"))
        for scenario in files:
            spec = json.loads(scenario.read_text())
            if spec.get("geometry", {}).get("kind") == "homogeneous":
                continue
            name = f"{scenario.parent.name}/{scenario.stem}"
            est, cells = solve(args.binary, spec, args.cells, tmp / "fine.h5", True)
            ref, _ = solve(args.binary, spec, args.reference, tmp / "ref.h5", False)
            for q in NAMES:
                if f"{q}_error" not in est:
                    continue
                value, error = est[q], est[f"{q}_error"]
                reference = ref.get(q)
                if reference is None:
                    # The reference file has no estimate: its headline from the profiles.
                    with h5py.File(tmp / "ref.h5", "r") as f:
                        s = f["steady"]
                        reference = {
                            "surface_velocity_m_s": lambda: s["v"][-1],
                            "top_wall_velocity_m_s": lambda: s["v"][-1],
                            "top_shear_stress_pa": lambda: s.attrs["top_shear_stress_pa"],
                            "bed_a3": lambda: s["nematic_order"][0],
                            "theta_max_deg": lambda: peak(s["y"][...], s["theta"][...]),
                        }[q]()
                true = value - reference
                if true == 0 and error == 0:
                    print(f"| {name} | {cells} | `{q}` | {value:.6e} | 0 | 0 | exact |")
                    continue
                ratio = error / true if true != 0 else float("inf")
                worst.append((ratio, name, q))
                print(
                    f"| {name} | {cells} | `{q}` | {value:.6e} | {error:.2e} | {true:.2e} | {ratio:.2f} |"
                )
    ratios = [r for r, _, _ in worst]
    if ratios:
        print()
        print(
            f"{len(ratios)} estimates (the exact ones left out); estimated / true from "
            f"{min(ratios):.2f} to {max(ratios):.2f}; within a factor 2: "
            f"{sum(0.5 <= r <= 2 for r in ratios)}"
        )


if __name__ == "__main__":
    main()
