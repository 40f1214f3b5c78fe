"""Position commands: components with the interface ``command(t) -> zeta_c``.

The contract (users may add their own): a command is any object with a method
``__call__(self, t: ndarray) -> ndarray`` that maps an array of times (s, shape (K,))
to inertial NED positions (m, shape (K, 3)). It must be a pure function of time.
The simulators evaluate it once for all samples before the flight.

Each built-in component is one scalar formula, ``*_sample_into(..., t, out)``, written
once: the component's ``__call__`` runs it over the times (compiled by numba when it is
installed) and the batch kernel of :mod:`rpfc.campaign.batch` runs it sample by sample
through :func:`command_sample_into`, from the component's :meth:`parameters` vector
(layout :data:`COMMAND_PARAMETERS`; codes from :data:`rpfc.sim.kinds.COMMAND_KINDS`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable, njit
from rpfc.sim.kinds import COMMAND_KINDS

__all__ = [
    "COMMAND_COMPONENTS",
    "COMMAND_KEYS",
    "COMMAND_PARAMETERS",
    "PAPER_AMPLITUDE",
    "PAPER_COMMAND_FREQUENCY",
    "AsPrintedCommand",
    "Command",
    "HoverCommand",
    "PaperCommand",
    "StepCommand",
    "command_sample_into",
]

FloatArray = NDArray[np.float64]

#: Layout of a built-in command's parameter vector (:meth:`PaperCommand.parameters`...):
#: the kind's index in COMMAND_KINDS, (c_x, c_y, c_z) m (the position for "hover"),
#: angular frequency rad/s, step start s.
COMMAND_PARAMETERS = (
    "code",
    "amplitude_x",
    "amplitude_y",
    "amplitude_z",
    "angular_frequency",
    "start",
)
CMD_CODE, CMD_AMPLITUDE, CMD_ANGULAR_FREQUENCY, CMD_START = 0, 1, 4, 5
PAPER = COMMAND_KINDS.index("paper")
AS_PRINTED = COMMAND_KINDS.index("as-printed")
HOVER = COMMAND_KINDS.index("hover")
STEP = COMMAND_KINDS.index("step")


#: The paper's command amplitude (c_x, c_y, c_z), m (Table 1), and w_c, rad/s: the one set
#: of defaults of the components and of the ``[command]`` keys.
PAPER_AMPLITUDE: tuple[float, float, float] = (2.5, 2.5, 2.0)
PAPER_COMMAND_FREQUENCY = 2.0 * math.pi / 100.0


@jitable
def paper_sample_into(cx: float, cy: float, cz: float, w: float, t: float, out: FloatArray) -> None:
    """zeta_c(t) = [c_x sin(w t); c_y (1 - cos(w t)); -c_z] (eq. 90, fitted), m."""
    wt = w * t
    out[0] = cx * math.sin(wt)
    out[1] = cy * (1.0 - math.cos(wt))
    out[2] = -cz


@jitable
def as_printed_sample_into(
    cx: float, cy: float, cz: float, w: float, t: float, out: FloatArray
) -> None:
    """zeta_c(t) = [c_x sin(w t); c_y cos(w t); +c_z] (eq. 90 as printed), m."""
    wt = w * t
    out[0] = cx * math.sin(wt)
    out[1] = cy * math.cos(wt)
    out[2] = cz


@jitable
def step_sample_into(
    cx: float, cy: float, cz: float, start: float, t: float, out: FloatArray
) -> None:
    """zeta_c(t) = (c_x, c_y, c_z) for t >= start, else 0, m."""
    on = 1.0 if t >= start else 0.0
    out[0] = on * cx
    out[1] = on * cy
    out[2] = on * cz


@jitable
def command_sample_into(p: FloatArray, t: float, out: FloatArray) -> None:
    """zeta_c(t) (3,) of the built-in command whose parameter vector is ``p``."""
    code = int(p[CMD_CODE])
    a = CMD_AMPLITUDE
    if code == PAPER:
        paper_sample_into(p[a], p[a + 1], p[a + 2], p[CMD_ANGULAR_FREQUENCY], t, out)
    elif code == AS_PRINTED:
        as_printed_sample_into(p[a], p[a + 1], p[a + 2], p[CMD_ANGULAR_FREQUENCY], t, out)
    elif code == STEP:
        step_sample_into(p[a], p[a + 1], p[a + 2], p[CMD_START], t, out)
    else:  # hover: hold the position
        out[0] = p[a]
        out[1] = p[a + 1]
        out[2] = p[a + 2]


def _commands_into_py(p: FloatArray, t: FloatArray, out: FloatArray) -> None:
    for k in range(t.shape[0]):
        command_sample_into(p, t[k], out[k])


@functools.cache
def _commands_into() -> Callable[..., None]:
    """The compiled loop over the times, made on first use (importing this module
    compiles nothing and loads no numba)."""
    return njit(_commands_into_py)


def _evaluate(p: FloatArray, t: FloatArray) -> FloatArray:
    """The command of parameters ``p`` at the times ``t``, shape (K, 3)."""
    tv = np.ascontiguousarray(np.asarray(t, dtype=np.float64).reshape(-1))
    out = np.empty((tv.size, 3))
    _commands_into()(p, tv, out)
    return out


@runtime_checkable
class Command(Protocol):
    """Interface of a position command: times (s) -> positions (m), shape (K, 3).

    Examples
    --------
    Any object with such a ``__call__`` is a command, e.g. a climb at 0.5 m/s (NED: up is
    negative z):

    >>> class Climb:
    ...     def __call__(self, t):
    ...         t = np.asarray(t, dtype=float)
    ...         return np.column_stack([np.zeros_like(t), np.zeros_like(t), -0.5 * t])
    >>> isinstance(Climb(), Command), isinstance(StepCommand(), Command)
    (True, True)
    >>> Climb()(np.array([1.0, 2.0])).tolist()
    [[0.0, 0.0, -0.5], [0.0, 0.0, -1.0]]
    """

    def __call__(self, t: FloatArray) -> FloatArray:  # pragma: no cover - protocol
        """Positions at the times ``t``."""
        ...


@dataclass(frozen=True)
class _Sinusoid:
    """The fields and the parameter vector of the two sinusoidal commands (eq. 90 as read
    and as printed), which differ only in their kind."""

    amplitude: tuple[float, float, float] = PAPER_AMPLITUDE
    angular_frequency: float = PAPER_COMMAND_FREQUENCY
    code: ClassVar[int]
    kind: ClassVar[str]
    keys: ClassVar[tuple[str, ...]] = ("amplitude", "angular_frequency")

    def parameters(self) -> FloatArray:
        """Parameter vector (layout :data:`COMMAND_PARAMETERS`).

        Returns
        -------
        ndarray, shape (6,)
            The kind's code (:data:`~rpfc.sim.kinds.COMMAND_KINDS` index), then its
            values in the layout of :data:`COMMAND_PARAMETERS` (m, rad/s, s).
        """
        return np.array([self.code, *self.amplitude, self.angular_frequency, 0.0])

    def __call__(self, t: FloatArray) -> FloatArray:
        return _evaluate(self.parameters(), t)


@dataclass(frozen=True)
class PaperCommand(_Sinusoid):
    """The paper's command (eq. 90, fitted reading):
    ``[c_x sin(w t); c_y (1 - cos(w t)); -c_z]``.

    Attributes
    ----------
    amplitude : tuple of 3 float
        (c_x, c_y, c_z), m.
    angular_frequency : float
        w_c, rad/s.

    Examples
    --------
    >>> PaperCommand()(np.array([0.0])).tolist()
    [[0.0, 0.0, -2.0]]
    """

    code: ClassVar[int] = PAPER
    kind: ClassVar[str] = "paper"


@dataclass(frozen=True)
class AsPrintedCommand(_Sinusoid):
    """Eq. 90 exactly as printed: ``[c_x sin(w t); c_y cos(w t); +c_z]`` (an erratum).

    From y(0) = 0 the ``c_y cos`` term is a 2.5 m step, and ``+c_z`` in NED asks for a
    downward acceleration; both controllers diverge with it.

    Attributes
    ----------
    amplitude : tuple of 3 float
        (c_x, c_y, c_z), m.
    angular_frequency : float
        w_c, rad/s.

    Examples
    --------
    >>> AsPrintedCommand()(np.array([0.0])).tolist()
    [[0.0, 2.5, 2.0]]
    """

    code: ClassVar[int] = AS_PRINTED
    kind: ClassVar[str] = "as-printed"


@dataclass(frozen=True)
class HoverCommand:
    """Hold a fixed position (default the origin).

    Attributes
    ----------
    position : tuple of 3 float
        The position held, m (NED).

    Examples
    --------
    >>> HoverCommand()(np.array([0.0, 1.0])).shape
    (2, 3)
    """

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    code: ClassVar[int] = HOVER
    kind: ClassVar[str] = "hover"
    keys: ClassVar[tuple[str, ...]] = ()  # the file's hover holds the start (origin)

    def parameters(self) -> FloatArray:
        """Parameter vector (layout :data:`COMMAND_PARAMETERS`; the position as amplitude).

        Returns
        -------
        ndarray, shape (6,)
            The kind's code (:data:`~rpfc.sim.kinds.COMMAND_KINDS` index), then its
            values in the layout of :data:`COMMAND_PARAMETERS` (m, rad/s, s).
        """
        return np.array([self.code, *self.position, 0.0, 0.0])

    def __call__(self, t: FloatArray) -> FloatArray:
        return _evaluate(self.parameters(), t)


@dataclass(frozen=True)
class StepCommand:
    """A step to ``amplitude`` (m, NED) at ``t >= start`` (s) from the origin.

    The defaults are those of ``[command]`` (:data:`PAPER_AMPLITUDE`, ``start = 0``), so
    that ``StepCommand()`` flies what ``kind = "step"`` alone flies.

    Attributes
    ----------
    amplitude : tuple of 3 float
        The target position, m (NED).
    start : float
        Step time, s.

    Examples
    --------
    >>> StepCommand((1.0, 0.0, -1.0), start=0.5)(np.array([0.0, 1.0])).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, -1.0]]
    """

    amplitude: tuple[float, float, float] = PAPER_AMPLITUDE
    start: float = 0.0
    code: ClassVar[int] = STEP
    kind: ClassVar[str] = "step"
    keys: ClassVar[tuple[str, ...]] = ("amplitude", "start")

    def parameters(self) -> FloatArray:
        """Parameter vector (layout :data:`COMMAND_PARAMETERS`).

        Returns
        -------
        ndarray, shape (6,)
            The kind's code (:data:`~rpfc.sim.kinds.COMMAND_KINDS` index), then its
            values in the layout of :data:`COMMAND_PARAMETERS` (m, rad/s, s).
        """
        return np.array([self.code, *self.amplitude, 0.0, self.start])

    def __call__(self, t: FloatArray) -> FloatArray:
        return _evaluate(self.parameters(), t)


#: The component of each ``[command] kind`` (one class per kind, in COMMAND_KINDS order):
#: a component's ``keys`` are the ``[command]`` keys it is built from (and reads).
COMMAND_COMPONENTS: dict[
    str, type[PaperCommand | AsPrintedCommand | HoverCommand | StepCommand]
] = {c.kind: c for c in (PaperCommand, AsPrintedCommand, HoverCommand, StepCommand)}
#: The ``[command]`` keys each kind reads (besides ``kind``).
COMMAND_KEYS: dict[str, tuple[str, ...]] = {k: c.keys for k, c in COMMAND_COMPONENTS.items()}
if tuple(COMMAND_COMPONENTS) != COMMAND_KINDS:  # pragma: no cover - a declaration error
    raise ImportError("COMMAND_COMPONENTS must list every command kind, in COMMAND_KINDS order")
