"""The Python API (docs/python.md) against the command line and the physics.

- `rodflow.steady` equals the `/steady` group of the file `rodflow steady`
  writes, value for value and attribute for attribute, on the 18 shipped
  paper and paper-dense cases (the same library path, so exactly), and
  with sensitivities.
- A run's end state equals its steady result within 1e-5 (10 ×
  `transient.steady_tolerance`, the bound of crates/cli/tests/run.rs).
- Bad input raises `ScenarioError` naming the field; a slope too gentle
  to flow raises `Diagnosis` with its kind and height.
- A thread pool of four cases gives the answers of serial calls.
- A callback that stops a run leaves a consistent partial history; an
  exception in it is raised; SIGINT raises KeyboardInterrupt.
- Without xarray the result is a dict of the same arrays.
- `rodflow.fit` reports what `rodflow fit` writes to fit.json.

Needs target/release/rodflow (RODFLOW_BIN overrides it) and the package
installed (`pip install ./python`, done by scripts/venv.sh).
"""

import concurrent.futures
import json
import math
import os
import pathlib
import signal
import subprocess
import threading

import numpy as np
import pytest
import xarray as xr

import rodflow

REPO = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("RODFLOW_BIN", REPO / "target" / "release" / "rodflow"))
PAPER = sorted((REPO / "scenarios" / "paper").glob("*.json")) + sorted(
    (REPO / "scenarios" / "paper-dense").glob("*.json")
)
CASE = REPO / "scenarios" / "paper" / "alpha-0.01_nu-0.05.json"
# End states of a run against the steady solver (see the module docstring).
END_STATE_TOLERANCE = 1e-5


def cli(*args):
    assert os.access(BIN, os.X_OK), f"{BIN} missing: run `cargo build --release --bin rodflow` first"
    done = subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done


def same_value(a, b):
    """Equal, NaN equal to NaN; attribute numbers of any NumPy type."""
    if isinstance(a, (str, bytes)) or isinstance(b, (str, bytes)):
        return str(a) == str(b)
    return np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float), equal_nan=True)


def same_array(a, b):
    """Equal arrays, NaN equal to NaN where the values are numbers."""
    a, b = np.asarray(a), np.asarray(b)
    numeric = a.dtype.kind in "fciu" and b.dtype.kind in "fciu"
    return np.array_equal(a, b, equal_nan=numeric and a.dtype.kind == "f")


def assert_same_as_file(ds, path, group="steady"):
    on_disk = xr.open_dataset(path, group=group, engine="h5netcdf")
    names = set(on_disk.variables)
    assert names == {v for v in ds.variables if "/" not in v}, (names, set(ds.variables))
    for name in names:
        assert ds[name].dims == on_disk[name].dims, name
        assert same_array(ds[name].values, on_disk[name].values), name
        for key, value in on_disk[name].attrs.items():
            assert same_value(ds[name].attrs[key], value), (name, key)
    for key, value in on_disk.attrs.items():
        assert same_value(ds.attrs[key], value), key
    import h5py

    with h5py.File(path) as f:
        for key, value in f.attrs.items():
            assert same_value(ds.attrs[key], value), key


@pytest.mark.parametrize("path", PAPER, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_steady_equals_the_file(path, tmp_path):
    out = tmp_path / "out.h5"
    cli("steady", path, "-o", out, "--quiet")
    ds = rodflow.steady(rodflow.Scenario.from_file(path))
    assert_same_as_file(ds, out)
    assert ds.attrs["status"] == "steady"
    assert ds.v.attrs["units"] == "m/s"
    assert np.isfinite(ds.attrs["surface_velocity_m_s_error"])


def test_sensitivities_equal_the_file(tmp_path):
    import h5py

    out = tmp_path / "out.h5"
    params = ["orientation.alpha_bar", "geometry.slope_deg"]
    cli("steady", CASE, "-o", out, "--quiet", "--sensitivities", ",".join(params))
    ds = rodflow.steady(CASE, sensitivities=params)
    with h5py.File(out) as f:
        for p in params:
            g = f[f"steady/sensitivities/{p}"]
            for name, d in g.items():
                key = f"sensitivities/{p}/{name}"
                assert np.array_equal(ds[key].values, d[()], equal_nan=True), key
                assert ds[key].attrs["units"] == d.attrs["units"], key
            assert ds.attrs[f"sensitivities/{p}/value"] == g.attrs["value"]
    assert ds["sensitivities/geometry.slope_deg/v"].attrs["units"] == "m/s/degree"


def test_run_ends_at_its_steady_result():
    s = rodflow.Scenario.from_file(CASE).with_values({"numerics.cells": 100})
    history = rodflow.run(s)
    assert history.attrs["status"] == "steady"
    steady = rodflow.steady(s)
    v_end = history.v.isel(time=-1).values
    scale = np.abs(steady.v.values).max()
    assert np.abs(v_end - steady.v.values).max() <= END_STATE_TOLERANCE * scale
    assert np.abs(history.A.isel(time=-1).values - steady.A.values).max() <= END_STATE_TOLERANCE
    # The steady solver's result rides along, as in the file.
    assert np.array_equal(history["steady/v"].values, steady.v.values)
    assert history.time.attrs["units"] == "s"
    assert history["steps/residual"].dims == ("step",)
    # Every snapshot is a state of the model: unit trace.
    trace = np.trace(history.A.values, axis1=2, axis2=3)
    assert np.abs(trace - 1).max() < 1e-12


def test_snapshot_times_are_the_ones_asked_for():
    s = rodflow.Scenario.from_file(CASE).with_values({"numerics.cells": 50, "transient.t_end_s": 2.0})
    history = rodflow.run(s, snapshot_times=[0.5, 1.0, 1.5])
    assert list(history.time.values) == [0.5, 1.0, 1.5, 2.0][: history.time.size]
    assert history.time.size >= 3
    with pytest.raises(rodflow.ScenarioError) as e:
        rodflow.run(s, snapshot_times=[1.0, 0.5])
    assert e.value.field == "transient.snapshot_times_s[1]"


def test_bad_input_names_the_field():
    with pytest.raises(rodflow.ScenarioError) as e:
        rodflow.Scenario.from_file(CASE).with_values({"orientation.alpha_bar": -1})
    assert e.value.field == "orientation.alpha_bar"
    assert e.value.value == "-1"
    assert e.value.allowed
    assert isinstance(e.value, ValueError)
    text = json.loads(CASE.read_text())
    text["numerics"] = {"cells": 0}
    with pytest.raises(rodflow.ScenarioError) as e:
        rodflow.Scenario(text)
    assert e.value.field == "numerics.cells"
    with pytest.raises(rodflow.ScenarioError) as e:
        rodflow.Scenario({**text, "nmerics": {}})
    assert "nmerics" in str(e.value)
    with pytest.raises(rodflow.ScenarioError):
        rodflow.Scenario.from_file(REPO / "scenarios" / "no-such-file.json")
    with pytest.raises(rodflow.ScenarioError, match="finite"):
        rodflow.Scenario.from_file(CASE).with_values({"geometry.slope_deg": float("nan")})
    with pytest.raises(rodflow.ScenarioError) as e:
        rodflow.Scenario.from_file(CASE).with_values({"orientation.no_such_field": 1})
    assert e.value.field is not None


def test_a_slope_that_does_not_flow_is_a_diagnosis():
    gentle = rodflow.Scenario.from_file(CASE).with_values({"geometry.slope_deg": 0.5})
    with pytest.raises(rodflow.Diagnosis) as e:
        rodflow.steady(gentle)
    assert e.value.kind == "static"
    assert 0 <= e.value.height_m <= 0.19
    assert "no steady flow" in str(e.value)


def test_check_gives_the_derived_numbers():
    c = rodflow.Scenario.from_file(CASE).check()
    # h = 100 d, α = ᾱ h² and ν = ν̄ h (docs/model.md Sec. 4), d = 1.9 mm.
    assert c["height_m"] == pytest.approx(0.19, rel=1e-15)
    assert c["alpha_m2"] == pytest.approx(0.01 * 0.19**2, rel=1e-12)
    assert c["bed_nu_m_s"] == pytest.approx(0.05 * 0.19, rel=1e-12)
    assert c["slope_deg"] == 30
    lo, hi = c["flow_window_deg"]
    assert lo < 30 < hi and c["regime"] == "flowing"


def test_check_gives_an_annular_cells_radii_and_a_chutes_plug():
    scenes = REPO / "scenarios" / "scenes"
    a = rodflow.Scenario.from_file(scenes / "annular.json")
    c = a.check()
    r_i, p = a.get("geometry.inner_radius_m"), a.get("geometry.normal_stress_pa")
    mu_s, phi = a.get("rheology.friction.mu_s"), a.get("rheology.phi")
    gap = a.get("geometry.height_diameters") * a.get("grains.diameter_m")
    assert c["outer_radius_m"] == pytest.approx(r_i + gap, rel=1e-15)
    # The isotropic yield radius of the isotropic wall stress: the friction
    # sqrt(2) τ_i R_i²/(r² φ P) falls to μ_s there (docs/model.md Sec. 13.6).
    tau = c["inner_shear_stress_isotropic_pa"]
    r_c = r_i * math.sqrt(math.sqrt(2) * tau / (phi * mu_s * p))
    assert c["yield_radius_isotropic_m"] == pytest.approx(r_c, rel=1e-12)
    # A chute's plug: |ρ g (W/2 − y)| below t_c P, so its half-width is
    # t_c P/(ρ g) (docs/model.md Eq. (12.7)).
    ch = rodflow.Scenario.from_file(scenes / "chute.json")
    k = ch.check()
    rho_g = ch.get("rheology.bulk_density_kg_m3") * ch.get("gravity_m_s2")
    half = k["plug_yield_stress_ratio"] * ch.get("geometry.normal_stress_pa") / rho_g
    assert k["plug_half_width_m"] == pytest.approx(half, rel=1e-12)
    assert not k["plug_jammed"]


def test_a_thread_pool_gives_the_serial_answers():
    base = rodflow.Scenario.from_file(CASE)
    cases = [base.with_values({"orientation.alpha_bar": a}) for a in (0.002, 0.004, 0.006, 0.008)]
    serial = [rodflow.steady(c) for c in cases]
    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(rodflow.steady, cases))
    for a, b in zip(serial, threaded):
        assert np.array_equal(a.v.values, b.v.values)
        assert np.array_equal(a.A.values, b.A.values)
    # Different parameters, different answers.
    assert serial[0].v.values[-1] != serial[-1].v.values[-1]


def test_the_gil_is_released_during_a_solve():
    s = rodflow.Scenario.from_file(CASE).with_values({"numerics.cells": 1600})
    ticks = 0
    done = threading.Event()

    def count():
        nonlocal ticks
        while not done.is_set():
            ticks += 1

    counter = threading.Thread(target=count)
    counter.start()
    try:
        before = ticks
        rodflow.steady(s, error_estimate=False)
        during = ticks - before
    finally:
        done.set()
        counter.join()
    # With the GIL held for the whole solve the counter could not move.
    assert during > 1000, during


def test_a_callback_that_stops_leaves_a_consistent_history():
    s = rodflow.Scenario.from_file(CASE).with_values({"numerics.cells": 100})
    seen = []

    def on_step(info):
        seen.append(info)
        return len(seen) < 150

    h = rodflow.run(s, on_step=on_step)
    assert h.attrs["status"] == "interrupted"
    assert len(seen) == 150
    assert [i["step"] for i in seen] == list(range(1, 151))
    steps = h["steps/time"].values
    assert steps.size == 150
    assert np.array_equal(steps, [i["time_s"] for i in seen])
    assert np.all(np.diff(steps) > 0) and np.all(np.diff(h.time.values) > 0)
    assert h.time.values[-1] <= steps[-1]
    assert h.v.shape == (h.time.size, 101) and h.A.shape == (h.time.size, 101, 3, 3)
    assert np.isfinite(h.v.values).all()
    assert "steady/v" not in h
    # The steady run passes them by; interrupted runs have no /steady.
    assert h.attrs["steps"] == 150
    assert h.attrs["settled"] == 0


def test_an_exception_in_the_callback_is_raised():
    s = rodflow.Scenario.from_file(CASE).with_values({"numerics.cells": 50})

    def on_step(info):
        if info["step"] == 5:
            raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        rodflow.run(s, on_step=on_step)


def test_sigint_stops_a_run_with_keyboard_interrupt():
    # The paper case takes 402-424 steps from rest on every grid up to 4000
    # cells (docs/hard-cases.md); at 4000 cells that is seconds. SIGINT
    # after 0.2 s must stop it at the next step: far fewer steps, and
    # KeyboardInterrupt raised.
    s = rodflow.Scenario.from_file(CASE).with_values({"numerics.cells": 4000})
    steps = []
    timer = threading.Timer(0.2, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        rodflow.run(s, on_step=lambda info: steps.append(info["step"]), error_estimate=False)
    timer.join()
    assert 0 < len(steps) < 300, len(steps)


def test_without_xarray_a_dict_of_arrays():
    ds = rodflow.steady(CASE, xarray=True)
    plain = rodflow.steady(CASE, xarray=False)
    assert isinstance(plain, dict)
    for name in ds.variables:
        assert same_array(plain[name], ds[name].values), name
    assert plain["attrs"]["status"] == "steady"


def test_fit_reports_what_the_cli_writes(tmp_path):
    fit_file = REPO / "scenarios" / "fit" / "fit.json"
    cli("fit", fit_file, "-o", tmp_path / "cli", "--quiet")
    written = json.loads((tmp_path / "cli" / "fit.json").read_text())
    report = rodflow.fit(fit_file, output=tmp_path / "py")
    assert report == json.loads((tmp_path / "py" / "fit.json").read_text())
    for a, b in zip(report["parameters"], written["parameters"]):
        assert a["name"] == b["name"]
        assert a["value"] == b["value"]
    assert report["chi2"] == written["chi2"]


def test_the_calibration_example_recovers_its_parameters():
    import importlib.util

    spec = importlib.util.spec_from_file_location("calibrate", REPO / "python" / "examples" / "calibrate.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    truth = [0.005, 0.05]
    # Noise-free data generated by the model itself: the fit returns the
    # parameters that made it, to the optimiser's tolerance.
    fit, _ = example.calibrate(*example.measure(noise=0.0))
    assert np.allclose(fit.x, truth, rtol=1e-5), fit.x
    # With noise of the stated sigmas: within 3 sigma of the truth.
    fit, sigma = example.calibrate(*example.measure(noise=1.0))
    assert np.all(np.abs(fit.x - truth) < 3 * sigma), (fit.x, sigma)


def test_a_run_that_ends_in_a_diagnosis_raises_it_with_its_history():
    gentle = rodflow.Scenario.from_file(CASE).with_values({"numerics.cells": 50, "geometry.slope_deg": 0.5})
    with pytest.raises(rodflow.Diagnosis) as e:
        rodflow.run(gentle)
    assert e.value.kind == "static"
    assert e.value.height_m is not None
    history = e.value.result
    assert history.attrs["status"] == "diagnosis"
    assert history.attrs["diagnosis"] == str(e.value)
    assert history.time.size >= 1


def test_with_values_changes_fields_together():
    s = rodflow.Scenario.from_file(CASE)
    # Each change alone is invalid (a Dirichlet wall takes no ν; ν is
    # required otherwise); together they are one valid scenario.
    d = s.with_values({"physics.wall_condition": "dirichlet", "orientation.nu_bar_s": None})
    assert d.to_dict()["physics"]["wall_condition"] == "dirichlet"
    assert d.check()["bed_condition"] == "dirichlet"
    assert d != s and d == rodflow.Scenario(d.to_json())


def test_nan_and_odd_values_name_their_field():
    s = rodflow.Scenario.from_file(CASE)
    with pytest.raises(rodflow.ScenarioError) as e:
        s.with_values({"orientation.alpha_bar": float("nan")})
    assert e.value.field == "orientation.alpha_bar"
    with pytest.raises(rodflow.ScenarioError) as e:
        rodflow.run(s, snapshot_times=[1.0, float("inf")])
    assert e.value.field == "transient.snapshot_times_s[1]"
    with pytest.raises(rodflow.InputError):
        rodflow.run(s, snapshot_times="12")
    with pytest.raises(rodflow.InputError, match="from_file"):
        rodflow.Scenario(str(CASE))
    # NumPy values are numbers like any other.
    assert s.with_values({"orientation.alpha_bar": np.float32(0.25)}).get("orientation.alpha_bar") == 0.25
    assert s.with_values({"transient.snapshot_times_s": np.array([1.0, 2.0])}).to_dict()["transient"][
        "snapshot_times_s"
    ] == [1.0, 2.0]


def test_a_false_answer_of_any_kind_stops_a_run():
    s = rodflow.Scenario.from_file(CASE).with_values({"numerics.cells": 50})
    h = rodflow.run(s, on_step=lambda info: np.bool_(info["step"] < 10))
    assert h.attrs["status"] == "interrupted" and h.attrs["steps"] == 10


def test_sensitivities_as_a_string_and_twice():
    one = rodflow.steady(CASE, sensitivities="orientation.alpha_bar", error_estimate=False)
    assert "sensitivities/orientation.alpha_bar/v" in one
    with pytest.raises(rodflow.InputError, match="twice"):
        rodflow.steady(CASE, sensitivities=["orientation.alpha_bar"] * 2)
    # A compound parameter unit is bracketed: Pa per kg/m3, not Pa/kg/m3.
    rho = rodflow.steady(CASE, sensitivities=["rheology.bulk_density_kg_m3"], error_estimate=False)
    assert rho["sensitivities/rheology.bulk_density_kg_m3/p"].attrs["units"] == "Pa/(kg/m3)"


def test_a_steady_result_writes_back_as_netcdf(tmp_path):
    ds = rodflow.steady(CASE)
    out = tmp_path / "again.nc"
    ds.to_netcdf(out, engine="h5netcdf")
    again = xr.open_dataset(out, engine="h5netcdf")
    assert np.array_equal(again.v.values, ds.v.values)
    assert again.attrs["under_resolved"] == ds.attrs["under_resolved"] == 0


def test_check_of_a_homogeneous_scene():
    c = rodflow.Scenario.from_file(REPO / "scenarios" / "scenes" / "homogeneous-simple-shear.json").check()
    assert c["geometry"] == "homogeneous"
    assert np.asarray(c["velocity_gradient_per_s"]).shape == (3, 3)
    # The isotropic start: a_3 = 1/3.
    assert c["initial_a3"] == pytest.approx(1 / 3)


def test_errors_and_scenarios_pickle():
    import pickle

    d = rodflow.Diagnosis("no steady flow", "static", 0.1)
    again = pickle.loads(pickle.dumps(d))
    assert (again.kind, again.height_m, str(again)) == ("static", 0.1, "no steady flow")
    e = pickle.loads(pickle.dumps(rodflow.ScenarioError("bad", "a.b", "1", ">= 2")))
    assert (e.field, e.value, e.allowed) == ("a.b", "1", ">= 2")
    s = rodflow.Scenario.from_file(CASE)
    assert pickle.loads(pickle.dumps(s)) == s


def test_ctrl_c_during_the_first_solve_is_keyboard_interrupt():
    # The first result loads NumPy's C API; a Ctrl-C that arrived during the
    # solve must come out as KeyboardInterrupt, never as a Rust panic.
    program = (
        "import os, signal, threading, rodflow\n"
        f"s = rodflow.Scenario.from_file({str(CASE)!r}).with_values({{'numerics.cells': 40000}})\n"
        "threading.Timer(0.02, lambda: os.kill(os.getpid(), signal.SIGINT)).start()\n"
        "rodflow.steady(s)\n"
    )
    import sys

    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, cwd="/")
    assert done.returncode != 0
    assert "KeyboardInterrupt" in done.stderr, done.stderr
    assert "Panic" not in done.stderr and "panicked" not in done.stderr, done.stderr


def test_rods_that_tumble_have_no_steady_orientation():
    # Without randomisation (ψ = 0) rods with λ < 1 follow Jeffery orbits in
    # shear: no steady orientation exists, a diagnosis (the CLI's exit 3).
    tumbling = rodflow.Scenario.from_file(CASE).with_values({"grains.psi": 0.0})
    with pytest.raises(rodflow.Diagnosis) as e:
        rodflow.steady(tumbling)
    assert e.value.kind == "unsettled"
    assert "tumble" in str(e.value)
    # `check` still reports the scenario, and says why it has no bulk.
    c = tumbling.check()
    assert "bulk_a3" not in c and "no equilibrium" in c["no_bulk_orientation"]


def test_a_homogeneous_equilibrium_is_checked_with_the_integrators_tolerance():
    # It is the end of a time integration (docs/model.md Sec. 7.1): ten
    # times the integrator's error scale atol + rtol, as a run's snapshots.
    s = rodflow.Scenario.from_file(REPO / "scenarios" / "scenes" / "homogeneous-simple-shear.json")
    t = s.to_dict()["transient"]
    ds = rodflow.steady(s)
    assert ds.attrs["admissibility_tolerance"] == pytest.approx(10 * (t["atol"] + t["rtol"]), rel=1e-15)
    assert abs(np.trace(ds.A.values[0]) - 1) < 1e-12


def test_an_unknown_kernel_path_is_refused_at_import():
    # RODFLOW_KERNELS takes `auto` or `baseline` (README, "Performance"); any
    # other value is refused with the variable and its values named, as the
    # CLI refuses it with exit code 2.
    import sys

    env = dict(os.environ, RODFLOW_KERNELS="avx512")
    done = subprocess.run(
        [sys.executable, "-c", "import rodflow"], capture_output=True, text=True, env=env, cwd="/"
    )
    assert done.returncode != 0
    assert "RODFLOW_KERNELS" in done.stderr and "auto, baseline" in done.stderr, done.stderr
    env["RODFLOW_KERNELS"] = "baseline"
    done = subprocess.run(
        [sys.executable, "-c", "import rodflow"], capture_output=True, text=True, env=env, cwd="/"
    )
    assert done.returncode == 0, done.stderr
