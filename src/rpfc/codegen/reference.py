"""The generated step's status and fail-safe, written in Python on top of the library's
step: the reference the exported C is tested against.

A step is refused as a whole (the state is unchanged) when an input the law reads is
not finite, when the pitch or the roll is within
:data:`~rpfc.codegen.flight.PITCH_MARGIN_DEG` of 90 deg or beyond (flight controller), or
when the command or the carried state would not be finite; the outputs are then the
fallback command below. An accepted step is ``saturated`` when a bound acted.
A reset is refused (the state unchanged) when an entry of x0 it reads is not finite,
and for the flight controller also at a pitch or roll a step refuses.

:class:`FlightReference` and :class:`ControllerReference` add the fail-safe contract of
the exported step (docs/guide/export-c.md): the ``initialised`` guard, the count of
refused steps in a row, the fallback command (the last valid one for up to ``hold_steps``
refusals, then the hover command) and the re-initialised resume; :func:`params_status`
validates runtime gains as ``NAME_params_check`` does.
"""

from __future__ import annotations

import math
from typing import Any, Generic, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.codegen.export import GAIN_RANGE
from rpfc.codegen.flight import HOLD_TIME, PITCH_MARGIN_DEG
from rpfc.codegen.gains import matrix_kind
from rpfc.control.law import LoopDesign, LoopLaw, StateT, initial_state, law_step
from rpfc.quadrotor.cascade import (
    FlightControllerDesign,
    FlightControllerState,
    flight_control_initial_state,
    flight_control_step,
)
from rpfc.quadrotor.limits import limit_force_into, priority_mixer_into

__all__ = [
    "REFUSALS_MAX",
    "ControllerReference",
    "FlightReference",
    "flight_reset_status",
    "flight_step_status",
    "hover_command",
    "loop_reset_status",
    "loop_step_status",
    "params_status",
]

#: The refusal count saturates here (``NAME_REFUSALS_MAX``).
REFUSALS_MAX = 32767
ERRORS = frozenset(
    {"input_rejected", "output_nonfinite", "state_nonfinite", "pitch_rejected", "roll_rejected"}
)

FloatArray = NDArray[np.float64]


def _finite_state(state: object) -> bool:
    for key in ("z", "u0", "u1", "sigma", "u"):
        v = getattr(state, key, None)
        if v is not None and not np.all(np.isfinite(v)):
            return False
    return True


def loop_reset_status(design: LoopDesign, x0: ArrayLike, *, s_used: list[int] | None = None) -> str:
    """The status of the exported controller's reset: ``"ok"``, or ``"input_rejected"``
    when an entry of ``x0`` that ``S x0`` reads (``s_used``; all by default) is not
    finite. A PFC reset reads no state."""
    if getattr(design, "switching_matrix", None) is None:
        return "ok"
    xv = np.asarray(x0, dtype=float)
    used = xv if s_used is None else xv[s_used]
    return "ok" if bool(np.all(np.isfinite(used))) else "input_rejected"


def loop_step_status(
    design: LoopLaw[StateT],
    state: StateT,
    u_last: ArrayLike,
    x: ArrayLike,
    yc: ArrayLike,
    *,
    x_used: list[int] | None = None,
    yc_used: list[int] | None = None,
) -> tuple[FloatArray, str, StateT]:
    """``(u, status, new state)`` of the exported controller's step.

    ``x_used`` / ``yc_used``: the inputs the law reads (all by default).
    """
    xv, ycv = np.asarray(x, dtype=float), np.asarray(yc, dtype=float)
    xs = xv if x_used is None else xv[x_used]
    ys = ycv if yc_used is None else ycv[yc_used]
    last = np.asarray(u_last, dtype=float)
    if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(ys))):
        return last, "input_rejected", state
    if x_used is not None:  # an unread input only meets zero gains: it does not matter
        xv = np.where(np.isin(np.arange(xv.size), x_used), xv, 0.0)
    if yc_used is not None:
        ycv = np.where(np.isin(np.arange(ycv.size), yc_used), ycv, 0.0)
    with np.errstate(all="ignore"):
        u, new = law_step(design, state, xv, ycv, check=False)
    if not np.all(np.isfinite(u)):
        return last, "output_nonfinite", state
    if not _finite_state(new):
        return last, "state_nonfinite", state
    active = getattr(new, "active", None)
    return u, ("saturated" if active is not None and bool(np.any(active)) else "ok"), new


def hover_command(design: FlightControllerDesign) -> FloatArray:
    """The safe hover command: every rotor at the hover speed, within the rotor limits."""
    w = design.params.hover_speed
    if design.limits is not None:
        w = min(max(w, design.limits.omega_min), design.limits.omega_max)
    return np.full(4, w)


def flight_reset_status(x0: ArrayLike) -> str:
    """The status of the exported flight controller's reset, the checks of the vehicle
    state its step makes too (:func:`flight_step_status`): ``"input_rejected"`` when
    ``x0[0..11]`` is not finite, ``"pitch_rejected"`` (``"roll_rejected"``) within the
    margin of 90 deg or beyond, else ``"ok"``."""
    xv = np.asarray(x0, dtype=float)
    if not np.all(np.isfinite(xv[:12])):
        return "input_rejected"
    window = math.cos(math.radians(90.0 - PITCH_MARGIN_DEG))
    if math.cos(xv[7]) < window:
        return "pitch_rejected"
    if math.cos(xv[6]) < window:
        return "roll_rejected"
    return "ok"


def flight_step_status(
    design: FlightControllerDesign,
    state: FlightControllerState,
    omega_last: ArrayLike,
    x: ArrayLike,
    zeta_c: ArrayLike,
) -> tuple[FloatArray, str, FlightControllerState, FloatArray]:
    """``(omega_c, status, new state, new last valid command)`` of the exported flight
    controller's step."""
    xv, zc = np.asarray(x, dtype=float), np.asarray(zeta_c, dtype=float)
    last = np.asarray(omega_last, dtype=float)
    hover = hover_command(design)
    checked = "ok" if np.all(np.isfinite(zc)) else "input_rejected"
    if checked == "ok":
        checked = flight_reset_status(xv)  # the state's checks, as a reset's
    if checked != "ok":
        return hover, checked, state, last
    with np.errstate(all="ignore"):
        out, new = flight_control_step(design, state, xv, zc)
    sat = bool(out.clipped) or out.thrust_given_up != 0.0
    for st in (new.translational, new.rotational):
        active = getattr(st, "active", None)
        sat = sat or (active is not None and bool(np.any(active)))
    lim = design.limits
    signals = [out.force, out.moment, np.array([out.thrust, out.thrust_given_up])]
    signals.append(out.attitude_command)
    if lim is not None:
        p = design.param_vector
        f_a, m_a, w = np.empty(3), np.empty(3), np.empty(4)
        with np.errstate(all="ignore"):
            limit_force_into(out.force, p, lim.max_tilt, lim.min_thrust, lim.max_thrust, f_a)
            priority_mixer_into(out.thrust, out.moment, p, lim.omega_min, lim.omega_max, w, m_a)
        sat = sat or bool(np.any(f_a != out.force)) or bool(np.any(m_a != out.moment))
        signals += [f_a, m_a]
    if not np.all(np.isfinite(out.rotor_command)):
        return hover, "output_nonfinite", state, last
    if not (
        _finite_state(new.translational)
        and _finite_state(new.rotational)
        and all(np.all(np.isfinite(v)) for v in signals)
    ):
        return hover, "state_nonfinite", state, last
    return out.rotor_command, ("saturated" if sat else "ok"), new, out.rotor_command


class FlightReference:
    """The exported flight controller (``NAME_reset`` / ``NAME_step``) with its fail-safe
    contract, in Python.

    Attributes mirror the C state: ``initialised``, ``refusals`` (refused steps in a row),
    ``reinit`` (the next accepted step starts from a re-initialised state), ``omega_last``.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.codegen.flight import with_rotor_limits
    >>> from rpfc.quadrotor import hover_state
    >>> ref = FlightReference(with_rotor_limits(rpfc.paper_scenario("rpfc", 2)
    ...                                         .flight_controller(), 50, 2000))
    >>> x = hover_state(ref.design.params)
    >>> ref.step(x, np.zeros(3))[1]
    'not_initialised'
    >>> ref.reset(x), ref.step(x, np.zeros(3))[1], ref.refusals
    ('ok', 'ok', 0)
    """

    def __init__(self, design: FlightControllerDesign) -> None:
        self.design = design
        self.hover = hover_command(design)
        self.hold_steps = max(1, round(HOLD_TIME / design.translational.model.dt))
        self.initialised = False
        self.state: FlightControllerState | None = None  # set by an accepted reset
        self.omega_last = self.hover.copy()
        self.refusals = 0
        self.reinit = False

    def reset(self, x0: ArrayLike) -> str:
        """``NAME_reset``: a status; a refused reset changes nothing."""
        status = flight_reset_status(x0)
        if status == "ok":
            self.state = flight_control_initial_state(self.design, np.asarray(x0, dtype=float))
            self.omega_last = self.hover.copy()
            self.refusals, self.reinit, self.initialised = 0, False, True
        return status

    def step(self, x: ArrayLike, zeta_c: ArrayLike) -> tuple[FloatArray, str]:
        """``NAME_step``: ``(omega_c, status)``."""
        if not self.initialised:
            return self.hover.copy(), "not_initialised"
        xv, zc = np.asarray(x, dtype=float), np.asarray(zeta_c, dtype=float)
        state = self.state
        assert state is not None  # initialised: an accepted reset set it
        if self.reinit and np.all(np.isfinite(zc)) and flight_reset_status(xv) == "ok":
            state = flight_control_initial_state(self.design, xv)
        om, status, new, _ = flight_step_status(self.design, state, self.omega_last, xv, zc)
        if status in ERRORS:
            self.refusals = min(self.refusals + 1, REFUSALS_MAX)
            if self.refusals > self.hold_steps or status in ("pitch_rejected", "roll_rejected"):
                self.reinit = True
            out = self.omega_last if self.refusals <= self.hold_steps else self.hover
            return out.copy(), status
        self.state, self.omega_last = new, om
        self.refusals, self.reinit = 0, False
        return om.copy(), status


class ControllerReference(Generic[StateT]):
    """The exported controller (``NAME_reset`` / ``NAME_step``) with its fail-safe contract:
    before a reset a step returns 0 and ``"not_initialised"``; a refused step keeps the
    last valid command and counts ``refusals``. ``x_used``, ``yc_used``, ``s_used`` as
    for :func:`loop_step_status` and :func:`loop_reset_status`."""

    def __init__(
        self,
        design: LoopLaw[StateT],
        *,
        x_used: list[int] | None = None,
        yc_used: list[int] | None = None,
        s_used: list[int] | None = None,
    ) -> None:
        self.design = design
        self.nu = int(np.asarray(design.Kx).shape[0])
        self.x_used, self.yc_used, self.s_used = x_used, yc_used, s_used
        self.initialised = False
        self.state: StateT | None = None  # set by an accepted reset
        self.u_last = np.zeros(self.nu)
        self.refusals = 0

    def reset(self, x0: ArrayLike) -> str:
        """``NAME_reset``: a status; a refused reset changes nothing."""
        status = loop_reset_status(self.design, x0, s_used=self.s_used)
        if status == "ok":
            xv = np.nan_to_num(np.asarray(x0, dtype=float))  # unread entries: any value
            self.state = initial_state(self.design, xv)
            self.u_last = np.zeros(self.nu)
            self.refusals, self.initialised = 0, True
        return status

    def step(self, x: ArrayLike, yc: ArrayLike) -> tuple[FloatArray, str]:
        """``NAME_step``: ``(u, status)``."""
        if not self.initialised:
            return np.zeros(self.nu), "not_initialised"
        state = cast(StateT, self.state)  # a reset set it (a law's state may be None)
        u, status, new = loop_step_status(
            self.design, state, self.u_last, x, yc, x_used=self.x_used, yc_used=self.yc_used
        )
        if status in ERRORS:
            self.refusals = min(self.refusals + 1, REFUSALS_MAX)
            return self.u_last.copy(), status
        self.state, self.u_last, self.refusals = new, u, 0
        return u.copy(), status


def params_status(
    defaults: dict[str, ArrayLike], candidate: dict[str, ArrayLike], precision: str = "double"
) -> str:
    """The status of ``NAME_params_check``: ``"ok"``, or ``"gains_rejected"`` when a gain
    is not finite, has another sign than the design's (or is not 0 where it is 0) or is
    more than :data:`~rpfc.codegen.export.GAIN_RANGE` times larger or smaller in
    magnitude; or when a limit is NaN, a lower bound exceeds its upper one or a rate is
    negative (infinite limits are allowed). Tables by name (``T_Kx``, ``lower``, ...), in
    the export's precision.

    Examples
    --------
    >>> params_status({"Kx": [[2.0, -1.0]]}, {"Kx": [[4.0, -0.5]]})
    'ok'
    >>> params_status({"Kx": [[2.0, -1.0]]}, {"Kx": [[4.0, 0.5]]})
    'gains_rejected'
    """
    dt: Any = np.float64 if precision == "double" else np.float32
    rng = dt(GAIN_RANGE)
    with np.errstate(all="ignore"):
        for key, dv in defaults.items():
            d: Any = np.asarray(dv, dtype=dt)
            v: Any = np.asarray(candidate[key], dtype=dt)
            kind = matrix_kind(key)
            if kind == "gain" and not np.all(np.isfinite(v)):
                return "gains_rejected"
            if kind == "gain":
                zero = d == 0
                if np.any(v[zero] != 0):
                    return "gains_rejected"
                nz = ~zero
                dn, vn = d[nz], v[nz]
                if np.any((vn == 0) | ((vn > 0) != (dn > 0))):
                    return "gains_rejected"
                if np.any(np.abs(vn) > rng * np.abs(dn)) or np.any(np.abs(vn) * rng < np.abs(dn)):
                    return "gains_rejected"
            elif kind == "lower":
                up: Any = np.asarray(candidate[key[: -len("lower")] + "upper"], dtype=dt)
                if not np.all(v <= up):  # NaN fails
                    return "gains_rejected"
                if np.any(v == np.inf) or np.any(up == -np.inf):  # no input would be allowed
                    return "gains_rejected"
            elif kind == "rate" and not np.all(v >= 0):
                return "gains_rejected"
    return "ok"
