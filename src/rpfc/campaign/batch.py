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

import contextlib
import numbers
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import HAVE_NUMBA, MATHS, available
from rpfc.errors import SimulationError
from rpfc.sim import compiled
from rpfc.sim.conditions import LimitsSpec
from rpfc.sim.criteria import CriteriaSpec, within
from rpfc.sim.engines import NO_NUMBA, SUPPORT, table_reason
from rpfc.sim.layout import METRIC_NAMES, finish_metrics
from rpfc.sim.lockstep import BLOCK, fly_runs
from rpfc.sim.packing import no_extras, pack_runs, run_outputs
from rpfc.sim.result import FlightStatus, judge
from rpfc.sim.scenario import Scenario

__all__ = ["BATCH_KERNELS", "METRIC_NAMES", "BatchOutput", "fly_batch"]

FloatArray = NDArray[np.float64]


@contextlib.contextmanager
def _threads(threads: int | None) -> Iterator[None]:
    """numba's thread count set to ``threads`` for the block (None: left as it is)."""
    if threads is None or not HAVE_NUMBA:
        yield
        return
    import numba

    old = numba.get_num_threads()
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(old)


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


#: Where the criteria's metrics are in a metric row.
_ISE = tuple((k, METRIC_NAMES.index(f"ise_{k}")) for k in ("x", "y", "z", "psi"))
_TILT = METRIC_NAMES.index("max_tilt_deg")

#: The batch kernels: "lockstep" (default; :mod:`rpfc.sim.lockstep`) and "per-flight"
#: (one flight per ``prange`` iteration, the reference the lockstep kernel is tested
#: against).
BATCH_KERNELS = ("lockstep", "per-flight")


# What the batch engine flies, the compiled engine flies (fly_batch checks a run once).
if any("batch" in row.engines and "compiled" not in row.engines for row in SUPPORT):
    raise RuntimeError("engine table: the batch engine flies a feature the compiled one does not")


def _within_criteria(
    scenarios: list[Scenario | BaseException],
    flown: NDArray[np.bool_],
    metrics: FloatArray,
    sat: FloatArray,
    clipped: NDArray[np.int64],
    n_rec: FloatArray,
) -> NDArray[np.bool_]:
    """True for the runs ``flown`` whole that their ``[criteria]`` find ``ok``, judged
    all at once per criteria (:func:`~rpfc.sim.criteria.within`); the other flown runs are
    judged one by one (:func:`~rpfc.sim.result.judge`: their status and message)."""
    out = np.zeros(len(scenarios), dtype=bool)
    groups: dict[int, tuple[CriteriaSpec, list[int], list[float]]] = {}
    for r in map(int, np.flatnonzero(flown)):
        sc = scenarios[r]
        assert not isinstance(sc, BaseException)  # a flown run has its scenario
        group = groups.get(id(sc.criteria))
        if group is None:
            group = groups[id(sc.criteria)] = (sc.criteria, [], [])
        group[1].append(r)
        group[2].append(sc.simulation.dt)
    for criteria, rows, dts in groups.values():
        idx = np.asarray(rows, dtype=np.intp)
        m = metrics[idx]
        out[idx] = within(
            criteria,
            ise_xyz=m[:, _ISE[0][1]] + m[:, _ISE[1][1]] + m[:, _ISE[2][1]],
            ise_psi=m[:, _ISE[3][1]],
            max_tilt_deg=m[:, _TILT],
            saturation_max=sat[idx].max(axis=1),
            clipped_steps=clipped[idx].astype(float),
            samples=n_rec[idx],
            dt=np.array(dts),
        )
    return out


def fly_batch(
    scenarios: list[Scenario | BaseException],
    threads: int | None = None,
    *,
    kernel: str = "lockstep",
    block: int | None = None,
    maths: str = "ieee",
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
    maths : {"ieee", "vector"}, optional
        The special functions of the kernel: the IEEE library (default, the reference;
        what :func:`rpfc.simulate` uses) or the inline, vectorisable ones of
        :mod:`rpfc._vecmath` (at most 1 ulp from the library; a campaign's default).
        Runs with wind or sensor noise fly through the single flight (IEEE).

    Returns
    -------
    BatchOutput
        Per run: the metric row (ISE m^2 / rad^2, MSV (rad/s)^2, largest tilt deg,
        largest rotor speed rad/s), the rotors' saturated shares, status, stop step,
        clipped samples and message; and the kernel's wall time, s.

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
    if maths not in MATHS:
        raise SimulationError(f"maths must be one of {', '.join(map(repr, MATHS))}, got {maths!r}")
    R = len(scenarios)
    messages = [""] * R
    bad = np.zeros(R, dtype=bool)
    single = np.zeros(R, dtype=bool)
    start = time.perf_counter()
    compiled_here = available()  # numba, checked once for the runs
    for r, sc in enumerate(scenarios):
        if isinstance(sc, BaseException):
            bad[r], messages[r] = True, str(sc)
            continue
        if not compiled_here:
            bad[r], messages[r] = True, NO_NUMBA
            continue
        if table_reason(sc, "batch") is None:  # then the compiled engine flies it too
            continue
        reason = table_reason(sc, "compiled")
        if reason is not None:
            bad[r], messages[r] = True, reason
        else:
            single[r] = True
    skip = ValueError("not in the batch")
    inputs, errors = pack_runs(
        [skip if bad[r] or single[r] else sc for r, sc in enumerate(scenarios)]
    )
    outputs = run_outputs(R)
    for r, err in enumerate(errors):
        if err is not None and not (bad[r] or single[r]):
            bad[r], messages[r] = True, err
    for r in map(int, np.flatnonzero(single)):
        sc = scenarios[r]
        assert not isinstance(sc, BaseException)
        try:
            out = compiled.fly_compiled(sc, sc.limits, record=False)
        except Exception as exc:  # recorded as the run's status
            bad[r], messages[r] = True, str(exc)
            continue
        inputs.K[r] = sc.simulation.samples
        outputs.metrics[r], outputs.sat[r] = out.metrics, out.saturated
        outputs.status[r] = out.status.code
        outputs.step[r] = -1 if out.status_step is None else out.status_step
        outputs.clipped[r] = out.clipped
    good = ~bad & ~single
    if good.any():
        idx = np.flatnonzero(good)
        part = outputs.rows(idx)
        if kernel == "per-flight":
            block = 1
        elif block is None:  # every thread gets a block
            block = max(1, min(BLOCK, -(-idx.size // _numba_threads())))
        with _threads(threads):
            fly_runs(int(block), inputs.rows(idx), part, no_extras(), maths)
        for a, b in zip(outputs, part, strict=True):
            a[idx] = b
    metrics, sat, status, step, clipped = outputs
    K = inputs.K
    elapsed = time.perf_counter() - start
    # MSV: the kernel sums O^2 over the recorded samples
    n_rec = np.where(step >= 0, step, K).astype(float)
    finish_metrics(metrics, n_rec)
    sat /= n_rec[:, None]
    names: list[str] = []
    steps: list[int | None] = []
    # (code, limits) -> the status and its message
    said: dict[tuple[int, int], tuple[LimitsSpec, FlightStatus, str]] = {}
    flown_ok = ~bad & (status == FlightStatus.OK.code)
    passed = _within_criteria(scenarios, flown_ok, metrics, sat, clipped, n_rec)
    # Python numbers, converted once (the same values as the arrays' elements)
    rows, sats, codes, stops = metrics.tolist(), sat.tolist(), status.tolist(), step.tolist()
    clips, recorded = clipped.tolist(), n_rec.tolist()
    for r in range(R):
        if bad[r]:
            names.append("error")
            steps.append(None)
            metrics[r] = np.nan
            continue
        sc = scenarios[r]
        assert not isinstance(sc, BaseException)
        code = codes[r]
        known = said.get((code, id(sc.limits)))
        if known is None or known[0] is not sc.limits:  # the runs share their limits
            first = FlightStatus.from_code(code)
            known = said[code, id(sc.limits)] = (sc.limits, first, first.message(sc.limits))
        _, s, messages[r] = known
        if s is FlightStatus.OK and not passed[r]:  # flown whole: judged against [criteria]
            m = rows[r]
            s, messages[r] = judge(
                sc,
                ise={k: m[i] for k, i in _ISE},
                max_tilt_deg=m[_TILT],
                saturation=sats[r],
                clipped_steps=clips[r],
                samples=int(recorded[r]),
            )
        names.append(s.value)
        steps.append(None if stops[r] < 0 else stops[r])
    return BatchOutput(
        metrics=metrics,
        saturation=sat,
        status=names,
        status_step=steps,
        clipped=clipped,
        messages=messages,
        elapsed=elapsed,
    )
