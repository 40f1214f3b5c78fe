"""What the compiled flight engine returns (:mod:`rpfc.sim.compiled`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rpfc.sim.result import FlightStatus

__all__ = ["CompiledFlight"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class CompiledFlight:
    """What :func:`fly_compiled` returns: the record trimmed to the samples flown.

    Attributes
    ----------
    t : ndarray (K,)
        Sample times, s.
    position_command : ndarray (K, 3)
        zeta_c, m.
    blocks : dict
        The record's per-sample blocks by name (``state``, ``attitude_command``,
        ``rotor_command``, ``force``, ``moment``; see :data:`~rpfc.sim.layout.RECORD_COLUMNS`),
        empty without a record.
    loops : dict
        ``{loop: {"u0", "u1", "sigma"}}`` for the RPFC loops (with a record).
    metrics : ndarray (12,)
        The kernel's metric row (layout :data:`~rpfc.sim.layout.METRIC_NAMES`; sums of
        O^2 and the tilt in rad).
    status : FlightStatus
    status_step : int or None
    clipped : int
        Samples where the mixer clipped.
    saturated : ndarray (4,)
        Saturated samples per rotor.
    elapsed : float
        Wall time of the kernel, s.
    """

    t: FloatArray
    position_command: FloatArray
    blocks: dict[str, FloatArray]
    loops: dict[str, dict[str, FloatArray]]
    metrics: FloatArray
    status: FlightStatus
    status_step: int | None
    clipped: int
    saturated: FloatArray
    elapsed: float
