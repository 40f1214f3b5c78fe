"""The generated step's status and fail-safe, written in Python on top of the library's
step: the reference the exported C is tested against.

A step is refused as a whole (the state is unchanged) when an input the law reads is
not finite, when the pitch is within :data:`~rpfc.codegen.flight.PITCH_MARGIN_DEG` of
90 deg (flight controller), or when the command or the carried state would not be
finite; the outputs are then the last valid command (a controller) or the hover
command (the flight controller). An accepted step is ``saturated`` when a bound acted.
A reset is refused (the state unchanged) when an entry of x0 it reads is not finite,
and for the flight controller also at a pitch a step refuses.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.codegen.flight import PITCH_MARGIN_DEG
from rpfc.control.law import law_step
from rpfc.quadrotor.cascade import FlightControllerDesign, flight_control_step
from rpfc.quadrotor.limits import limit_force_into, priority_mixer_into

__all__ = [
    "flight_reset_status",
    "flight_step_status",
    "hover_command",
    "loop_reset_status",
    "loop_step_status",
]

FloatArray = NDArray[np.float64]


def _finite_state(state: Any) -> bool:
    for key in ("z", "u0", "u1", "sigma", "u"):
        v = getattr(state, key, None)
        if v is not None and not np.all(np.isfinite(v)):
            return False
    return True


def loop_reset_status(design: Any, x0: ArrayLike, *, s_used: list[int] | None = None) -> str:
    """The status of the exported controller's reset: ``"ok"``, or ``"input_rejected"``
    when an entry of ``x0`` that ``S x0`` reads (``s_used``; all by default) is not
    finite. A PFC reset reads no state."""
    if getattr(design, "switching_matrix", None) is None:
        return "ok"
    xv = np.asarray(x0, dtype=float)
    used = xv if s_used is None else xv[s_used]
    return "ok" if bool(np.all(np.isfinite(used))) else "input_rejected"


def loop_step_status(
    design: Any,
    state: Any,
    u_last: ArrayLike,
    x: ArrayLike,
    yc: ArrayLike,
    *,
    x_used: list[int] | None = None,
    yc_used: list[int] | None = None,
) -> tuple[FloatArray, str, Any]:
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
    ``x0[0..11]`` is not finite, ``"pitch_rejected"`` within the pitch margin of 90 deg,
    else ``"ok"``."""
    xv = np.asarray(x0, dtype=float)
    if not np.all(np.isfinite(xv[:12])):
        return "input_rejected"
    if math.cos(xv[7]) < math.cos(math.radians(90.0 - PITCH_MARGIN_DEG)):
        return "pitch_rejected"
    return "ok"


def flight_step_status(
    design: FlightControllerDesign,
    state: Any,
    omega_last: ArrayLike,
    x: ArrayLike,
    zeta_c: ArrayLike,
) -> tuple[FloatArray, str, Any, FloatArray]:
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
