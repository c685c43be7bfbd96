"""Tests of scripts/figures.py: it draws non-empty PNGs, headless, from the
HDF5 files of a real (small) `rodflow sweep`, and from a synthetic transient
run file with the documented layout (docs/figures.md).

Needs target/release/rodflow (scripts/test.sh builds it first; RODFLOW_BIN
overrides the path). A missing binary is a failure, not a skip.
"""

import json
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCRIPT = os.path.join(REPO, "scripts", "figures.py")
BIN = os.environ.get("RODFLOW_BIN", os.path.join(REPO, "target", "release", "rodflow"))
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def figures(*args):
    """Run figures.py as a program (no display: it must choose Agg itself)."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MPLBACKEND")}
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True, env=env)


def assert_png(path):
    assert os.path.getsize(path) > 1000, path
    with open(path, "rb") as f:
        assert f.read(8) == PNG_SIGNATURE, path


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """A two-case sweep at 50 cells: its output directory and index."""
    assert os.access(BIN, os.X_OK), f"{BIN} missing: run `cargo build --release --bin rodflow` first"
    tmp = tmp_path_factory.mktemp("sweep")
    sweep_file = tmp / "small.json"
    sweep_file.write_text(
        json.dumps(
            {
                "name": "small",
                "base": os.path.join(REPO, "scenarios", "paper-dense", "alpha-0.01_nu-0.05.json"),
                "set": {"numerics.cells": 50},
                "vary": {"orientation.alpha_bar": [0.001, 0.01]},
            }
        )
    )
    out = tmp / "out"
    run = subprocess.run([BIN, "sweep", str(sweep_file), "-o", str(out), "--quiet"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    index = json.loads((out / "index.json").read_text())
    assert [c["status"] for c in index["cases"]] == ["ok", "ok"]
    return out, index


def test_steady_figures_are_drawn_from_the_sweep_files(sweep, tmp_path):
    out, index = sweep
    figs, manifest = tmp_path / "figs", tmp_path / "manifest.json"
    run = figures("steady", str(out / "index.json"), "--label", "dense", "--tag", "t", "--out", str(figs), "--manifest", str(manifest))
    assert run.returncode == 0, run.stderr
    for n in (2, 3, 4, 5):
        assert_png(figs / f"fig{n}-t.png")

    # Every curve comes from one of the sweep's files ...
    drawn = json.loads(manifest.read_text())["figures"]
    files = {os.path.realpath(out / c["file"]) for c in index["cases"]}
    sources = {os.path.realpath(c["file"]) for f in drawn for c in f["curves"]}
    assert sources == files
    # ... and shows what is stored there: the largest v/h of Fig. 4 is the
    # stored surface velocity over h.
    case = index["cases"][0]
    path = out / case["file"]
    with h5py.File(path, "r") as f:
        v_surface, h = f["steady/v"][-1], f["steady"].attrs["height_m"]

    def v_max(records):
        fig4 = next(f for f in records if f["figure"] == 4)
        return max(c["max"] for c in fig4["curves"] if c["quantity"] == "v_bar" and c["case"] == case["name"])

    assert v_max(drawn) == pytest.approx(v_surface / h, rel=1e-12)
    # Changing the file changes the figure's data: nothing is recomputed.
    with h5py.File(path, "r+") as f:
        f["steady/v"][...] = 2.0 * f["steady/v"][:]
    try:
        run = figures("steady", str(out / "index.json"), "--out", str(figs), "--manifest", str(manifest))
        assert run.returncode == 0, run.stderr
        assert v_max(json.loads(manifest.read_text())["figures"]) == pytest.approx(2.0 * v_surface / h, rel=1e-12)
    finally:
        with h5py.File(path, "r+") as f:
            f["steady/v"][...] = 0.5 * f["steady/v"][:]


def test_titles_name_the_density():
    # The label and density go into the heading; check via matplotlib's text.
    sys.path.insert(0, os.path.join(REPO, "scripts"))
    import figures as module

    assert module._heading(2, "ᾱ sweep", "dense", 1500.0).endswith("dense ρ = 1500 kg/m³")
    assert module._heading(2, "ᾱ sweep", "printed", 0.1).endswith("printed ρ = 0.1 kg/m³")


def synthetic_run(path, n=21, steps=30):
    """A transient run file with the documented /transient layout."""
    y_bar = np.linspace(0.0, 1.0, n)
    h = 0.19
    time = np.concatenate([[0.0], np.logspace(-3, 3, steps - 1)])
    relax = 1.0 - np.exp(-time[:, None] / (1.0 + 50.0 * y_bar[None, :]))
    a3 = 0.5 + 0.22 * relax
    theta = 9.3 * relax
    theta[:, 0] = np.nan  # undefined at a flat bed
    A = np.zeros((steps, n, 3, 3))
    A[..., 0, 0], A[..., 1, 1], A[..., 2, 2] = a3, 0.5 - a3 / 2, 0.5 - a3 / 2
    with h5py.File(path, "w") as f:
        f.attrs["scenario"] = json.dumps({"name": "synthetic"})
        f.attrs["rodflow_version"] = "test"
        f.attrs["status"] = "steady state reached"
        t = f.create_group("transient")
        t["y"], t["y_bar"], t["time"] = y_bar * h, y_bar, time
        t["v"] = relax * y_bar[None, :]
        t["p"] = np.tile(1.0 - y_bar, (steps, 1))
        t["A"], t["theta"], t["nematic_order"], t["ordering"] = A, theta, a3, a3 - 0.1
        s = t.create_group("steps")
        s["time"] = time
        s["step_size"] = np.gradient(time)
        s["residual"] = np.exp(-time)
        s["surface_velocity"] = relax[:, -1]
        s["boundary_layer_thickness"] = 0.05 * relax[:, n // 2]
        s["theta_max_height"] = 0.02 * relax[:, n // 2]
        s["theta_max"] = np.nanmax(theta, axis=1)


def test_transient_figures_from_the_documented_layout(tmp_path):
    run_file = tmp_path / "run.h5"
    synthetic_run(run_file)
    figs = tmp_path / "figs"
    run = figures("transient", str(run_file), "--tag", "syn", "--out", str(figs))
    assert run.returncode == 0, run.stderr
    assert_png(figs / "transient-syn-maps.png")
    assert_png(figs / "transient-syn-history.png")


def test_wrong_files_are_errors_not_pictures(sweep, tmp_path):
    out, index = sweep
    steady_file = out / index["cases"][0]["file"]
    run = figures("transient", str(steady_file), "--out", str(tmp_path))
    assert run.returncode == 1 and "no /transient group" in run.stderr
    assert not any(tmp_path.iterdir())
