"""Helpers the compiled module calls back into."""

from __future__ import annotations

import json
import math
import os
from typing import Any

from .errors import ScenarioError


def _plain(value: Any) -> Any:
    """A JSON-compatible stand-in for NumPy values and paths."""
    if hasattr(value, "tolist"):  # NumPy arrays and scalars
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise TypeError(f"{type(value).__name__} is not a scenario value")


def _check_finite(value: Any, field: str) -> None:
    """A ScenarioError naming `field` (a dotted path) for NaN or infinity."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(
            f"{field or 'scenario'} = {value}: must be a finite number",
            field or None,
            str(value),
            "a finite number",
        )
    if isinstance(value, dict):
        for k, v in value.items():
            _check_finite(v, f"{field}.{k}" if field else str(k))
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _check_finite(v, f"{field}[{i}]")


def to_json(value: Any, field: str = "") -> str:
    """``value`` (the value at the dotted path ``field``, "" for a whole
    scenario) as JSON text; NaN and infinities are a ScenarioError."""
    _check_finite(value, field)
    try:
        return json.dumps(value, allow_nan=False, default=_plain)
    except (TypeError, ValueError) as e:
        raise ScenarioError(f"{field or 'scenario'}: not a scenario value: {e}", field or None) from None
