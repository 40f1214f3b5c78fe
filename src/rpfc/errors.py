"""Typed errors and warnings raised by rpfc.

Every error names the parameter at fault and, where one exists, the fix.

Examples
--------
>>> from rpfc.errors import DesignError
>>> issubclass(DesignError, ValueError)
True
"""

from __future__ import annotations

from typing import ClassVar

#: Exit code of the ``rpfc`` command for invalid input (a key, a value, a path, a usage error).
EXIT_BAD_INPUT = 2
#: Exit code when the input asks for more memory than the budget (docs/failures.md).
EXIT_RESOURCE_BUDGET = 7
#: Exit code for a failure of the environment: disk full, permission denied, an
#: unreachable scheduler, a file system error.
EXIT_ENVIRONMENT = 8
#: Exit code for an unexpected error (a bug): one line, the traceback with ``--debug``.
EXIT_INTERNAL = 1
#: Exit code after Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130
#: Exit code of a command that finished its work (every output file written) but whose
#: standard output was closed by its reader (``rpfc simulate ... | head -1``): 128 + SIGPIPE,
#: what a shell reports for a program a closed pipe stopped.
EXIT_CLOSED_STDOUT = 141

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_CLOSED_STDOUT",
    "EXIT_ENVIRONMENT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_RESOURCE_BUDGET",
    "CampaignError",
    "ControllerStateError",
    "DesignError",
    "EnvironmentFailureError",
    "ResourceBudgetError",
    "RpfcError",
    "ScenarioError",
    "SimulationError",
    "TuneError",
    "UnstableDesignWarning",
]


class RpfcError(Exception):
    """Base class of every error raised on purpose by rpfc.

    Examples
    --------
    One ``except`` clause catches every rpfc error, whatever its kind:

    >>> import rpfc
    >>> try:
    ...     rpfc.load_scenario({"simulation": {"step": 1}})
    ... except rpfc.RpfcError as exc:
    ...     print(f"{type(exc).__name__}: {exc}")
    ScenarioError: unknown key simulation.step; allowed keys in [simulation]: ...
    >>> all(issubclass(e, RpfcError) for e in (DesignError, ScenarioError,
    ...                                        ControllerStateError, SimulationError))
    True
    >>> RpfcError.exit_code, ResourceBudgetError.exit_code, EnvironmentFailureError.exit_code
    (2, 7, 8)
    """

    #: The exit code of the ``rpfc`` command when this error ends it (docs/failures.md).
    exit_code: ClassVar[int] = EXIT_BAD_INPUT


class DesignError(RpfcError, ValueError):
    """An offline design (plant, coincidence points, S, ...) or a step input is invalid.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> design_pfc(DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0), [1], -1.0)
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: time_constant must be a positive number of seconds, got -1.0
    >>> issubclass(DesignError, ValueError)
    True
    """


class ScenarioError(RpfcError, ValueError):
    """A scenario file or dictionary is invalid; the message names the key.

    Examples
    --------
    >>> from rpfc.sim import SimulationSettings
    >>> SimulationSettings(duration=-1.0)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: simulation.duration must be positive (s), got -1.0
    """


class CampaignError(ScenarioError):
    """A campaign file or dictionary is invalid (its keys, its grid or random parameters,
    a run's scenario, a controller it cannot fly); the message names the key.

    A :class:`ScenarioError`, so that one clause catches a bad scenario and a bad
    campaign alike.

    Examples
    --------
    >>> from rpfc.campaign import load_campaign
    >>> load_campaign({"base": "paper-pfc-condition1", "seed": -1})
    Traceback (most recent call last):
    ...
    rpfc.errors.CampaignError: campaign file: seed must be a non-negative integer, got -1
    """


class TuneError(ScenarioError):
    """A tune file or dictionary is invalid; the message names the key.

    Examples
    --------
    >>> from rpfc.tuning.setup import validate_tune
    >>> validate_tune([])
    Traceback (most recent call last):
    ...
    rpfc.errors.TuneError: a tune file must be a table, got list
    >>> issubclass(TuneError, ScenarioError), TuneError.exit_code
    (True, 2)
    """


class ControllerStateError(RpfcError, RuntimeError):
    """A stateful controller was used out of order (e.g. ``step`` before ``reset``).

    Examples
    --------
    >>> from rpfc import RPFC, DiscreteModel
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> c = RPFC(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)
    >>> c.step([0.0, 0.0], [1.0])
    Traceback (most recent call last):
    ...
    rpfc.errors.ControllerStateError: RPFC.step called before reset(x0); call reset(x0) first
    """


class SimulationError(RpfcError, RuntimeError):
    """A simulation could not be run (not raised for divergence: that is a status).

    Examples
    --------
    >>> import rpfc
    >>> rpfc.simulate(rpfc.paper_scenario("pfc", 1), engine="fast")
    Traceback (most recent call last):
    ...
    rpfc.errors.SimulationError: engine must be one of 'auto', 'compiled', 'python', got 'fast'
    """


class UnstableDesignWarning(UserWarning):
    """The designed closed loop has an eigenvalue on or outside the unit circle.

    Examples
    --------
    A non-minimum-phase plant (zero at z = 2) with a first coincidence point at 1: the
    law inverts the plant, and the design is returned with a warning.

    >>> import warnings
    >>> from rpfc import DiscreteModel, closed_loop, design_pfc
    >>> m = DiscreteModel([[0.5, 0.0], [0.0, 0.8]], [[1.0], [1.0]], [[5.0, -4.0]], 0.1)
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     d = design_pfc(m, (1, 5, 10), 0.3)
    >>> caught[0].category.__name__, str(caught[0].message)
    ('UnstableDesignWarning', 'PFC closed loop A + B Kx is unstable (spectral radius 2 >= 1) ...')
    >>> closed_loop(d).stable
    False
    """


class ResourceBudgetError(RpfcError):
    """The input asks for more memory than the budget (:mod:`rpfc.budget`); the message
    names the key, the requested size and the limit. Checked before any work.

    Not a ``ValueError``: raised inside a declaration's validator it is not re-read as a
    type error, so it keeps its own exit code.

    Examples
    --------
    >>> from rpfc.budget import require
    >>> require("simulation.duration", 10**12, 8, "samples", budget=2**30)
    Traceback (most recent call last):
    ...
    rpfc.errors.ResourceBudgetError: simulation.duration asks for 1e+12 samples (7.28 TiB), ...
    """

    exit_code: ClassVar[int] = EXIT_RESOURCE_BUDGET


class EnvironmentFailureError(RpfcError, OSError):
    """The environment failed: disk full, permission denied, a file system error, an
    unreachable scheduler. Not the input's fault; the message names the path or address.

    Examples
    --------
    >>> EnvironmentFailureError("cannot write out.json: No space left on device").exit_code
    8
    """

    exit_code: ClassVar[int] = EXIT_ENVIRONMENT


def caller_stacklevel() -> int:
    """The ``stacklevel`` that makes a warning point at the first frame outside rpfc.

    :func:`warnings.warn` called with it from inside the package names the user's line,
    however deep the call chain (``PFC(...)`` -> ``design_pfc`` -> ``warnings.warn``).
    """
    import os
    import sys

    package_dir = os.path.dirname(os.path.abspath(__file__)) + os.sep
    frame = sys._getframe(1)  # the caller of this function (it will call warnings.warn)
    level = 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(package_dir):
        frame = frame.f_back  # type: ignore[assignment]
        level += 1
    return level
