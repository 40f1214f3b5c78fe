"""Typed errors and warnings raised by rpfc.

Every error names the parameter at fault and, where one exists, the fix.

Examples
--------
>>> from rpfc.errors import DesignError
>>> issubclass(DesignError, ValueError)
True
"""

from __future__ import annotations

__all__ = [
    "ControllerStateError",
    "DesignError",
    "RpfcError",
    "ScenarioError",
    "SimulationError",
    "UnstableDesignWarning",
]


class RpfcError(Exception):
    """Base class of every error raised on purpose by rpfc."""


class DesignError(RpfcError, ValueError):
    """An offline design (plant, coincidence points, S, ...) or a step input is invalid."""


class ScenarioError(RpfcError, ValueError):
    """A scenario file or dictionary is invalid; the message names the key."""


class ControllerStateError(RpfcError, RuntimeError):
    """A stateful controller was used out of order (e.g. ``step`` before ``reset``)."""


class SimulationError(RpfcError, RuntimeError):
    """A simulation could not be run (not raised for divergence: that is a status)."""


class UnstableDesignWarning(UserWarning):
    """The designed closed loop has an eigenvalue on or outside the unit circle."""
