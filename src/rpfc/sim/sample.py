"""One sample of a flight, written once: the parts every compiled engine schedules.

A block of flights (one flight for :func:`rpfc.simulate`, up to
:data:`~rpfc.sim.lockstep.BLOCK` in a campaign's lockstep kernel) is advanced sample by
sample; each part below runs for every live flight of the block before the next part,
on the flight's row of work memory (:data:`~rpfc.sim.layout.WORK_ROW`: every address of
a flight's sample is one base pointer plus a constant). The order of a sample is:

1. :func:`start`: at k = 0, the state, the loops' states and their laws' reset (eq. 26);
2. :func:`controls` (:mod:`rpfc.sim.sample_controls`): the loops' states from the
   (measured) state, the command zeta_c(k) and the disturbance inputs, the translational
   law, its limits, the cascade's force limit and the attitude command (eqs. 76, 82-85),
   the rotational law, its limits and the mixer (eqs. 86-89);
3. :func:`plant`: the metrics and the record of sample k, the actuators (delay,
   saturation), the integrator stages from k to k + 1, the checks, and the cos and sin
   of the angles of x(k + 1) (the loops' states and the first stage share them).

The plant, the loops' laws, the attitude command and the mixer run across the block's
flights (:class:`~rpfc.sim.packing.Lanes`, flight index last: vector code); each flight's
arithmetic is that of the one-flight functions, so its values do not depend on its block.

The per-sample functions (:mod:`rpfc.control.kernel`, :mod:`rpfc.quadrotor`,
:mod:`rpfc.sim.harness`) are plain Python; compiled, they are inlined into the parts
(:func:`rpfc._jit.jitable`). The inputs are the named tuples of
:mod:`rpfc.sim.packing`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable, njit
from rpfc.quadrotor.dynamics import INPUT_SIZE, STATE_SIZE, attitude_trig_lanes
from rpfc.quadrotor.integrators import step_lanes_trig
from rpfc.sim.harness import (
    actuate_into,
    max_tilt_of,
    metrics_sample_into,
    record_sample_into,
    status_code,
    tilt_count_after,
)
from rpfc.sim.layout import (
    LOOP_START,
    MET_MAX_TILT,
    OPT_OMEGA_MAX,
    OPT_OMEGA_MIN,
    W_DISTURBANCE,
    WORK_START,
    WORK_WIDTH,
)
from rpfc.sim.packing import FlightExtras, Lanes, RunInputs, RunOutputs
from rpfc.sim.sample_controls import controls_sample, measure, reset_loop

__all__ = [
    "VECTOR_PARTS",
    "controls",
    "controls_free",
    "finish",
    "plain_parts",
    "plant",
    "start",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

NX, NW, ND = STATE_SIZE, INPUT_SIZE, INPUT_SIZE - W_DISTURBANCE
# Offsets in a flight's row (module-level integers: numba reads them as constants).
_X, _XM, _W = WORK_START["x"], WORK_START["x_measured"], WORK_START["w"]
_ETA, _YC, _OC, _DK = (WORK_START[n] for n in ("eta_c", "zeta_c", "omega_c", "d"))
_CTILT, _MINCT = WORK_START["ctilt"], WORK_START["min_ctilt"]
_LT, _LR = WORK_START["translational"], WORK_START["rotational"]  # the recorded signals
# Offsets in a loop's block (rpfc.sim.layout.LOOP_BLOCK).
_SIG, _U, _U0, _U1 = (LOOP_START[n] for n in ("sigma", "u", "u0", "u1"))


@jitable
def _record(v: FloatArray, ext: FlightExtras, K: int, k: int) -> None:
    """Sample ``k`` into the flight's record (when it has one)."""
    if ext.record.shape[0] == 0:
        return
    t, r = _LT, _LR
    record_sample_into(
        ext.record,
        K,
        k,
        v[_X : _X + NX],
        v[_ETA : _ETA + 3],
        v[_OC : _OC + 4],
        v[t + _U : t + _U + 3],
        v[r + _U : r + _U + 3],
        v[t + _U0 : t + _U0 + 3],
        v[t + _U1 : t + _U1 + 3],
        v[t + _SIG : t + _SIG + 3],
        v[r + _U0 : r + _U0 + 3],
        v[r + _U1 : r + _U1 + 3],
        v[r + _SIG : r + _SIG + 3],
    )


def _start_py(
    lo: int,
    N: int,
    ins: RunInputs,
    outs: RunOutputs,
    ext: FlightExtras,
    work: FloatArray,
    alive: BoolArray,
    tilt_count: IntArray,
    lanes: Lanes,
) -> int:
    """Reset the outputs, the rows and the loops of flights ``lo .. lo + N - 1`` at their
    initial state; returns the most samples of the block."""
    if work.shape[1] != WORK_WIDTH or ins.Kx.shape[3] != 6 or ins.pp.shape[1] != 9:
        raise ValueError("compiled block: unexpected array shapes")
    kmax = 0
    for f in range(N):
        r = lo + f
        v = work[f]
        kmax = max(kmax, ins.K[r])
        alive[f] = True
        tilt_count[f] = 0
        v[_MINCT] = 1.0
        for i in range(NX):
            v[_X + i] = ins.x0[r, i]
        for i in range(outs.metrics.shape[1]):
            outs.metrics[r, i] = 0.0
        for i in range(4):
            outs.sat[r, i] = 0.0
        outs.status[r] = 0
        outs.step[r] = -1
        outs.clipped[r] = 0
        for i in range(NX):
            lanes.x[i, f] = ins.x0[r, i]
    attitude_trig_lanes(lanes.x, lanes.xtrig, N)
    for f in range(N):
        r = lo + f
        v = work[f]
        v[_CTILT] = measure(v, lanes, f, ext, 0)
        reset_loop(lanes, 0, f, ins.S[r, 0])
        reset_loop(lanes, 1, f, ins.S[r, 1])
    return kmax


def _plant_py(
    lo: int,
    N: int,
    k: int,
    ins: RunInputs,
    outs: RunOutputs,
    ext: FlightExtras,
    work: FloatArray,
    alive: BoolArray,
    queue: FloatArray,
    depth: IntArray,
    tilt_count: IntArray,
    lanes: Lanes,
) -> int:
    """The metrics and the record of sample ``k``, the actuators and the plant from
    ``k`` to ``k + 1`` for the block's flights, then the checks; returns how many
    flights ended. The plant is integrated across the flights, in ``lanes``."""
    if work.shape[1] != WORK_WIDTH or ins.pp.shape[1] != 9:
        raise ValueError("compiled block: unexpected array shapes")
    ended = 0
    for f in range(N):
        if alive[f]:
            r = lo + f
            v = work[f]
            metrics_sample_into(
                outs.metrics[r], v[_YC : _YC + 3], v[_ETA : _ETA + 3], v[_X : _X + NX]
            )
            if v[_CTILT] < v[_MINCT]:
                v[_MINCT] = v[_CTILT]
            _record(v, ext, ins.K[r], k)
            omin, omax = ins.opts[r, OPT_OMEGA_MIN], ins.opts[r, OPT_OMEGA_MAX]
            actuate_into(
                queue[f, : depth[f]], k, v[_OC : _OC + 4], omin, omax, outs.sat[r], v[_W : _W + NW]
            )
            if k == ins.K[r] - 1:  # flown to the end
                alive[f] = False
                ended += 1
            else:
                for i in range(ND):
                    v[_W + W_DISTURBANCE + i] = v[_DK + i]
    # the plant from k to k + 1, across the flights (rpfc.quadrotor.integrators)
    x, w = lanes.x, lanes.w
    for f in range(N):
        for i in range(NX):
            x[i, f] = work[f, _X + i]
        for i in range(NW):
            w[i, f] = work[f, _W + i]
    step_lanes_trig(
        x, w, lanes.p, lanes.dt, lanes.rk4, lanes.k, lanes.tmp, lanes.trig, lanes.xtrig, N
    )
    attitude_trig_lanes(x, lanes.xtrig, N)  # those of x(k + 1), for the next sample
    for f in range(N):
        if alive[f]:
            for i in range(NX):
                work[f, _X + i] = x[i, f]
    for f in range(N):  # the checks
        if alive[f]:
            r = lo + f
            x = work[f, _X : _X + NX]
            tilt_count[f] = tilt_count_after(x, ins.opts[r], tilt_count[f])
            code = status_code(x, ins.opts[r], tilt_count[f])
            if code != 0:
                outs.status[r] = code
                outs.step[r] = k + 1
                alive[f] = False
                ended += 1
    return ended


def _finish_py(lo: int, N: int, outs: RunOutputs, work: FloatArray) -> None:
    """The largest tilt of each flight of the block (rad)."""
    for f in range(N):
        outs.metrics[lo + f, MET_MAX_TILT] = max_tilt_of(work[f, _MINCT])


# Compiled without reference counting (numba counts the references to every array view
# it creates, an atomic operation each): about 1.5x faster. The parts allocate nothing.
# The lanes' arrays never overlap: noalias lets LLVM vectorise the loops across flights
# (the plant's, the laws').
start = njit(_start_py, refcounts=False)
plant = njit(_plant_py, refcounts=False, noalias=True)
finish = njit(_finish_py, refcounts=False)
controls = njit(controls_sample, refcounts=False, noalias=True)
controls_free = njit(
    controls_sample, variant="free", constants={"_LIMITS": False}, refcounts=False, noalias=True
)
#: The parts with the vector special functions (rpfc._vecmath), by name.
VECTOR_PARTS = {
    "start": njit(_start_py, variant="vector", maths="vector", refcounts=False),
    "plant": njit(_plant_py, variant="vector", maths="vector", refcounts=False, noalias=True),
    "controls": njit(
        controls_sample, variant="vector", maths="vector", refcounts=False, noalias=True
    ),
    "controls_free": njit(
        controls_sample,
        variant="free_vector",
        constants={"_LIMITS": False},
        maths="vector",
        refcounts=False,
        noalias=True,
    ),
}


def plain_parts() -> dict[str, Callable[..., Any]]:
    """The parts as plain Python, under the names the block schedule calls them."""
    return {
        "start": _start_py,
        "_controls": controls_sample,
        "plant": _plant_py,
        "finish": _finish_py,
    }
