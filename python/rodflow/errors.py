"""The exceptions and warnings of rodflow.

Every failure of a solve is one of these, never a crash of the interpreter:

- ``ScenarioError`` (a ``ValueError``): a scenario field is invalid;
  ``.field`` is its dotted path, ``.value`` the value given, ``.allowed``
  the allowed range.
- ``InputError`` (a ``ValueError``): other invalid input (an argument, a
  fit file).
- ``Diagnosis``: the request is physically impossible (no steady flow at
  this slope) or the result is not a state of the model; ``.kind`` is one
  of ``static``, ``runaway``, ``no_shear``, ``unsettled``,
  ``inadmissible``, and ``.height_m`` the height (m) it names, if any;
  after a run, ``.result`` holds the history up to the diagnosis.
- ``SolverError``: anything else (a solver that did not converge, I/O).
"""

from __future__ import annotations

from typing import Any, Optional


class RodflowError(Exception):
    """The base class of rodflow's exceptions."""

    def __str__(self) -> str:
        # The message; the other arguments are for pickling.
        return str(self.args[0]) if self.args else ""


class InputError(RodflowError, ValueError):
    """Invalid input (an argument, a fit file)."""


class ScenarioError(InputError):
    """A scenario field is invalid.

    Attributes: ``field`` (dotted path, e.g. ``orientation.alpha_bar``),
    ``value`` (as given) and ``allowed`` (the allowed range), each None
    where the error has none.
    """

    def __init__(
        self,
        message: str,
        field: Optional[str] = None,
        value: Optional[str] = None,
        allowed: Optional[str] = None,
    ) -> None:
        # Every argument to Exception, so that the error pickles (a process pool).
        super().__init__(message, field, value, allowed)
        self.field = field
        self.value = value
        self.allowed = allowed


class Diagnosis(RodflowError):
    """A physically impossible request, or a result that is not a state of
    the model (docs/model.md Sec. 7.1).

    Attributes: ``kind`` (``static``, ``runaway``, ``no_shear``,
    ``unsettled`` or ``inadmissible``) and ``height_m`` (m above the bed,
    or None).
    """

    def __init__(
        self,
        message: str,
        kind: str,
        height_m: Optional[float] = None,
        result: Any = None,
    ) -> None:
        super().__init__(message, kind, height_m, result)
        self.kind = kind
        self.height_m = height_m
        #: For a run that ended in the diagnosis, its history (as ``run``
        #: returns it, with ``status = "diagnosis"``); else None.
        self.result = result


class SolverError(RodflowError):
    """A solve that failed for another reason (no convergence, I/O)."""


class RodflowWarning(UserWarning):
    """A warning about a result (an error estimate that failed, a boundary
    layer the grid does not resolve)."""
