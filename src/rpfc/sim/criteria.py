"""Flight criteria: was a flight that flew its whole duration also a good flight?

A flight that ends ``ok`` in the kernels (no failure detector fired) is judged once more,
after the flight, against the scenario's ``[criteria]``: RMS position error, RMS yaw error,
largest tilt and the share of samples the actuators could not give what was asked. The
first bound exceeded becomes the flight's status (``position_error``, ``yaw_error``,
``tilt_high``, ``saturated``; see docs/failures.md). Every engine gets the same verdict:
:func:`verdict` reads only the metrics that every engine returns (the ISE sums, the largest
tilt, the plant's rotor-clip shares, the mixer's clipped samples), from the recorded flight
(:class:`~rpfc.sim.result.FlightResult`) or from a batch's metric row.

The RMS values and the share are averaged over ``max(T, averaging_time)``: a flight
shorter than ``averaging_time`` is judged as if it had flown on target for the rest, so a
start-up transient alone (the paper's 2 m climb costs 1.5-2.5 m^2 s) does not fail a short
flight.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.errors import ScenarioError
from rpfc.fields import Number, declared, key

__all__ = ["CRITERIA_STATUSES", "CriteriaSpec", "verdict", "within"]

#: The statuses of a flight flown whole but outside its criteria, in the order checked.
CRITERIA_STATUSES = ("position_error", "yaw_error", "tilt_high", "saturated")


@declared("criteria", ScenarioError)
class CriteriaSpec:
    """Bounds of a good flight (checked after a flight that flew its whole duration).

    Attributes
    ----------
    position_error : float
        RMS of |zeta_c - zeta| over the flight, m; above it: "position_error". 0.5 m is
        about 3x the worst paper flight (0.18 m, PFC under Condition 3), 2.5 arm
        lengths; ``inf``: not checked.
    yaw_error : float
        RMS of psi_c - psi, deg; above it: "yaw_error". 5 deg is about 4x the worst
        paper flight (1.34 deg, PFC under Condition 2); a vehicle that loses its heading
        for a few seconds (a spin) is far above it.
    tilt : float
        Largest tilt angle arccos(cos Phi cos Theta), deg; above it: "tilt_high". 50 deg:
        beyond about 48 deg the capped thrust of the realistic preset (0.75 of a 2:1
        rotor thrust, 1.5 M g) no longer carries the weight (cos 48.2 deg = 1 / 1.5); it
        is 5 deg above PX4's commanded tilt limit of 45 deg (limited flights overshoot it
        by under 1 deg) and 10 deg below the failure detector's 60 deg.
    saturation : float
        Share of samples (0..1) in which the actuators could not give what was asked:
        the larger of the plant's clip share of any rotor and the share of samples in
        which the mixer gave up part of the moment (``clipped_steps``); above it:
        "saturated". 0.1: short bursts (a climb, a step) are normal, a tenth of the
        flight without the asked authority is not.
    averaging_time : float
        The RMS values and the share are averaged over at least this time, s: a shorter
        flight counts as on target for the rest (a start-up transient does not fail it).

    Examples
    --------
    >>> c = CriteriaSpec()
    >>> c.position_error, c.yaw_error, c.tilt, c.saturation, c.averaging_time
    (0.5, 5.0, 50.0, 0.1, 20.0)
    >>> CriteriaSpec(tilt=-1.0)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: criteria.tilt must be positive (deg), got -1.0
    """

    position_error: Number = key(
        "RMS position error above which a flown flight is position_error (inf: not checked)",
        "m",
        default=0.5,
        gt=0,
    )
    yaw_error: Number = key(
        "RMS yaw error above which a flown flight is yaw_error (inf: not checked)",
        "deg",
        default=5.0,
        gt=0,
    )
    tilt: Number = key(
        "largest tilt above which a flown flight is tilt_high (inf: not checked)",
        "deg",
        default=50.0,
        gt=0,
    )
    saturation: Number = key(
        "share of samples the actuators could not give what was asked, above which a "
        "flown flight is saturated (1: not checked)",
        "1",
        default=0.1,
        ge=0,
        le=1,
    )
    averaging_time: Number = key(
        "least time the RMS errors and the saturation share are averaged over",
        "s",
        default=20.0,
        ge=0,
        allow_inf_nan=False,
    )


def verdict(
    criteria: CriteriaSpec,
    *,
    ise: Mapping[str, float],
    max_tilt_deg: float,
    saturation: Sequence[float],
    clipped_steps: int,
    samples: int,
    dt: float,
) -> tuple[str, str]:
    """The status of a flight flown whole, and its one-line reason.

    Parameters
    ----------
    criteria : CriteriaSpec
    ise : mapping
        ISE sums per output (``x, y, z, psi`` used; m^2, rad^2; :mod:`rpfc.sim.metrics`).
    max_tilt_deg : float
        Largest tilt, deg.
    saturation : sequence of 4 float
        Share of samples the plant clipped each rotor's command.
    clipped_steps : int
        Samples in which the mixer gave up part of the moment.
    samples : int
        Recorded samples.
    dt : float
        Sample time, s.

    Returns
    -------
    (str, str)
        ``("ok", "")``, or the first criterion exceeded (:data:`CRITERIA_STATUSES`) and a
        message naming every one exceeded.

    Examples
    --------
    A 100 s flight (10,001 samples) with a steady 1 m error in x:

    >>> ise = {"x": 10001.0, "y": 0.0, "z": 0.0, "psi": 0.0}
    >>> verdict(CriteriaSpec(), ise=ise, max_tilt_deg=10.0, saturation=(0.0,) * 4,
    ...         clipped_steps=0, samples=10001, dt=0.01)
    ('position_error', 'RMS position error 1 m above criteria.position_error = 0.5 m')
    >>> verdict(CriteriaSpec(position_error=2.0), ise=ise, max_tilt_deg=10.0,
    ...         saturation=(0.0,) * 4, clipped_steps=0, samples=10001, dt=0.01)
    ('ok', '')
    """
    if samples <= 0:
        return "ok", ""
    values = _judged(
        criteria,
        ise["x"] + ise["y"] + ise["z"],
        ise["psi"],
        max_tilt_deg,
        max(saturation),
        float(clipped_steps),
        float(samples),
        dt,
    )
    bounds = [getattr(criteria, check[1]) for check in _CHECKS]
    failed = [  # a NaN value fails too
        (check, v, b) for check, v, b in zip(_CHECKS, values, bounds, strict=True) if not v <= b
    ]
    if not failed:
        return "ok", ""
    reasons = "; ".join(
        f"{what} {value:.3g}{' ' + unit if unit else ''} above criteria.{name} = {bound:g}"
        f"{' ' + unit if unit else ''}"
        for (_, name, what, unit), value, bound in failed
    )
    return failed[0][0][0], reasons


#: The checks in their order: (status, criteria key, what is judged, unit).
_CHECKS = (
    ("position_error", "position_error", "RMS position error", "m"),
    ("yaw_error", "yaw_error", "RMS yaw error", "deg"),
    ("tilt_high", "tilt", "largest tilt", "deg"),
    ("saturated", "saturation", "saturated share", ""),
)


def _judged(
    criteria: CriteriaSpec,
    ise_xyz: Any,
    ise_psi: Any,
    max_tilt_deg: Any,
    saturation_max: Any,
    clipped_steps: Any,
    samples: Any,
    dt: Any,
) -> tuple[Any, Any, Any, Any]:
    """The values :data:`_CHECKS` bounds, of one flight (floats) or of many (arrays),
    by the same arithmetic: RMS position error m, RMS yaw error deg, largest tilt deg,
    saturated share."""
    # averaged over at least averaging_time: a short flight is on target for the rest
    n = np.maximum(samples, criteria.averaging_time / dt)
    pos = np.sqrt(ise_xyz / n)  # sums of squares: >= 0 or NaN
    yaw = np.degrees(np.sqrt(ise_psi / n))
    share = np.maximum(saturation_max * samples, clipped_steps) / n
    return pos, yaw, max_tilt_deg, share


def within(
    criteria: CriteriaSpec,
    *,
    ise_xyz: NDArray[np.float64],
    ise_psi: NDArray[np.float64],
    max_tilt_deg: NDArray[np.float64],
    saturation_max: NDArray[np.float64],
    clipped_steps: NDArray[np.float64],
    samples: NDArray[np.float64],
    dt: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """Which of many flights flown whole :func:`verdict` finds ``ok``, all at once (a
    batch judges only the others one by one, for their status and message).

    Parameters
    ----------
    criteria : CriteriaSpec
    ise_xyz, ise_psi : ndarray
        Per flight: the sum of the x, y and z ISE sums (x + y + z, in that order), m^2;
        the yaw ISE sum, rad^2.
    max_tilt_deg, saturation_max, clipped_steps, samples, dt : ndarray
        Per flight: largest tilt deg, the largest of the rotors' clip shares, the
        mixer's clipped samples, recorded samples, sample time s.

    Returns
    -------
    ndarray of bool
        True where every bound holds (a NaN value fails; no samples: ``ok``).

    Examples
    --------
    >>> one = np.array([1.0])
    >>> within(CriteriaSpec(), ise_xyz=np.array([10001.0, 0.0]), ise_psi=0 * one,
    ...        max_tilt_deg=10 * one, saturation_max=0 * one, clipped_steps=0 * one,
    ...        samples=10001 * one, dt=0.01 * one).tolist()
    [False, True]
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        values = _judged(
            criteria, ise_xyz, ise_psi, max_tilt_deg, saturation_max, clipped_steps, samples, dt
        )
        ok = samples <= 0
        good = np.ones(np.broadcast(*values).shape, dtype=bool)
        for (_, name, _, _), v in zip(_CHECKS, values, strict=True):
            good &= v <= getattr(criteria, name)
    return ok | good
