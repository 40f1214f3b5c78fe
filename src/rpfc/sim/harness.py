"""The plant side of a flight, per sample, written once for every engine.

The Python engine (:mod:`rpfc.sim.runner`) calls these functions as plain Python; the
compiled kernel (:mod:`rpfc.sim.compiled`, also run by the campaign batch kernel) runs
the same code under numba, inlined. ``opts`` has the layout
:data:`rpfc.sim.layout.OPTION_NAMES`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable
from rpfc.sim.layout import (
    MET_ISE,
    MET_MAX_ROTOR_SPEED,
    MET_MSV,
    OPT_ATTITUDE_SINGULAR,
    OPT_DELAY_STEPS,
    OPT_POSITION,
    OPT_TILT,
    OPT_TILT_STEPS,
    REC_ATTITUDE_COMMAND,
    REC_FORCE,
    REC_MOMENT,
    REC_ROTATIONAL_SIGMA,
    REC_ROTATIONAL_U0,
    REC_ROTATIONAL_U1,
    REC_ROTOR_COMMAND,
    REC_STATE,
    REC_TRANSLATIONAL_SIGMA,
    REC_TRANSLATIONAL_U0,
    REC_TRANSLATIONAL_U1,
    X_ANGLES,
    X_POSITION,
    X_ROTORS,
)
from rpfc.sim.result import FlightStatus

__all__ = [
    "actuate_into",
    "command_queue",
    "max_tilt_of",
    "metrics_sample_into",
    "record_sample_into",
    "status_code",
    "tilt_count_after",
]

FloatArray = NDArray[np.float64]

OK = FlightStatus.OK.code
NON_FINITE = FlightStatus.NON_FINITE.code
ATTITUDE_SINGULAR = FlightStatus.ATTITUDE_SINGULAR.code
POSITION_DIVERGED = FlightStatus.POSITION_DIVERGED.code
TILT_EXCEEDED = FlightStatus.TILT_EXCEEDED.code


@jitable
def command_queue(opts: FloatArray, x0: FloatArray) -> FloatArray:
    """The ring buffer of rotor commands in flight, (delay + 1, 4), filled with the
    initial rotor speeds ``x0[12:16]``."""
    queue = np.empty((int(opts[OPT_DELAY_STEPS]) + 1, 4))
    for j in range(queue.shape[0]):
        for i in range(4):
            queue[j, i] = x0[X_ROTORS + i]
    return queue


@jitable
def actuate_into(
    queue: FloatArray,
    k: int,
    command: FloatArray,
    omin: float,
    omax: float,
    saturated: FloatArray,
    w: FloatArray,
) -> None:
    """The plant's rotor inputs at sample ``k``: the command of sample ``k - delay``
    (ring buffer ``queue``, see :func:`command_queue`) saturated to
    ``[omin, omax]`` (rad/s, ``opts[OPT_OMEGA_MIN]``, ``opts[OPT_OMEGA_MAX]``) into
    ``w[0:4]``; ``saturated`` counts the saturated samples of each rotor."""
    depth = queue.shape[0]
    slot = k % depth if depth > 1 else 0  # (no integer division without a delay)
    for i in range(4):
        queue[slot, i] = command[i]
    old = (k + 1) % depth if depth > 1 else slot
    for i in range(4):
        a = queue[old, i]
        if a < omin:
            a = omin
            saturated[i] += 1.0
        elif a > omax:
            a = omax
            saturated[i] += 1.0
        w[i] = a


@jitable
def tilt_count_after(x: FloatArray, opts: FloatArray, count: int) -> int:
    """Consecutive samples with |roll| or |pitch| beyond the tilt limit, after ``x``."""
    roll, pitch = x[X_ANGLES], x[X_ANGLES + 1]
    if abs(roll) > opts[OPT_TILT] or abs(pitch) > opts[OPT_TILT]:
        return count + 1
    return 0


@jitable
def status_code(x: FloatArray, opts: FloatArray, tilt_count: int) -> int:
    """The :attr:`FlightStatus.code` after a step: non-finite state, attitude singular,
    tilt exceeded for too long, position diverged (checked in this order), else OK."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return NON_FINITE
    if abs(x[X_ANGLES + 1]) >= opts[OPT_ATTITUDE_SINGULAR]:
        return ATTITUDE_SINGULAR
    if tilt_count >= opts[OPT_TILT_STEPS]:
        return TILT_EXCEEDED
    px, py, pz = x[X_POSITION], x[X_POSITION + 1], x[X_POSITION + 2]
    if math.sqrt(px * px + py * py + pz * pz) > opts[OPT_POSITION]:
        return POSITION_DIVERGED
    return OK


@jitable
def record_sample_into(
    rec: FloatArray,
    samples: int,
    k: int,
    x: FloatArray,
    eta_c: FloatArray,
    omega_c: FloatArray,
    f_u: FloatArray,
    moment: FloatArray,
    u0t: FloatArray,
    u1t: FloatArray,
    sigma_t: FloatArray,
    u0r: FloatArray,
    u1r: FloatArray,
    sigma_r: FloatArray,
) -> None:
    """Write sample ``k`` into the flat record ``rec`` of ``samples`` rows, in its final
    layout (each column block one contiguous (samples, width) array;
    :func:`rpfc.sim.layout.record_views`): the state, eta_c, O_c, f_u, M_c and both
    loops' u0, u1, sigma."""
    for i in range(x.shape[0]):
        rec[REC_STATE * samples + k * x.shape[0] + i] = x[i]
    for i in range(4):
        rec[REC_ROTOR_COMMAND * samples + 4 * k + i] = omega_c[i]
    for i in range(3):
        j = 3 * k + i
        rec[REC_ATTITUDE_COMMAND * samples + j] = eta_c[i]
        rec[REC_FORCE * samples + j] = f_u[i]
        rec[REC_MOMENT * samples + j] = moment[i]
        rec[REC_TRANSLATIONAL_U0 * samples + j] = u0t[i]
        rec[REC_TRANSLATIONAL_U1 * samples + j] = u1t[i]
        rec[REC_TRANSLATIONAL_SIGMA * samples + j] = sigma_t[i]
        rec[REC_ROTATIONAL_U0 * samples + j] = u0r[i]
        rec[REC_ROTATIONAL_U1 * samples + j] = u1r[i]
        rec[REC_ROTATIONAL_SIGMA * samples + j] = sigma_r[i]


@jitable
def metrics_sample_into(
    metrics: FloatArray, zeta_c: FloatArray, eta_c: FloatArray, x: FloatArray
) -> None:
    """Add sample k to a kernel's metric row (:data:`rpfc.sim.layout.METRIC_NAMES`):
    the squared position and attitude errors (m^2, rad^2; ISE), the squared rotor speeds
    ((rad/s)^2; MSV before the division by the samples) and the largest |O_i| (rad/s),
    from the command ``zeta_c``, the attitude command ``eta_c`` and the state ``x``."""
    for i in range(3):
        e = zeta_c[i] - x[X_POSITION + i]
        metrics[MET_ISE + i] += e * e
        e = eta_c[i] - x[X_ANGLES + i]
        metrics[MET_ISE + 3 + i] += e * e
    for i in range(4):
        o = x[X_ROTORS + i]
        metrics[MET_MSV + i] += o * o
        if abs(o) > metrics[MET_MAX_ROTOR_SPEED]:
            metrics[MET_MAX_ROTOR_SPEED] = abs(o)


@jitable
def max_tilt_of(min_cos_tilt: float) -> float:
    """The largest tilt (rad) from the least cos(Phi) cos(Theta) of a flight."""
    return math.acos(min(1.0, max(-1.0, min_cos_tilt)))
