"""The compiled flight engine (numba): a whole flight in one kernel, no Python per step.

A flight is a block of one of the compiled engines' kernel (:mod:`rpfc.sim.lockstep`):
the parts of a sample (:mod:`rpfc.sim.sample`, the order written once) run the same
per-sample functions as the readable Python engine, compiled: the dynamics
(:func:`~rpfc.quadrotor.dynamics.quadrotor_derivative_into`), the attitude-command
generator and the mixer (:mod:`rpfc.quadrotor.cascade`), the PFC/RPFC law in gain form
(:func:`~rpfc.control.kernel.gain_law_into`, proven equal to eqs. 21/48 by the tests),
the integrator stages, actuation and the checks (:mod:`rpfc.sim.harness`). The inputs
are packed by :func:`~rpfc.sim.packing.pack_runs`; what the engine flies is the table of
:mod:`rpfc.sim.engines`. Compilation is cached on disk.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import HAVE_NUMBA, available
from rpfc.sim.compiled_flight import CompiledFlight
from rpfc.sim.engines import unsupported_reason as _unsupported
from rpfc.sim.layout import LOOP_NAMES, record_views
from rpfc.sim.lockstep import fly_block_of_one
from rpfc.sim.packing import INTEGRATOR_CODES, flight_extras, pack_runs, run_outputs
from rpfc.sim.result import STATUS_CODES, FlightStatus

if TYPE_CHECKING:
    from rpfc.sim.conditions import LimitsSpec
    from rpfc.sim.specs import Scenario

__all__ = [
    "INTEGRATOR_CODES",
    "STATUS_CODES",
    "CompiledFlight",
    "available",
    "fly_compiled",
    "unsupported_reason",
]

FloatArray = NDArray[np.float64]

_HAVE_NUMBA = HAVE_NUMBA
if HAVE_NUMBA:
    import numba  # noqa: F401  (benchmarks read compiled.numba.__version__)


def unsupported_reason(scenario: Scenario) -> str | None:
    """Why the compiled engine cannot fly ``scenario``, or None if it can
    (:func:`rpfc.sim.engines.unsupported_reason`)."""
    return _unsupported(scenario, "compiled")


def fly_compiled(scenario: Scenario, limits: LimitsSpec, record: bool = True) -> CompiledFlight:
    """Run the compiled kernel for a validated scenario (a block of one flight)."""
    inputs, _ = pack_runs([scenario], limits, strict=True)
    outputs, extras = run_outputs(1), flight_extras(scenario, record)
    start = time.perf_counter()
    fly_block_of_one(inputs, outputs, extras)
    elapsed = time.perf_counter() - start
    K = int(inputs.K[0])
    step = int(outputs.step[0])
    n = K if step < 0 else step
    rpfc_loops = tuple(name for j, name in enumerate(LOOP_NAMES) if inputs.rp[0, j])
    blocks, loops = record_views(extras.record, K, n, rpfc_loops) if record else ({}, {})
    return CompiledFlight(
        t=np.arange(n, dtype=np.float64) * scenario.simulation.dt,
        position_command=extras.zeta_c[:n],
        blocks=blocks,
        loops=loops,
        metrics=outputs.metrics[0],
        status=FlightStatus.from_code(int(outputs.status[0])),
        status_step=None if step < 0 else step,
        clipped=int(outputs.clipped[0]),
        saturated=outputs.sat[0],
        elapsed=elapsed,
    )
