"""The compiled engines' one kernel: blocks of flights advanced sample by sample together.

One flight's sample is a serial chain (the law, the attitude command, four dependent RK4
stages with six special functions each), so a single flight leaves most of a core idle
waiting on latencies. Here each thread flies a block of flights; each part of a sample
(:mod:`rpfc.sim.sample`) runs for every flight of the block before the next part, so
the independent work of many flights fills the pipeline. A single flight
(:func:`rpfc.simulate`) is a block of one, flown by the same code with its record; the
campaign's "per-flight" kernel flies blocks of one in a ``prange``; its lockstep kernel
blocks of up to :data:`BLOCK`. The order of a sample is written once, in the parts.

A flight that fails (its status and step recorded) or ends is masked for the rest of the
block; the others go on. ``prange`` spreads the blocks over numba's threads.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import HAVE_NUMBA, njit, with_globals
from rpfc.control.kernel import axes_decoupled
from rpfc.quadrotor.dynamics import INPUT_SIZE as W_TOTAL
from rpfc.sim.harness import command_queue
from rpfc.sim.layout import OPT_DELAY_STEPS, OPT_MAX_TILT, WORK_WIDTH
from rpfc.sim.packing import (
    INTEGRATOR_CODES,
    PLANT_XFRAME,
    FlightExtras,
    Lanes,
    RunInputs,
    RunOutputs,
)
from rpfc.sim.sample import (
    LANE_SIZE,
    MIX_ROWS,
    MIXED_ROWS,
    VECTOR_PARTS,
    controls_variant,
    finish,
    lane_rows_into,
    plain_parts,
    plant,
    start,
)
from rpfc.sim.sample import controls as _controls
from rpfc.sim.sample_xframe import XFRAME_LANES, XFRAME_PARTS, XFRAME_PLAIN_LANES

__all__ = ["BLOCK", "fly_block_of_one", "fly_runs", "needs_limits", "python_block"]

FloatArray = NDArray[np.float64]

#: Flights per block (one thread flies a block in lockstep).
BLOCK = 64
RK4 = INTEGRATOR_CODES["rk4"]


def _block_py(
    lo: int,
    hi: int,
    ins: RunInputs,
    outs: RunOutputs,
    ext: FlightExtras,
    work: FloatArray,
    tilt_count: NDArray[np.int64],
    depth: NDArray[np.int64],
    alive: NDArray[np.bool_],
    queue: FloatArray,
    lanes: Lanes,
) -> None:
    """Fly runs ``lo .. hi - 1`` in lockstep with the work arrays of :func:`_work`
    (``queue`` already holds the initial commands). Allocates nothing, so it compiles
    without reference counting."""
    N = hi - lo
    kmax = start(lo, N, ins, outs, ext, work, alive, tilt_count)
    n_alive = N
    for k in range(kmax):
        if n_alive == 0:
            break
        _controls(lo, N, k, ins, outs, ext, work, alive, lanes)
        n_alive -= plant(lo, N, k, ins, outs, ext, work, alive, queue, depth, tilt_count, lanes)
    finish(lo, N, outs, work)


WorkArrays = tuple[
    FloatArray, NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_], FloatArray, Lanes
]


def _work_py(lo: int, hi: int, ins: RunInputs) -> WorkArrays:
    """The work arrays of a block of runs ``lo .. hi - 1`` (a row of work memory, the
    tilt count, the actuator delay depth and the alive flag per flight), its ring
    buffers of commands in flight, filled by :func:`~rpfc.sim.harness.command_queue`,
    and its plant across the flights (:class:`~rpfc.sim.packing.Lanes`, the vehicle,
    period and integrator of each flight filled in)."""
    N = hi - lo
    depth = np.empty(N, dtype=np.int64)
    deepest = 1
    for f in range(N):
        depth[f] = int(ins.opts[lo + f, OPT_DELAY_STEPS]) + 1
        deepest = max(deepest, depth[f])
    queue = np.zeros((N, deepest, 4))
    for f in range(N):
        q0 = command_queue(ins.opts[lo + f], ins.x0[lo + f])
        for j in range(q0.shape[0]):
            for i in range(4):
                queue[f, j, i] = q0[j, i]
    work = np.zeros((N, WORK_WIDTH))
    p = np.empty((LANE_SIZE, N))
    dt = np.empty(N)
    rk4 = np.empty(N, dtype=np.bool_)
    for f in range(N):
        lane_rows_into(ins, lo + f, p, f)
        dt[f] = ins.dt[lo + f]
        rk4[f] = ins.integ[lo + f] == RK4
    nx = ins.x0.shape[1]
    lanes = Lanes(
        np.zeros((nx, N)),
        np.zeros((W_TOTAL, N)),
        p,
        dt,
        rk4,
        np.zeros((4, nx, N)),
        np.zeros((nx, N)),
        np.zeros((6, N)),
        np.zeros((MIX_ROWS, N)),
        np.zeros((MIXED_ROWS, N)),
    )
    return work, np.zeros(N, dtype=np.int64), depth, np.zeros(N, dtype=np.bool_), queue, lanes


def work_arrays(lo: int, hi: int, ins: RunInputs) -> WorkArrays:
    """:func:`_work_py` as plain Python (the Python engine's block); a block of Crazyflie
    runs with the Crazyflie's lanes (:data:`~rpfc.sim.sample_xframe.XFRAME_PLAIN_LANES`)."""
    if ins.plant[lo] == PLANT_XFRAME:
        return with_globals(_work_py, XFRAME_PLAIN_LANES)(lo, hi, ins)
    return _work_py(lo, hi, ins)


def _runs_py(block: int, ins: RunInputs, outs: RunOutputs, ext: FlightExtras) -> None:
    R = ins.K.shape[0]
    nb = (R + block - 1) // block
    for b in numba_prange(nb):
        lo = b * block
        hi = min(R, lo + block)
        work, tilt_count, depth, alive, queue, lanes = _work(lo, hi, ins)
        _block(lo, hi, ins, outs, ext, work, tilt_count, depth, alive, queue, lanes)


numba_prange: type[range]
if HAVE_NUMBA:
    import numba

    numba_prange = numba.prange
else:  # pragma: no cover - without numba
    numba_prange = range
_work = njit(_work_py)
_work_xframe = njit(_work_py, variant="xframe", constants=XFRAME_LANES)
_block = njit(_block_py, refcounts=False)  # with the limits, IEEE maths


def _block_variant(
    limits: bool, axes: bool, maths: str, plant: str = "paper"
) -> Callable[..., None]:
    """The block kernel with or without the limits' code, for runs whose loops couple
    only the same axis (``axes``, :func:`~rpfc.control.kernel.axes_decoupled`) or any,
    with the ``maths`` parts (the Crazyflie's parts, :mod:`rpfc.sim.sample_xframe`, with
    ``plant="xframe"``: IEEE maths, any coupling)."""
    if plant == "xframe":
        x = XFRAME_PARTS
        cf = {"plant": x["plant"], "_controls": x["controls" if limits else "controls_free"]}
        name = "xframe" if limits else "free_xframe"
        return njit(_block_py, variant=name, constants=cf, refcounts=False)
    parts: dict[str, Any] = {"_controls": controls_variant(limits, axes, maths)}
    if maths != "ieee":
        parts.update(start=VECTOR_PARTS["start"], plant=VECTOR_PARTS["plant"])
    if limits and not axes and maths == "ieee":
        return _block
    words = ("" if limits else "free", "axes" if axes else "", "" if maths == "ieee" else maths)
    name = "_".join(w for w in words if w)  # "free", "vector", "free_vector" as before
    return njit(_block_py, variant=name, constants=parts, refcounts=False)


def _runs_variant(
    limits: bool, axes: bool, parallel: bool, maths: str, plant: str = "paper"
) -> Callable[..., None]:
    """The kernel over the blocks: a ``prange`` (a batch) or one block (a single flight)."""
    name = ("" if limits else "free_") + ("axes_" if axes else "") + maths
    name += "" if parallel else "_one"
    constants: dict[str, Any] = {"_block": _block_variant(limits, axes, maths, plant)}
    if not parallel:
        constants["numba_prange"] = range
    if plant == "xframe":
        name += "_xframe"
        constants["_work"] = _work_xframe
    return njit(_runs_py, parallel=parallel, variant=name, constants=constants)


#: The kernels by (limits, axes, parallel, maths): with or without the limits' code,
#: for runs whose loops couple only the same axis or any runs, a ``prange`` over blocks
#: (a batch) or one block (a single flight, IEEE maths only), the special functions of
#: the IEEE library or the vector ones (rpfc._vecmath). Each is compiled when first used.
_KERNELS = {
    (limits, axes, parallel, maths): _runs_variant(limits, axes, parallel, maths)
    for limits in (True, False)
    for axes in (True, False)
    for parallel, maths in ((True, "ieee"), (True, "vector"), (False, "ieee"))
}
#: The kernels of the Crazyflie's plant by (limits, parallel), IEEE maths.
_XFRAME_KERNELS = {
    (limits, parallel): _runs_variant(limits, False, parallel, "ieee", "xframe")
    for limits in (True, False)
    for parallel in (True, False)
}


def python_block(**parts: Callable[..., Any]) -> Callable[..., None]:
    """The schedule of a block (:func:`_block_py`) as plain Python, running the parts
    of :mod:`rpfc.sim.sample` un-jitted, with the ``parts`` given (``start``,
    ``_controls``, ``plant``, ``finish``) in their place. The Python engine flies its
    block of one through it; the compiled engines run the same schedule compiled."""
    return with_globals(_block_py, {**plain_parts(), **parts})


def needs_limits(lim: NDArray[np.bool_], opts: FloatArray) -> NDArray[np.bool_]:
    """Runs that need the kernel with limits: input limits on a loop, or the cascade's
    (a finite ``max_tilt`` option)."""
    return np.asarray(lim.any(axis=1) | np.isfinite(opts[:, OPT_MAX_TILT]))


def _kernel_keys(inputs: RunInputs) -> NDArray[np.int64]:
    """Each run's kernel as ``2 limits + axes``: with the limits' code if it needs it,
    the axes variant if both loops' matrices couple only the same axis."""
    axes = axes_decoupled(inputs.Kx, inputs.Kc, inputs.S, inputs.Ks, inputs.AmI, inputs.Bm)
    return 2 * needs_limits(inputs.lim, inputs.opts).astype(np.int64) + axes


def fly_runs(
    block: int,
    inputs: RunInputs,
    outputs: RunOutputs,
    extras: FlightExtras,
    maths: str = "ieee",
) -> None:
    """Fly every run of ``inputs`` in blocks of ``block`` flights (``prange`` over the
    blocks), writing ``outputs``, with the special functions ``maths`` ("ieee" or
    "vector", :data:`rpfc._jit.MATHS`). Runs without limits fly in the kernel compiled
    without them, the others in the kernel with them; runs whose loops couple only the
    same axis (the paper's) in the kernel that skips the zero products of their
    matrices. ``extras`` must be empty (:func:`~rpfc.sim.packing.no_extras`) unless
    there is a single run."""
    keys = _kernel_keys(inputs)
    if inputs.K.shape[0] > 1 and any(a.shape[0] for a in extras):
        raise ValueError("a record, wind or noise needs a single run")
    if inputs.plant.any():  # the Crazyflie's runs fly in their own kernels
        _fly_by_plant(block, inputs, outputs, extras, maths, keys >= 2)
        return
    kinds = np.unique(keys)
    if kinds.size <= 1:
        key = int(kinds[0]) if kinds.size else 0
        _KERNELS[key >= 2, bool(key & 1), True, maths](int(block), inputs, outputs, extras)
        return
    for key in map(int, kinds):
        idx = np.flatnonzero(keys == key)
        part = outputs.rows(idx)
        _KERNELS[key >= 2, bool(key & 1), True, maths](int(block), inputs.rows(idx), part, extras)
        for a, b in zip(outputs, part, strict=True):
            a[idx] = b


def _fly_by_plant(
    block: int,
    inputs: RunInputs,
    outputs: RunOutputs,
    extras: FlightExtras,
    maths: str,
    limited: NDArray[np.bool_],
) -> None:
    """:func:`fly_runs` of inputs that hold Crazyflie runs: the paper's runs as there, the
    Crazyflie's in the kernels of its plant (IEEE maths), with and without limits."""
    xframe = inputs.plant == PLANT_XFRAME
    for rows, lim in ((~xframe, None), (xframe & ~limited, False), (xframe & limited, True)):
        idx = np.flatnonzero(rows)
        if idx.size == 0:
            continue
        part = outputs.rows(idx)
        if lim is None:
            fly_runs(block, inputs.rows(idx), part, extras, maths)
        else:
            _XFRAME_KERNELS[lim, True](int(block), inputs.rows(idx), part, extras)
        for a, b in zip(outputs, part, strict=True):
            a[idx] = b


def fly_block_of_one(inputs: RunInputs, outputs: RunOutputs, extras: FlightExtras) -> None:
    """Fly the single run of ``inputs`` (a block of one, on this thread), with its
    record, wind and noise in ``extras``."""
    if inputs.plant[0] == PLANT_XFRAME:
        limited = bool(needs_limits(inputs.lim, inputs.opts)[0])
        _XFRAME_KERNELS[limited, False](1, inputs, outputs, extras)
        return
    key = int(_kernel_keys(inputs)[0])
    _KERNELS[key >= 2, bool(key & 1), False, "ieee"](1, inputs, outputs, extras)
