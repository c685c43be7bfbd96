"""rodflow in Python: dense flows of rod-like grains, solved in memory.

The same library as the ``rodflow`` command line, without files or process
starts::

    import rodflow
    s = rodflow.Scenario.from_file("scenarios/paper/alpha-0.01_nu-0.05.json")
    ds = rodflow.steady(s)                      # an xarray.Dataset, as /steady
    print(ds.v.isel(y=-1).item(), ds.attrs["surface_velocity_m_s_error"])
    ds2 = rodflow.steady(s.with_values({"orientation.alpha_bar": 0.004}))

Results carry the names, units and attributes of the HDF5 file the CLI
writes (docs/output.md). A variable of a subgroup is named by its path:
``sensitivities/orientation.alpha_bar/v`` in a steady result,
``steps/residual`` and ``steady/v`` in a run. Without xarray (or with
``xarray=False``) a result is a dict of NumPy arrays with the same names,
and its attributes under the key ``"attrs"``.

Solves release the GIL, so a ``concurrent.futures.ThreadPoolExecutor``
runs cases in parallel; Ctrl-C stops a run and raises KeyboardInterrupt.
Errors are exceptions of ``rodflow.errors`` (``ScenarioError``,
``Diagnosis``, ``SolverError``); see docs/python.md.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Dict, Iterable, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import Scenario
from .errors import (
    Diagnosis,
    InputError,
    RodflowError,
    RodflowWarning,
    ScenarioError,
    SolverError,
)

__version__ = _core.__version__

__all__ = [
    "Scenario",
    "steady",
    "run",
    "fit",
    "RodflowError",
    "InputError",
    "ScenarioError",
    "Diagnosis",
    "SolverError",
    "RodflowWarning",
]

try:  # xarray is optional
    import xarray as _xr
except ImportError:  # pragma: no cover - exercised by the fallback test
    _xr = None

Result = Any  # an xarray.Dataset, or a dict of NumPy arrays


def _scenario(scenario: Union[Scenario, dict, str, "os.PathLike[str]"]) -> Scenario:
    """A Scenario from a Scenario, a dict of fields or a file path."""
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, dict):
        return Scenario(scenario)
    if isinstance(scenario, (str, os.PathLike)):
        return Scenario.from_file(os.fspath(scenario))
    raise TypeError(f"expected a rodflow.Scenario, a dict or a path, got {type(scenario).__name__}")


def _flatten(tree: dict, main: str) -> tuple:
    """The variables and attributes of the described file ``tree`` as one
    flat namespace: the group ``main`` and the root unprefixed, every other
    group prefixed by its path (relative to ``main`` for its subgroups).
    Coordinates shared with ``main`` (same name and values) appear once."""
    variables: Dict[str, tuple] = {}
    attrs: Dict[str, Any] = dict(tree["attributes"])

    def walk(group: dict, prefix: str) -> None:
        for key, value in group["attributes"].items():
            if prefix + key in attrs:  # pragma: no cover - a layout that repeats a name
                raise SolverError(f"the result names the attribute {prefix + key} twice")
            attrs[prefix + key] = value
        for name, dims, data, vattrs in group["variables"]:
            data = np.asarray(data)
            is_coordinate = len(dims) == 1 and dims[0] == name
            if is_coordinate and name in variables:
                if np.array_equal(variables[name][1], data):
                    continue
                raise SolverError(f"coordinate {name} differs between groups")  # pragma: no cover
            key = name if (is_coordinate or not prefix) else prefix + name
            if key in variables:  # pragma: no cover - a layout that repeats a name
                raise SolverError(f"the result names {key} twice")
            variables[key] = (tuple(dims), data, dict(vattrs))
        for sub in group["groups"]:
            walk(sub, prefix + sub["name"] + "/")

    groups = {g["name"]: g for g in tree["groups"]}
    walk(groups[main], "")
    for name, group in groups.items():
        if name != main:
            walk(group, name + "/")
    return variables, attrs


def _result(tree: dict, main: str, use_xarray: Optional[bool]) -> Result:
    variables, attrs = _flatten(tree, main)
    if use_xarray is None:
        use_xarray = _xr is not None
    if use_xarray:
        if _xr is None:
            raise ImportError("xarray=True, but xarray is not installed")
        coords = {}
        data_vars = {}
        for name, (dims, data, vattrs) in variables.items():
            # xarray keeps `coordinates` as encoding, not as an attribute (as
            # when it opens the file).
            vattrs = {k: v for k, v in vattrs.items() if k != "coordinates"}
            target = coords if (len(dims) == 1 and dims[0] == name) else data_vars
            target[name] = _xr.Variable(dims, data, vattrs)
        return _xr.Dataset(data_vars, coords=coords, attrs=attrs)
    out: Dict[str, Any] = {name: data for name, (_, data, _) in variables.items()}
    out["attrs"] = attrs
    return out


def steady(
    scenario: Union[Scenario, dict, str, "os.PathLike[str]"],
    *,
    sensitivities: Optional[Sequence[str]] = None,
    error_estimate: bool = True,
    xarray: Optional[bool] = None,
) -> Result:
    """Solve a scenario for its steady flow, as ``rodflow steady`` does.

    Returns the ``/steady`` group of the file the CLI would write (with its
    root attributes: ``scenario``, ``status``, the boundary layer): node
    variables over ``y`` (m): ``v`` (m/s), ``p`` (Pa), ``A`` (1, over
    ``y, i, j``), ``theta`` (degree), ``nematic_order``, ``ordering``,
    ``eigenvalues``; face variables over ``y_face`` (m): ``shear_rate``
    (1/s), ``inertia_number``. Attributes include the error estimates
    (``surface_velocity_m_s_error``, …, unless ``error_estimate=False``)
    and the admissibility check's worst values.

    ``sensitivities``: dotted scenario paths (e.g.
    ``["orientation.alpha_bar"]``); adds ``sensitivities/<path>/<var>``, the
    exact derivatives of ``v``, ``p``, ``A``, ``theta``, ``nematic_order``
    and ``ordering``, in the variable's units per the parameter's.

    Raises ``ScenarioError`` for invalid input and ``Diagnosis`` when no
    steady flow exists (``.kind``, ``.height_m``).
    """
    if isinstance(sensitivities, str):
        sensitivities = [sensitivities]
    tree = _core.steady(
        _scenario(scenario),
        sensitivities=list(sensitivities) if sensitivities is not None else None,
        error_estimate=error_estimate,
    )
    return _result(tree, "steady", xarray)


def run(
    scenario: Union[Scenario, dict, str, "os.PathLike[str]"],
    *,
    snapshot_times: Optional[Iterable[float]] = None,
    on_step: Optional[Callable[[dict], Optional[bool]]] = None,
    error_estimate: bool = True,
    xarray: Optional[bool] = None,
) -> Result:
    """Integrate a scenario from rest, as ``rodflow run`` does, in memory.

    Returns the ``/transient`` group: node series over ``time`` (s) and
    ``y`` (m) (``v``, ``p``, ``A``, ``theta``, ``nematic_order``,
    ``ordering``), the per-step table as ``steps/<column>`` over ``step``
    (``steps/time``, ``steps/residual``, …), and after a steady ending the
    steady solver's result as ``steady/<var>``. The attribute ``status``
    says how the run ended: ``steady``, ``t_end`` or ``interrupted``.

    ``snapshot_times`` (s, increasing, > 0, at most ``transient.t_end_s``):
    when to record the fields, as the scenario's ``transient.snapshot_times_s``
    (validated like it); default the scenario's. ``on_step(info)`` is called after every step
    with a dict (``time_s``, ``step``, ``step_size_s``, ``residual``,
    ``surface_velocity_m_s``); a false answer (``False``, 0; not ``None``)
    stops the run, which
    then ends ``interrupted`` with every snapshot so far. An exception in
    the callback stops the run and is raised; so is KeyboardInterrupt.

    Raises ``Diagnosis`` when the run ends in one (no steady flow: the
    layer static or running away; a state that is not admissible), with
    the history up to it as ``.result`` (``status = "diagnosis"``).
    """
    scenario = _scenario(scenario)
    if snapshot_times is not None:
        if isinstance(snapshot_times, (str, bytes)):
            raise InputError("snapshot_times: a sequence of times in s, not a string")
        times = [float(t) for t in snapshot_times]
        scenario = scenario.with_values({"transient.snapshot_times_s": times})
    tree, diagnosis = _core.run(
        scenario,
        on_step=on_step,
        error_estimate=error_estimate,
    )
    result = _result(tree, "transient", xarray)
    if diagnosis is not None:
        message, kind, height_m = diagnosis
        raise Diagnosis(message, kind, height_m, result=result)
    return result


def fit(
    path: Union[str, "os.PathLike[str]"],
    *,
    output: Optional[Union[str, "os.PathLike[str]"]] = None,
    force: bool = False,
) -> dict:
    """Calibrate scenario parameters against measured profiles, as
    ``rodflow fit FIT.json`` does (docs/calibration.md).

    Returns the report (the content of ``fit.json``: the parameters with
    their values, standard errors and profile-likelihood intervals, the
    correlation, chi2 and the degrees of freedom). With ``output``, writes
    ``fit.json``, ``best.json`` and ``fit.h5`` into that folder as the CLI
    does (existing files only with ``force=True``).
    """
    return _core.fit(
        os.fspath(path),
        output=None if output is None else os.fspath(output),
        force=force,
    )
