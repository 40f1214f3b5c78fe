"""Fault injection for the exported flight controller: a closed loop through the Python
plant in which the controller's measured state (or command) is corrupted on chosen steps,
stepped by the generated C and by :class:`~rpfc.codegen.reference.FlightReference` side
by side. Used by the tests (equal statuses, bounded commands) and by
``benchmarks/bench_faults.py`` (the recovery table of docs/guide/export-c.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.codegen.check import STATUS
from rpfc.codegen.reference import FlightReference

__all__ = ["RECOVERY_BAND", "FaultRun", "dropout", "fly_with_faults", "recovery_time"]

FloatArray = NDArray[np.float64]
#: Recovered: the position is back within this distance (m) of the fault-free flight's and
#: stays there to the end of the run.
RECOVERY_BAND = 0.05
#: A corruption of the inputs at step k: (k, x, zeta_c) -> (x seen, zeta_c seen).
Fault = Callable[[int, FloatArray, FloatArray], tuple[FloatArray, FloatArray]]


@dataclass
class FaultRun:
    """One closed-loop run: per step the C and reference statuses and commands, the
    refusal count of the C state, and the vehicle's true position (m)."""

    status_c: NDArray[np.int64]
    status_ref: NDArray[np.int64]
    omega_c: FloatArray
    omega_ref: FloatArray
    refusals: NDArray[np.int64]
    position: FloatArray


def dropout(entries: slice | list[int], start: int, steps: int, value: float = math.nan) -> Fault:
    """A fault that writes ``value`` into ``x[entries]`` for ``steps`` steps from ``start``.

    Examples
    --------
    >>> f = dropout(slice(6, 12), 10, 5)
    >>> x, zc = np.zeros(16), np.zeros(3)
    >>> bool(np.isnan(f(12, x, zc)[0][6])), bool(np.isnan(f(15, x, zc)[0][6]))
    (True, False)
    """

    def fault(k: int, x: FloatArray, zc: FloatArray) -> tuple[FloatArray, FloatArray]:
        if start <= k < start + steps:
            x = x.copy()
            x[entries] = value
        return x, zc

    return fault


def fly_with_faults(
    c: Any, scenario: Any, steps: int, fault: Fault | None = None, design: Any = None
) -> FaultRun:
    """Fly ``steps`` steps of ``scenario`` (its command and disturbance) through the
    Python plant with the C controller ``c`` (a :class:`~rpfc.codegen.check.CFlightController`
    of the scenario's export) commanding the rotors; the reference sees the same
    (corrupted) inputs."""
    from rpfc.quadrotor import hover_state, quadrotor_derivative, rk4_step

    design = design or scenario.flight_controller()
    dt = scenario.simulation.dt
    t = np.arange(steps) * dt
    zc_all = scenario.command.build()(t)
    F, M = scenario.disturbance.build()(t)
    p = scenario.plant_vehicle.as_vector()
    x = hover_state(design.params)
    ref = FlightReference(design)
    c.reset(x)
    ref.reset(x)
    out: dict[str, list[Any]] = {k: [] for k in ("sc", "sr", "oc", "or", "n", "pos")}
    w = np.zeros(13)
    for k in range(steps):
        xs, zs = (x, zc_all[k]) if fault is None else fault(k, x, zc_all[k])
        oc = c.step(xs, zs)
        om, status = ref.step(xs, zs)
        out["sc"].append(c.status)
        out["sr"].append(STATUS[status])
        out["oc"].append(oc)
        out["or"].append(om)
        out["n"].append(c.state.refusals)
        out["pos"].append(x[:3].copy())
        w[0:4], w[4:7], w[7:10] = oc, F[k], M[k]
        x = rk4_step(quadrotor_derivative, x, w, p, dt)
    return FaultRun(
        np.array(out["sc"]),
        np.array(out["sr"]),
        np.array(out["oc"]),
        np.array(out["or"]),
        np.array(out["n"]),
        np.array(out["pos"]),
    )


def recovery_time(run: FaultRun, clean: FaultRun, fault_end: int, dt: float) -> float:
    """Seconds from the end of the fault until the position is back within
    :data:`RECOVERY_BAND` of the fault-free flight for good; ``inf`` if it never is
    (or the vehicle's state stopped being finite)."""
    err = np.linalg.norm(run.position - clean.position, axis=1)
    if not np.all(np.isfinite(err)):
        return math.inf
    outside = np.flatnonzero(err[fault_end:] > RECOVERY_BAND)
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if last == err.size - fault_end - 1:
        return math.inf
    return (last + 1) * dt
