#!/usr/bin/env python3
"""Make the synthetic data of the worked fit example, scenarios/fit/.

The dense paper case (scenarios/paper-dense/alpha-0.01_nu-0.05.json) at the
"unknown" alpha_bar = 0.004, nu_bar_s = 0.03 is solved by rodflow on 1600
cells; v, nematic_order and theta at y/h = 0.05, 0.10, ..., 0.95 get a
standard uncertainty of 1e-3 of each field's largest value and seeded
Gaussian noise of that size (numpy, seed 2026), as a measurement would.

    .venv/bin/python scripts/make_fit_example.py target/release/rodflow
"""

import json
import pathlib
import subprocess
import sys
import tempfile

import h5py
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
TRUTH = {"orientation.alpha_bar": 0.004, "orientation.nu_bar_s": 0.03}


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target/release/rodflow")
    spec = json.loads((ROOT / "scenarios/paper-dense/alpha-0.01_nu-0.05.json").read_text())
    for key, value in TRUTH.items():
        group, field = key.split(".")
        spec[group][field] = value
    spec["numerics"] = {"cells": 1600}
    rng = np.random.default_rng(2026)
    with tempfile.TemporaryDirectory() as tmp:
        scenario = pathlib.Path(tmp) / "truth.json"
        scenario.write_text(json.dumps(spec))
        out = pathlib.Path(tmp) / "truth.h5"
        subprocess.run(
            [binary, "steady", str(scenario), "-o", str(out), "--quiet", "--no-error-estimate"],
            check=True,
        )
        rows = ["y_bar,quantity,value,sigma"]
        with h5py.File(out, "r") as f:
            y = f["steady/y"][:]
            h = y[-1]
            for quantity in ["v", "nematic_order", "theta"]:
                values = f["steady/" + quantity][:]
                sigma = 1e-3 * np.nanmax(np.abs(values))
                for y_bar in np.round(np.arange(0.05, 0.96, 0.05), 2):
                    value = np.interp(y_bar * h, y, values) + rng.normal(0.0, sigma)
                    rows.append(f"{y_bar:.2f},{quantity},{value:.10e},{sigma:.4e}")
    (ROOT / "scenarios/fit/profile.csv").write_text("\n".join(rows) + "\n")
    print(f"wrote scenarios/fit/profile.csv: {len(rows) - 1} points, truth {TRUTH}")


if __name__ == "__main__":
    main()
