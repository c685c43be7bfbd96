"""Tests of scripts/compare_outputs.py, the output comparison of two rodflow
binaries, and of scripts/paired_timing.py.

- The same binary as old and new, on three small scenarios (Bagnold and
  the Couette scene at 50 cells, and the Jeffery-orbit scene, whose steady
  solve ends with a diagnosis), both commands: every line says `same` and
  the exit code is 0.
- The comparer can fail: two files that differ in one value by one ulp, in
  a string attribute, in a shape, or by an extra dataset are reported as
  different (the values named), NaN equals NaN, and a tolerance accepts a
  round-off difference; a "new binary" that perturbs its output file makes
  the script exit 1.

Needs target/release/rodflow (scripts/test.sh builds it first; RODFLOW_BIN
overrides the path). A missing binary is a failure, not a skip, as in
test_figures.py.
"""

import importlib.util
import json
import os
import pathlib
import subprocess
import sys

import h5py
import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "compare_outputs.py"
TIMING = REPO / "scripts" / "paired_timing.py"
BIN = pathlib.Path(os.environ.get("RODFLOW_BIN", REPO / "target" / "release" / "rodflow"))
SCENES = REPO / "scenarios" / "scenes"
SMALL = [REPO / "scenarios" / "bagnold.json", SCENES / "couette-two-walls.json"]
# A scene whose `rodflow steady` ends with a diagnosis (exit code 3).
DIAGNOSIS = SCENES / "homogeneous-jeffery-orbit.json"

spec = importlib.util.spec_from_file_location("compare_outputs", SCRIPT)
compare_outputs = importlib.util.module_from_spec(spec)
spec.loader.exec_module(compare_outputs)


def binary():
    assert os.access(BIN, os.X_OK), f"{BIN} missing: run `cargo build --release --bin rodflow` first"
    return BIN


def compare(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True)


def result_lines(stdout):
    """The lines of scenario x command verdicts."""
    return [line for line in stdout.splitlines() if line.split()[1:2] in (["steady"], ["run"])]


def test_the_same_binary_gives_the_same_outputs(tmp_path):
    b = binary()
    run = compare(b, b, "--scenarios", *SMALL, DIAGNOSIS, "--cells", 50, "--out", tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    lines = result_lines(run.stdout)
    assert len(lines) == 6, run.stdout
    for line in lines:
        assert line.split()[2] == "same", line
    assert "6 same, 0 same to tolerance, 0 different (3 scenarios" in run.stdout
    # The same diagnosis from both is the same behaviour.
    [steady] = [line for line in lines if line.startswith("scenes/homogeneous-jeffery-orbit steady")]
    assert "(both exit 3: rodflow: error:" in steady, steady
    # Both binaries wrote both files, at the reduced grid.
    for side in ("old", "new"):
        for command in ("steady", "run"):
            with h5py.File(tmp_path / side / f"bagnold.{command}.h5", "r") as f:
                assert "steady" in f
                assert f["steady/y"].shape == (51,)


def write_file(path, v, status="steady", extra=False, wall=1.0):
    """A small file in the layout of a transient rodflow file."""
    with h5py.File(path, "w") as f:
        f.attrs["status"] = status
        f.attrs["rodflow_version"] = "0.1.0"
        f.attrs["wall_time_s"] = wall
        f.attrs["steps"] = np.uint64(40)
        s = f.create_group("steady")
        s.attrs["height_m"] = 0.19
        ds = s.create_dataset("v", data=v)
        ds.attrs["units"] = "m/s"
        s.create_dataset("theta", data=np.array([np.nan, 1.0, 2.0]))
        s.create_dataset("A", data=np.eye(3)[None].repeat(3, axis=0) / 3)
        steps = f.create_group("transient/steps")
        steps.create_dataset("time", data=np.arange(5.0), maxshape=(None,), chunks=(4,))
        if extra:
            s.create_dataset("p", data=np.ones(3))


def test_the_comparer_reports_differences(tmp_path):
    v = np.array([0.0, 0.5, 1.0])
    ref = tmp_path / "ref.h5"
    write_file(ref, v)

    # A second file like the first, up to the wall time: the same.
    twin = tmp_path / "twin.h5"
    write_file(twin, v.copy(), wall=2.5)
    assert compare_outputs.compare_files(ref, twin).verdict() == "same"
    # ... unless the wall time is compared too.
    strict = compare_outputs.compare_files(ref, twin, ignore_attributes=())
    assert not strict.same and "@wall_time_s" in strict.verdict()

    # One ulp in one value.
    ulp = tmp_path / "ulp.h5"
    write_file(ulp, np.array([0.0, np.nextafter(0.5, 1.0), 1.0]))
    r = compare_outputs.compare_files(ref, ulp)
    assert not r.same
    assert r.verdict().startswith("DIFFERENT: /steady/v: max abs 1.11e-16")
    assert [d.name for d in r.beyond] == ["/steady/v"]
    # ... accepted by a relative tolerance of round-off, but still reported.
    r = compare_outputs.compare_files(ref, ulp, rtol=1e-15)
    assert r.same and r.verdict().startswith("same to tolerance (worst /steady/v")
    assert not compare_outputs.compare_files(ref, ulp, rtol=1e-17).same

    # A string attribute, a NaN against a number, an extra dataset, a shape.
    other = tmp_path / "other.h5"
    write_file(other, v, status="t_end", extra=True)
    with h5py.File(other, "a") as f:
        f["steady/theta"][0] = 0.0
    r = compare_outputs.compare_files(ref, other)
    names = {d.name for d in r.beyond}
    assert names == {"@status", "/steady/p", "/steady/theta"}, r.differences
    assert "NaN against a number" in next(str(d) for d in r.beyond if d.name == "/steady/theta")
    shape = tmp_path / "shape.h5"
    write_file(shape, np.array([0.0, 0.5, 1.0, 1.5]))
    r = compare_outputs.compare_files(ref, shape, rtol=1.0, atol=1.0)
    assert [str(d) for d in r.beyond] == ["/steady/v: shape (3,) vs (4,)"]


def test_a_binary_whose_output_differs_makes_the_script_fail(tmp_path):
    """The whole script on a "new binary" that runs rodflow and then changes
    the surface velocity in the file it wrote by 1e-12 relative."""
    b = binary()
    fake = tmp_path / "rodflow-perturbed"
    fake.write_text(
        "#!/bin/sh\n"
        f'"{b}" "$@" || exit $?\n'
        f'exec "{sys.executable}" -c "import h5py, sys; f = h5py.File(sys.argv[1], \'a\'); '
        "f['steady/v'][-1] *= 1 + 1e-12\" \"$4\"\n"
    )
    fake.chmod(0o755)
    args = [b, fake, "--scenarios", SMALL[0], "--cells", 50, "--commands", "steady", "--out", tmp_path / "out"]
    run = compare(*args)
    assert run.returncode == 1, run.stdout + run.stderr
    [line] = result_lines(run.stdout)
    assert "DIFFERENT: /steady/v: max abs" in line and "at [50]" in line, line
    # Within a tolerance that covers it, the script passes.
    run = compare(*args, "--rtol", 1e-11)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "same to tolerance" in result_lines(run.stdout)[0]


def test_paired_timing_reports_a_ratio_near_one_for_one_binary(tmp_path):
    b = binary()
    scenario = tmp_path / "bagnold50.json"
    data = json.loads(SMALL[0].read_text())
    data["numerics"] = {"cells": 50}
    scenario.write_text(json.dumps(data))
    run = subprocess.run(
        [sys.executable, str(TIMING), str(b), str(b), str(scenario), "--rounds", "4", "--verbose"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.count("round ") == 4
    assert "(old-new)" in run.stdout and "(new-old)" in run.stdout
    ratio = [line for line in run.stdout.splitlines() if line.startswith("new/old per round")]
    median = float(ratio[0].split("median ")[1].split()[0])
    assert 0.2 < median < 5, run.stdout


@pytest.mark.parametrize(
    "data, reason",
    [
        ({"base": "x.json", "vary": {}}, "sweep file"),
        ({"name": "a fit", "data": []}, "not a scenario"),
        ([1, 2], "not a JSON object"),
        ({"geometry": {}, "grains": {}}, None),
    ],
)
def test_scenario_files_are_told_from_sweeps_and_other_files(tmp_path, data, reason):
    path = tmp_path / "f.json"
    path.write_text(json.dumps(data))
    found = compare_outputs.classify(path)
    assert (found is None) if reason is None else (reason in found), found
