"""Batched flights: many runs in one compiled call (``prange`` over runs), metrics only.

Each run's command and disturbance are generated inside the kernel from their
parameters (the built-in components of :mod:`rpfc.sim.commands` and
:mod:`rpfc.sim.disturbances`, sample by sample at ``t = k dt``), then the run is flown by
the same kernel as a single compiled flight (:mod:`rpfc.sim.compiled`).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rpfc.control.kernel import gain_pack
from rpfc.control.law import LoopDesign
from rpfc.quadrotor.dynamics import STATE_SIZE, hover_state
from rpfc.quadrotor.models import rotational_model, translational_model
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.sim import compiled
from rpfc.sim.runner import plant_options
from rpfc.sim.scenario import LoopSettings, Scenario

__all__ = ["METRIC_NAMES", "BatchOutput", "fly_batch"]

FloatArray = NDArray[np.float64]

#: Columns of the metrics block, in the kernel's order.
METRIC_NAMES = ("ise_x", "ise_y", "ise_z", "ise_phi", "ise_theta", "ise_psi",
                "msv_omega1", "msv_omega2", "msv_omega3", "msv_omega4",
                "max_tilt_deg", "max_rotor_speed")

COMMAND_CODES = {"paper": 0, "as-printed": 1, "hover": 2, "step": 3}
DISTURBANCE_CODES = {"none": 0, "constant": 1, "periodic": 2}


@functools.lru_cache(maxsize=256)
def _loop_design(settings: LoopSettings, kind: str, loop: str, vehicle: QuadrotorParams,
                 dt: float) -> LoopDesign:
    model = (translational_model if loop == "translational" else rotational_model)(vehicle, dt)
    return settings.design(model, kind, loop)


def _fill_signals_py(cmd: FloatArray, dist: FloatArray, dt: float, zc: FloatArray,
                     D: FloatArray) -> None:
    """Command zeta_c(k) and disturbance inputs D(k) (body F, body M, inertial F)."""
    K = zc.shape[0]
    kind = int(cmd[0])
    dkind = int(dist[0])
    inertial = dist[8] > 0.5
    for k in range(K):
        t = k * dt
        wt = cmd[4] * t
        if kind == 0:  # paper (eq. 90, fitted)
            zc[k, 0] = cmd[1] * math.sin(wt)
            zc[k, 1] = cmd[2] * (1.0 - math.cos(wt))
            zc[k, 2] = -cmd[3]
        elif kind == 1:  # as printed
            zc[k, 0] = cmd[1] * math.sin(wt)
            zc[k, 1] = cmd[2] * math.cos(wt)
            zc[k, 2] = cmd[3]
        elif kind == 2:  # hover at the origin
            zc[k, 0] = 0.0
            zc[k, 1] = 0.0
            zc[k, 2] = 0.0
        else:  # step
            on = 1.0 if t >= cmd[5] else 0.0
            zc[k, 0] = on * cmd[1]
            zc[k, 1] = on * cmd[2]
            zc[k, 2] = on * cmd[3]
        fs = 1.0
        ms = 1.0
        if dkind == 0:
            fs = 0.0
            ms = 0.0
        elif dkind == 2:
            wd = dist[7] * t
            fs = math.cos(wd)
            ms = math.sin(wd)
        for i in range(9):
            D[k, i] = 0.0
        for i in range(3):
            if inertial:
                D[k, 6 + i] = fs * dist[1 + i]
            else:
                D[k, i] = fs * dist[1 + i]
            D[k, 3 + i] = ms * dist[4 + i]


def _batch_py(cmd: FloatArray, dist: FloatArray, x0: FloatArray, pp: FloatArray,
              pc: FloatArray, dt: FloatArray, K: NDArray[np.int64], integ: NDArray[np.int64],
              rp: NDArray[np.bool_], Kx: FloatArray, Kc: FloatArray, S: FloatArray,
              Ks: FloatArray, AmI: FloatArray, Bm: FloatArray, opts: FloatArray,
              metrics: FloatArray, sat: FloatArray, status: NDArray[np.int64],
              step: NDArray[np.int64], clipped: NDArray[np.int64]) -> None:
    R = cmd.shape[0]
    for r in numba_prange(R):
        zc = np.empty((K[r], 3))
        D = np.empty((K[r], 9))
        _fill(cmd[r], dist[r], dt[r], zc, D)
        LT = (rp[r, 0], Kx[r, 0], Kc[r, 0], S[r, 0], Ks[r, 0], AmI[r, 0], Bm[r, 0])
        LR = (rp[r, 1], Kx[r, 1], Kc[r, 1], S[r, 1], Ks[r, 1], AmI[r, 1], Bm[r, 1])
        st, sp, cl, _ = compiled._fly(
            x0[r], zc, D, pp[r], pc[r], dt[r], integ[r], LT, LR, opts[r],
            np.zeros((1, STATE_SIZE)), False, False, np.empty((1, compiled.RECORD_WIDTH)),
            metrics[r], sat[r])
        status[r] = st
        step[r] = sp
        clipped[r] = cl


# Typed for mypy only: jitted, these are numba dispatchers; without numba, the plain
# functions (and ``range`` for ``prange``).
numba_prange: type[range]
_fill: Callable[..., None]
_batch: Callable[..., None]
if compiled._HAVE_NUMBA:
    import numba

    numba_prange = numba.prange
    _fill = numba.njit(cache=True, nogil=True, error_model="numpy")(_fill_signals_py)
    _batch = numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")(_batch_py)
else:  # pragma: no cover - without numba
    numba_prange = range
    _fill = _fill_signals_py
    _batch = _batch_py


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


def batchable(scenario: Scenario) -> bool:
    """True if the in-kernel signal generation covers the scenario (no wind, no noise)."""
    return not scenario.wind.active and not scenario.sensors.active


def fly_batch(scenarios: list[Scenario | BaseException], threads: int | None = None
              ) -> BatchOutput:
    """Fly many scenarios in one compiled call; entries that are exceptions (a run whose
    scenario could not be built) are reported with status "error".

    Runs with wind or measurement noise (whose signals are precomputed arrays) are flown
    one by one through the same compiled kernel.

    Parameters
    ----------
    scenarios : list
        Validated scenarios (built-in command and disturbance kinds).
    threads : int, optional
        numba threads for the ``prange`` over runs (default: numba's setting).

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
    R = len(scenarios)
    opts = np.zeros((R, 7))
    cmd = np.zeros((R, 6))
    dist = np.zeros((R, 9))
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
    messages = [""] * R
    bad = np.zeros(R, dtype=bool)
    single = np.zeros(R, dtype=bool)
    metrics = np.zeros((R, 12))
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
        if not batchable(sc):
            try:
                out = compiled.fly_compiled(sc, sc.limits, record=False)
            except Exception as exc:  # recorded as the run's status
                bad[r], messages[r] = True, str(exc)
                continue
            single[r] = True
            metrics[r] = out["metrics"]
            sat[r] = out["sat"]
            status[r] = compiled.STATUS_CODES.index(out["status"])
            step[r] = -1 if out["status_step"] is None else out["status_step"]
            clipped[r] = out["clipped"]
            K[r] = sc.simulation.samples
            continue
        try:
            packs = []
            for j, loop in enumerate(("translational", "rotational")):
                settings = getattr(sc.controller, loop)
                design = _loop_design(settings, sc.controller.kind, loop, sc.vehicle,
                                      sc.simulation.dt)
                pk = gain_pack(design)
                packs.append(pk)
                rp[r, j] = pk[0]
                Kx[r, j], Kc[r, j], S[r, j], Ks[r, j], AmI[r, j], Bm[r, j] = pk[1:]
        except Exception as exc:  # recorded as the run's status
            bad[r], messages[r] = True, str(exc)
            continue
        c, d = sc.command, sc.disturbance
        cmd[r] = (COMMAND_CODES[c.kind], *c.amplitude, c.angular_frequency, c.start)
        dist[r] = (DISTURBANCE_CODES[d.kind], *d.force, *d.moment, d.angular_frequency,
                   1.0 if d.frame == "inertial" else 0.0)
        x0[r] = hover_state(sc.plant_vehicle)
        pp[r] = sc.plant_vehicle.as_vector()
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
        sub = [a[idx] for a in (cmd, dist, x0, pp, pc, dt, K, integ, rp, Kx, Kc, S, Ks, AmI, Bm,
                                opts)]
        m_sub = np.zeros((idx.size, 12))
        s_sub = np.zeros((idx.size, 4))
        st_sub = np.zeros(idx.size, dtype=np.int64)
        sp_sub = np.full(idx.size, -1, dtype=np.int64)
        cl_sub = np.zeros(idx.size, dtype=np.int64)
        old = None
        if threads is not None and compiled._HAVE_NUMBA:
            import numba

            old = numba.get_num_threads()
            numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
        try:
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
    metrics[:, 6:10] /= n_rec[:, None]
    sat /= n_rec[:, None]
    metrics[:, 10] = np.degrees(metrics[:, 10])
    names: list[str] = []
    steps: list[int | None] = []
    from rpfc.sim.result import FlightStatus
    from rpfc.sim.runner import status_message

    for r in range(R):
        if bad[r]:
            names.append("error")
            steps.append(None)
            metrics[r] = np.nan
            continue
        s = compiled.STATUS_CODES[int(status[r])]
        names.append(s)
        steps.append(None if step[r] < 0 else int(step[r]))
        sc = scenarios[r]
        assert not isinstance(sc, BaseException)
        messages[r] = status_message(FlightStatus(s), sc.limits)
    return BatchOutput(metrics=metrics, saturation=sat, status=names, status_step=steps,
                       clipped=clipped, messages=messages, elapsed=elapsed)
