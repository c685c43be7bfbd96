"""Helpers the compiled module calls back into."""

from __future__ import annotations

import json
import math
import os
from typing import Any

from .errors import ScenarioError


def _plain(value: Any) -> Any:
    """A JSON-compatible stand-in for NumPy scalars and paths."""
    if hasattr(value, "item"):  # NumPy scalars and 0-d arrays
        return value.item()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise TypeError(f"{type(value).__name__} is not a scenario value")


def _finite(value: Any, path: str) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(f"{path or 'value'} = {value}: must be a finite number", path or None, str(value), "a finite number")
    if isinstance(value, dict):
        for k, v in value.items():
            _finite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _finite(v, f"{path}[{i}]")


def to_json(value: Any) -> str:
    """``value`` as JSON text; NaN and infinities are a ScenarioError."""
    _finite(_plain(value) if hasattr(value, "item") else value, "")
    try:
        return json.dumps(value, allow_nan=False, default=_plain)
    except (TypeError, ValueError) as e:
        raise ScenarioError(f"not a scenario value: {e}") from None
