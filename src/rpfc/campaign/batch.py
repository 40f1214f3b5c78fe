"""Batched flights: many runs in one compiled call, metrics only.

Each run's command and disturbance are generated inside the kernel from the parameter
vectors of the built-in components (:mod:`rpfc.sim.commands`,
:mod:`rpfc.sim.disturbances`), sample by sample at ``t = k dt`` by the same scalar
functions the components run. The default kernel flies blocks of runs in lockstep
(:mod:`rpfc.sim.lockstep`, ``prange`` over blocks); ``kernel="per-flight"`` flies each
run with the single-flight kernel (:mod:`rpfc.sim.compiled`, ``prange`` over runs), the
reference the lockstep kernel is tested against.
"""

from __future__ import annotations

import numbers
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import HAVE_NUMBA, njit
from rpfc.control.kernel import GainPack, LimitPack
from rpfc.errors import SimulationError
from rpfc.quadrotor.dynamics import STATE_SIZE, hover_state
from rpfc.sim import compiled
from rpfc.sim.commands import COMMAND_PARAMETERS
from rpfc.sim.designs import flight_packs
from rpfc.sim.disturbances import DISTURBANCE_INPUT_WIDTH, DISTURBANCE_PARAMETERS
from rpfc.sim.layout import (
    METRIC_NAMES,
    METRICS_WIDTH,
    OPTION_NAMES,
    finish_metrics,
)
from rpfc.sim.lockstep import BLOCK, fly_lockstep
from rpfc.sim.result import FlightStatus, judge
from rpfc.sim.scenario import Scenario
from rpfc.sim.signals import fill_signals_into, plant_options

__all__ = ["BATCH_KERNELS", "METRIC_NAMES", "BatchOutput", "fly_batch"]

FloatArray = NDArray[np.float64]


def _batch_py(
    cmd: FloatArray,
    dist: FloatArray,
    x0: FloatArray,
    pp: FloatArray,
    pc: FloatArray,
    dt: FloatArray,
    K: NDArray[np.int64],
    integ: NDArray[np.int64],
    rp: NDArray[np.bool_],
    Kx: FloatArray,
    Kc: FloatArray,
    S: FloatArray,
    Ks: FloatArray,
    AmI: FloatArray,
    Bm: FloatArray,
    opts: FloatArray,
    metrics: FloatArray,
    sat: FloatArray,
    status: NDArray[np.int64],
    step: NDArray[np.int64],
    clipped: NDArray[np.int64],
) -> None:
    R = cmd.shape[0]
    for r in numba_prange(R):
        zc = np.empty((K[r], 3))
        D = np.empty((K[r], DISTURBANCE_INPUT_WIDTH))
        fill_signals_into(cmd[r], dist[r], dt[r], zc, D)
        LT = GainPack(rp[r, 0], Kx[r, 0], Kc[r, 0], S[r, 0], Ks[r, 0], AmI[r, 0], Bm[r, 0])
        LR = GainPack(rp[r, 1], Kx[r, 1], Kc[r, 1], S[r, 1], Ks[r, 1], AmI[r, 1], Bm[r, 1])
        inf = np.full(3, np.inf)
        free = LimitPack(False, 0, -inf, inf, inf)  # limited runs are not batched
        st, sp, cl, _ = compiled._fly(
            x0[r],
            zc,
            D,
            pp[r],
            pc[r],
            dt[r],
            integ[r],
            LT,
            LR,
            free,
            free,
            opts[r],
            np.zeros((1, STATE_SIZE)),
            False,
            False,
            np.empty(1),
            metrics[r],
            sat[r],
        )
        status[r] = st
        step[r] = sp
        clipped[r] = cl


# Typed for mypy only: jitted, these are numba dispatchers; without numba, the plain
# functions (and ``range`` for ``prange``).
numba_prange: type[range]
_batch: Callable[..., None]
if HAVE_NUMBA:
    import numba

    numba_prange = numba.prange
else:  # pragma: no cover - without numba
    numba_prange = range
_batch = njit(_batch_py, parallel=True)


def _numba_threads() -> int:
    """The number of threads a ``prange`` uses now (1 without numba)."""
    if not HAVE_NUMBA:  # pragma: no cover - without numba
        return 1
    import numba

    return int(numba.get_num_threads())


@dataclass
class BatchOutput:
    """Per-run outputs of :func:`fly_batch`."""

    metrics: FloatArray  # (R, 12) in METRIC_NAMES order (MSV already divided by samples)
    saturation: FloatArray  # (R, 4) share of samples each rotor was saturated
    status: list[str]
    status_step: list[int | None]
    clipped: NDArray[np.int64]
    messages: list[str]
    elapsed: float


#: The batch kernels: "lockstep" (default; :mod:`rpfc.sim.lockstep`) and "per-flight"
#: (one flight per ``prange`` iteration, the reference the lockstep kernel is tested
#: against).
BATCH_KERNELS = ("lockstep", "per-flight")


def batchable(scenario: Scenario, kernel: str = "per-flight") -> bool:
    """True if the in-kernel signal generation covers the scenario (no wind, no noise)
    and, for the per-flight kernel, it has no input limits (those fly one by one through
    the same kernel; the lockstep kernel flies them in its blocks)."""
    if scenario.wind.active or scenario.sensors.active:
        return False
    return kernel == "lockstep" or not scenario.limited


def fly_batch(
    scenarios: list[Scenario | BaseException],
    threads: int | None = None,
    *,
    kernel: str = "lockstep",
    block: int | None = None,
) -> BatchOutput:
    """Fly many scenarios in one compiled call; entries that are exceptions (a run whose
    scenario could not be built) are reported with status "error".

    Runs with wind or measurement noise (whose signals are precomputed arrays) are flown
    one by one through the per-flight compiled kernel.

    Parameters
    ----------
    scenarios : list
        Validated scenarios (built-in command and disturbance kinds).
    threads : int, optional
        numba threads for the ``prange`` over blocks or runs (default: numba's setting).
    kernel : {"lockstep", "per-flight"}, optional
        "lockstep" flies blocks of ``block`` runs sample by sample together
        (:mod:`rpfc.sim.lockstep`, several times the throughput per core); "per-flight"
        one run per ``prange`` iteration. Both give the same rows.
    block : int, optional
        Runs per lockstep block (one thread flies a block); default
        :data:`~rpfc.sim.lockstep.BLOCK` (64), fewer when that leaves a thread without a
        block.

    Examples
    --------
    Two 0.5 s flights and a run whose scenario could not be built:

    >>> import rpfc
    >>> from rpfc.sim.scenario import ControllerSpec, SimulationSettings
    >>> s = rpfc.paper_scenario("pfc", 1).replace(simulation=SimulationSettings(duration=0.5))
    >>> out = fly_batch([s, s.replace(controller=ControllerSpec(kind="rpfc")),
    ...                  ValueError("bad run")], threads=1)
    >>> out.status, out.messages[2], out.metrics.shape
    (['ok', 'ok', 'error'], 'bad run', (3, 12))
    >>> ise_z = out.metrics[:, METRIC_NAMES.index("ise_z")]
    >>> bool(ise_z[0] > 0), bool(ise_z[1] > 0), bool(np.isnan(ise_z[2]))
    (True, True, True)
    """
    if kernel not in BATCH_KERNELS:
        raise SimulationError(
            f"kernel must be one of {', '.join(map(repr, BATCH_KERNELS))}, got {kernel!r}"
        )
    if block is not None and (
        isinstance(block, bool) or not isinstance(block, numbers.Integral) or block < 1
    ):
        raise SimulationError(f"block must be a positive integer, got {block!r}")
    R = len(scenarios)
    opts = np.zeros((R, len(OPTION_NAMES)))
    cmd = np.zeros((R, len(COMMAND_PARAMETERS)))
    dist = np.zeros((R, len(DISTURBANCE_PARAMETERS)))
    x0 = np.zeros((R, STATE_SIZE))
    pp = np.zeros((R, 9))
    pc = np.zeros((R, 9))
    dt = np.full(R, 0.01)
    K = np.ones(R, dtype=np.int64)
    integ = np.zeros(R, dtype=np.int64)
    rp = np.zeros((R, 2), dtype=np.bool_)
    Kx = np.zeros((R, 2, 3, 6))
    Kc = np.zeros((R, 2, 3, 3))
    S = np.zeros((R, 2, 3, 6))
    Ks = np.zeros((R, 2, 3, 3))
    AmI = np.zeros((R, 2, 3, 6))  # S (A - I)
    Bm = np.zeros((R, 2, 3, 3))  # S B
    lim = np.zeros((R, 2), dtype=np.bool_)  # input limits of each loop
    mode = np.zeros((R, 2), dtype=np.int64)
    lower = np.full((R, 2, 3), -np.inf)
    upper = np.full((R, 2, 3), np.inf)
    rate_dt = np.full((R, 2, 3), np.inf)
    messages = [""] * R
    bad = np.zeros(R, dtype=bool)
    single = np.zeros(R, dtype=bool)
    metrics = np.zeros((R, METRICS_WIDTH))
    sat = np.zeros((R, 4))
    status = np.zeros(R, dtype=np.int64)
    step = np.full(R, -1, dtype=np.int64)
    clipped = np.zeros(R, dtype=np.int64)
    start = time.perf_counter()
    for r, sc in enumerate(scenarios):
        if isinstance(sc, BaseException):
            bad[r], messages[r] = True, str(sc)
            continue
        reason = compiled.unsupported_reason(sc)
        if reason is not None:
            bad[r], messages[r] = True, reason
            continue
        if not batchable(sc, kernel):
            try:
                out = compiled.fly_compiled(sc, sc.limits, record=False)
            except Exception as exc:  # recorded as the run's status
                bad[r], messages[r] = True, str(exc)
                continue
            single[r] = True
            metrics[r] = out.metrics
            sat[r] = out.saturated
            status[r] = out.status.code
            step[r] = -1 if out.status_step is None else out.status_step
            clipped[r] = out.clipped
            K[r] = sc.simulation.samples
            continue
        try:
            gt, gr, mt, mr = flight_packs(sc)
            for j, (pk, lp) in enumerate(((gt, mt), (gr, mr))):
                rp[r, j] = pk.is_rpfc
                Kx[r, j], Kc[r, j], S[r, j] = pk.Kx, pk.Kc, pk.S
                Ks[r, j], AmI[r, j], Bm[r, j] = pk.Ksigma, pk.SAmI, pk.SB
                lim[r, j], mode[r, j] = lp.limited, lp.mode
                lower[r, j], upper[r, j], rate_dt[r, j] = lp.lower, lp.upper, lp.rate_dt
        except Exception as exc:  # recorded as the run's status
            bad[r], messages[r] = True, str(exc)
            continue
        cmd[r] = sc.command.build().parameters()  # type: ignore[attr-defined]
        dist[r] = sc.disturbance.build().parameters()  # type: ignore[attr-defined]
        plant = sc.plant_vehicle  # built once: the mismatch applied to the vehicle
        x0[r] = hover_state(plant)
        pp[r] = plant.as_vector()
        pc[r] = sc.vehicle.as_vector()
        dt[r] = sc.simulation.dt
        K[r] = sc.simulation.samples
        integ[r] = compiled.INTEGRATOR_CODES[sc.simulation.integrator]
        try:
            opts[r] = plant_options(sc, sc.limits)
        except Exception as exc:
            bad[r], messages[r] = True, str(exc)
    good = ~bad & ~single
    if good.any():
        idx = np.flatnonzero(good)
        arrays = (cmd, dist, x0, pp, pc, dt, K, integ, rp, Kx, Kc, S, Ks, AmI, Bm)
        sub = [a[idx] for a in arrays]
        if kernel == "lockstep":
            sub += [a[idx] for a in (lim, mode, lower, upper, rate_dt)]
        sub.append(opts[idx])
        m_sub = np.zeros((idx.size, METRICS_WIDTH))
        s_sub = np.zeros((idx.size, 4))
        st_sub = np.zeros(idx.size, dtype=np.int64)
        sp_sub = np.full(idx.size, -1, dtype=np.int64)
        cl_sub = np.zeros(idx.size, dtype=np.int64)
        old = None
        if threads is not None and HAVE_NUMBA:
            import numba

            old = numba.get_num_threads()
            numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
        try:
            if kernel == "lockstep":
                if block is None:  # every thread gets a block
                    block = max(1, min(BLOCK, -(-idx.size // _numba_threads())))
                fly_lockstep(int(block), *sub, m_sub, s_sub, st_sub, sp_sub, cl_sub)
            else:
                _batch(*sub, m_sub, s_sub, st_sub, sp_sub, cl_sub)
        finally:
            if old is not None:
                import numba

                numba.set_num_threads(old)
        metrics[idx], status[idx], step[idx], clipped[idx] = m_sub, st_sub, sp_sub, cl_sub
        sat[idx] = s_sub
    elapsed = time.perf_counter() - start
    # MSV: the kernel sums O^2 over the recorded samples
    n_rec = np.where(step >= 0, step, K).astype(float)
    finish_metrics(metrics, n_rec)
    sat /= n_rec[:, None]
    names: list[str] = []
    steps: list[int | None] = []
    for r in range(R):
        if bad[r]:
            names.append("error")
            steps.append(None)
            metrics[r] = np.nan
            continue
        s = FlightStatus.from_code(int(status[r]))
        sc = scenarios[r]
        assert not isinstance(sc, BaseException)
        messages[r] = s.message(sc.limits)
        if s is FlightStatus.OK:  # flown whole: judged against [criteria]
            m = dict(zip(METRIC_NAMES, metrics[r].tolist(), strict=True))
            s, messages[r] = judge(
                sc,
                ise={k: m[f"ise_{k}"] for k in ("x", "y", "z", "psi")},
                max_tilt_deg=m["max_tilt_deg"],
                saturation=sat[r],
                clipped_steps=int(clipped[r]),
                samples=int(n_rec[r]),
            )
        names.append(s.value)
        steps.append(None if step[r] < 0 else int(step[r]))
    return BatchOutput(
        metrics=metrics,
        saturation=sat,
        status=names,
        status_step=steps,
        clipped=clipped,
        messages=messages,
        elapsed=elapsed,
    )
