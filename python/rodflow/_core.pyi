"""Type stubs of the compiled module rodflow._core (python/src/lib.rs)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Mapping, Optional, Union

__version__: str

class Scenario:
    """A validated scenario (docs/scenarios.md); numbers in the units the
    field names say (``_m``, ``_deg``, ``_s``, …)."""

    def __init__(self, data: Union[Mapping[str, Any], str]) -> None:
        """From a dict with the fields of a scenario file, or its JSON text.
        Raises ``rodflow.ScenarioError`` naming the field."""
    @staticmethod
    def from_file(path: Union[str, PathLike[str]]) -> "Scenario":
        """Read and validate a scenario file."""
    def with_values(self, values: Mapping[str, Any]) -> "Scenario":
        """This scenario with the fields at the dotted paths set, e.g.
        ``{"orientation.alpha_bar": 0.004, "numerics.cells": 800}``."""
    def get(self, key: str) -> Optional[float]:
        """The number at a dotted path, or None."""
    def to_json(self) -> str:
        """The scenario as JSON text, every default filled in."""
    def to_dict(self) -> Dict[str, Any]:
        """The scenario as a dict, every default filled in."""
    def check(self) -> Dict[str, Any]:
        """The numbers ``rodflow check`` derives, in SI units: ``height_m``,
        ``alpha_m2``, ``bed_nu_m_s``, ``bulk_theta_deg``, ``bulk_a3``,
        ``flow_window_deg``, ``regime``, …"""

Described = Dict[str, Any]

def steady(
    scenario: Scenario,
    *,
    sensitivities: Optional[List[str]] = None,
    error_estimate: bool = True,
) -> Described:
    """The steady result as the description of its file."""

def run(
    scenario: Scenario,
    *,
    on_step: Optional[Callable[[Dict[str, Any]], Optional[bool]]] = None,
    error_estimate: bool = True,
) -> Described:
    """A run from rest, kept in memory, as the description of its file."""

def fit(
    path: Union[str, PathLike[str]],
    *,
    output: Optional[Union[str, PathLike[str]]] = None,
    force: bool = False,
) -> Dict[str, Any]:
    """``rodflow fit``: the report (the content of fit.json)."""
