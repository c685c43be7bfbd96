"""Tests of scripts/plot_fit.py and the files of `rodflow fit` it reads: it
draws non-empty PNGs, headless, from the output directory of the shipped
worked example alone, and fit.h5 holds the points, the model and the
residuals that fit.json reports.

Needs target/release/rodflow (scripts/test.sh builds it first; RODFLOW_BIN
overrides the path). A missing binary is a failure, not a skip.
"""

import json
import os
import subprocess
import sys

import h5py
import numpy as np

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCRIPT = os.path.join(REPO, "scripts", "plot_fit.py")
BIN = os.environ.get("RODFLOW_BIN", os.path.join(REPO, "target", "release", "rodflow"))


def test_fit_outputs_and_their_plots(tmp_path):
    assert os.access(BIN, os.X_OK), f"{BIN} missing: run `cargo build --release --bin rodflow` first"
    out = tmp_path / "fit"
    fit_file = os.path.join(REPO, "scenarios", "fit", "fit.json")
    subprocess.run([BIN, "fit", fit_file, "-o", str(out), "--quiet"], check=True)
    report = json.loads((out / "fit.json").read_text())
    with h5py.File(out / "fit.h5", "r") as f:
        assert f.attrs["status"] == report["status"] == "converged"
        g = f["data_0"]
        residual = g["weighted_residual"][:]
        np.testing.assert_allclose(residual, report["data"][0]["weighted_residual"], rtol=1e-12)
        np.testing.assert_allclose(
            residual, (g["model"][:] - g["value"][:]) / g["sigma"][:], rtol=1e-12
        )
        # chi2 is the sum of the squared weighted residuals.
        assert abs((residual**2).sum() - report["chi2"]) < 1e-9 * report["chi2"]
        assert len(g["steady/y"]) == 401
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MPLBACKEND")}
    done = subprocess.run([sys.executable, SCRIPT, str(out)], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    for name in ["fit-profiles.png", "fit-scans.png"]:
        path = out / name
        assert path.stat().st_size > 1000
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
