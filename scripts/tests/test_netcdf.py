"""rodflow's files open as netCDF-4 (docs/output.md, "Dimensions").

- xarray through h5netcdf: `/steady` gives `v(y)`, `A(y, i, j)` with the
  node heights as the coordinate `y` (m) and the labels x, y, z on `i` and
  `j`, face data on `y_face`; `/transient` gives `v(time, y)` and
  `A(time, y, i, j)` with `time` (s); `/transient/steps` its columns on
  `step`. Values and `units` are those h5py reads at the same paths.
- Every scene's file (incline, Couette, homogeneous, flow only) opens
  without a phony dimension.
- netCDF4 (the netCDF-C library) opens the file and sees the groups and
  dimensions, `time` and `step` unlimited; `ncdump -h` prints the header.
- A transient file killed mid-run (SIGKILL) still opens in xarray with
  every complete snapshot.
- The h5py paths and attributes stay as they were.

Needs target/release/rodflow (RODFLOW_BIN overrides it), and ncdump
(Debian's netcdf-bin, installed by scripts/setup.sh). A missing binary is a
failure, not a skip.
"""

import json
import os
import pathlib
import shutil
import signal
import subprocess
import time

import h5py
import netCDF4
import numpy as np
import pytest
import xarray as xr

REPO = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("RODFLOW_BIN", REPO / "target" / "release" / "rodflow"))
SCENES = REPO / "scenarios" / "scenes"
AXES = ["x", "y", "z"]


def binary():
    assert os.access(BIN, os.X_OK), f"{BIN} missing: run `cargo build --release --bin rodflow` first"
    return BIN


def scenario(tmp_path, cells, source=REPO / "scenarios" / "bagnold.json", name="case.json"):
    """`source` with `cells` grid cells, written to tmp_path."""
    s = json.loads(source.read_text())
    s.setdefault("numerics", {})["cells"] = cells
    path = tmp_path / name
    path.write_text(json.dumps(s))
    return path


def rodflow(*args):
    run = subprocess.run([str(binary()), *map(str, args)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return run


@pytest.fixture(scope="module")
def steady_file(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("steady")
    out = tmp / "steady.h5"
    rodflow("steady", scenario(tmp, 40), "-o", out)
    return out


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    out = tmp / "run.h5"
    rodflow("run", scenario(tmp, 40), "-o", out, "-q")
    return out


def test_steady_group_has_coordinates_and_units(steady_file):
    with xr.open_dataset(steady_file, group="steady", engine="h5netcdf") as ds, h5py.File(steady_file) as f:
        s = f["steady"]
        n = s["y"].shape[0]
        assert n == 41
        assert ds["v"].dims == ("y",)
        assert ds["A"].dims == ("y", "i", "j")
        assert ds["eigenvalues"].dims == ("y", "eigenvalue_index")
        assert ds["shear_rate"].dims == ("y_face",)
        assert ds.sizes == {"y": n, "y_face": n - 1, "i": 3, "j": 3, "eigenvalue_index": 3}
        # The coordinates hold the heights (m), exactly as h5py reads them.
        np.testing.assert_array_equal(ds["y"].values, s["y"][:])
        np.testing.assert_array_equal(ds["y_face"].values, s["y_face"][:])
        assert ds["y"].values[0] == 0.0 and ds["y"].values[-1] == s.attrs["height_m"]
        assert list(ds["i"].values) == AXES and list(ds["j"].values) == AXES
        assert list(ds["eigenvalue_index"].values) == [0, 1, 2]
        assert ds["y"].attrs["units"] == "m" and ds["y_face"].attrs["units"] == "m"
        for name, units in [("v", "m/s"), ("p", "Pa"), ("A", "1"), ("theta", "degree"), ("shear_rate", "1/s")]:
            assert ds[name].attrs["units"] == units, name
            np.testing.assert_array_equal(ds[name].values, s[name][:])
        # Selecting by label: A_xy is A[:, 0, 1]; A is symmetric with trace 1.
        a = ds["A"]
        np.testing.assert_array_equal(a.sel(i="x", j="y").values, s["A"][:, 0, 1])
        np.testing.assert_array_equal(a.sel(i="x", j="y").values, a.sel(i="y", j="x").values)
        trace = sum(a.sel(i=k, j=k) for k in AXES)
        np.testing.assert_allclose(trace.values, 1.0, rtol=0, atol=1e-12)
        # The surface velocity by height: the largest (Bagnold profile).
        assert float(ds["v"].sel(y=ds["y"].values[-1])) == ds["v"].values.max() > 0


def test_transient_groups_have_time_and_step(run_file):
    with h5py.File(run_file) as f:
        t = f["transient/time"][:]
        v = f["transient/v"][:]
        step_residual = f["transient/steps/residual"][:]
        assert f.attrs["status"] == "steady"
    with xr.open_dataset(run_file, group="transient", engine="h5netcdf") as ds:
        assert ds["v"].dims == ("time", "y")
        assert ds["A"].dims == ("time", "y", "i", "j")
        assert ds["theta"].dims == ("time", "y")
        assert ds["y_bar"].dims == ("y",)
        assert ds.sizes["time"] == len(t) > 3
        np.testing.assert_array_equal(ds["time"].values, t)
        assert ds["time"].attrs["units"] == "s" and ds["v"].attrs["units"] == "m/s"
        np.testing.assert_array_equal(ds["v"].values, v)
        # The profile at the last time is the steady one.
        np.testing.assert_array_equal(ds["v"].sel(time=t[-1]).values, v[-1])
    with xr.open_dataset(run_file, group="transient/steps", engine="h5netcdf") as steps:
        assert steps["residual"].dims == ("step",)
        assert steps.sizes["step"] == len(step_residual) > 0
        np.testing.assert_array_equal(steps["residual"].values, step_residual)
        assert "time" in steps.coords and steps["time"].attrs["units"] == "s"
    with xr.open_dataset(run_file, group="steady", engine="h5netcdf") as st:
        assert st["v"].dims == ("y",)


@pytest.mark.parametrize(
    "scene",
    ["couette-two-walls", "homogeneous-simple-shear", "incline-flow-only", "incline-coupled"],
)
def test_every_scene_opens_without_phony_dimensions(tmp_path, scene):
    s = scenario(tmp_path, 30, SCENES / f"{scene}.json")
    out = tmp_path / "out.h5"
    rodflow("run", s, "-o", out, "-q")
    with h5py.File(out) as f:
        groups = [g for g in ("steady", "transient", "transient/steps") if g in f]
    assert "transient" in groups
    for group in groups:
        with xr.open_dataset(out, group=group, engine="h5netcdf") as ds:
            dims = set(ds.sizes)
            assert not any(d.startswith("phony_dim") for d in dims), (group, dims)
            with h5py.File(out) as f:
                for name, var in ds.data_vars.items():
                    assert var.shape == f[group][name].shape, (group, name)


def test_netcdf4_opens_the_file(run_file):
    with h5py.File(run_file) as f:
        n = f["transient/y"].shape[0]
        snapshots = f["transient/time"].shape[0]
        steps = f["transient/steps/time"].shape[0]
    with netCDF4.Dataset(run_file) as nc:
        assert set(nc.groups) == {"steady", "transient"}
        tr = nc.groups["transient"]
        assert {k: len(d) for k, d in tr.dimensions.items()} == {"y": n, "i": 3, "j": 3, "time": snapshots}
        assert tr.dimensions["time"].isunlimited() and not tr.dimensions["y"].isunlimited()
        assert tr.variables["A"].dimensions == ("time", "y", "i", "j")
        assert tr.variables["v"].units == "m/s"
        st = tr.groups["steps"]
        assert len(st.dimensions["step"]) == steps and st.dimensions["step"].isunlimited()
        assert st.variables["residual"].dimensions == ("step",)
        sd = nc.groups["steady"]
        assert sd.variables["v"].dimensions == ("y",)
        assert sd.variables["shear_rate"].dimensions == ("y_face",)
        assert list(sd.variables["i"][:]) == AXES
        np.testing.assert_array_equal(sd.variables["y"][:], nc["transient"].variables["y"][:])
        assert nc.status == "steady"


def test_ncdump_prints_the_header(run_file):
    assert shutil.which("ncdump"), "ncdump missing: run scripts/setup.sh (Debian's netcdf-bin)"
    run = subprocess.run(["ncdump", "-h", str(run_file)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    header = run.stdout
    for line in [
        "group: steady {",
        "double v(y) ;",
        "double A(y, i, j) ;",
        "string i(i) ;",
        "group: transient {",
        "time = UNLIMITED ;",
        "double v(time, y) ;",
        "double A(time, y, i, j) ;",
        "group: steps {",
        "step = UNLIMITED ;",
        "double residual(step) ;",
        'v:units = "m/s" ;',
    ]:
        assert line in header, line


def test_h5py_paths_and_attributes_are_kept(steady_file):
    with h5py.File(steady_file) as f:
        s = f["steady"]
        for name, units, coordinates in [
            ("y", "m", "y"),
            ("y_bar", "1", "y"),
            ("v", "m/s", "y"),
            ("p", "Pa", "y"),
            ("A", "1", "y"),
            ("theta", "degree", "y"),
            ("nematic_order", "1", "y"),
            ("ordering", "1", "y"),
            ("eigenvalues", "1", "y"),
            ("y_face", "m", "y_face"),
            ("shear_rate", "1/s", "y_face"),
            ("inertia_number", "1", "y_face"),
        ]:
            ds = s[name]
            assert ds.dtype == np.float64, name
            assert ds.attrs["units"] == units and ds.attrs["coordinates"] == coordinates, name
            assert ds.attrs["long_name"], name
        assert s["A"].shape == (41, 3, 3) and s["eigenvalues"].shape == (41, 3)
        json.loads(f.attrs["scenario"])
        assert f.attrs["status"] == "steady"


def test_a_killed_run_still_opens_in_xarray(tmp_path):
    # About a second to steady state, its history written every 0.1 s: the
    # first blocks are in the file well before the run ends.
    s = scenario(tmp_path, 4000, name="fine.json")
    out = tmp_path / "fine.h5"
    child = subprocess.Popen(
        [str(binary()), "run", str(s), "-o", str(out), "-q", "--write-interval", "0.1"]
    )
    # Wait on the run, not the clock: until its file holds 3 snapshots (read
    # without HDF5's file lock, which the writer holds).
    try:
        while True:
            count = 0
            try:
                with h5py.File(out, "r", locking=False) as f:
                    count = f["transient/time"].shape[0]
            except (OSError, KeyError):
                pass
            if count >= 3:
                break
            assert child.poll() is None, f"the run ended ({child.returncode}) before 3 snapshots"
            time.sleep(0.005)
        child.send_signal(signal.SIGKILL)
    finally:
        child.wait()
    assert child.returncode == -signal.SIGKILL
    with h5py.File(out) as f:
        assert f.attrs["status"] == "running"
        t = f["transient/time"][:]
    assert len(t) >= 3
    with xr.open_dataset(out, group="transient", engine="h5netcdf") as ds:
        assert ds["v"].dims == ("time", "y") and ds.sizes["y"] == 4001
        complete = ds.isel(time=slice(0, len(t)))
        np.testing.assert_array_equal(complete["time"].values, t)
        assert np.all(np.diff(complete["time"].values) > 0)
        assert np.isfinite(complete["v"].values).all() and np.isfinite(complete["A"].values).all()
    with netCDF4.Dataset(out) as nc:
        assert len(nc["transient"].dimensions["time"]) >= 3
