"""How a flight ended: :class:`FlightStatus` (the kernels' integer codes, the CLI's exit
codes, the one-line reasons) and :func:`judge`, the verdict of the scenario's
``[criteria]`` on a flight flown whole (every engine's flights are judged here)."""

from __future__ import annotations

import enum
from collections.abc import Iterable
from typing import TYPE_CHECKING

from rpfc.sim.conditions import LimitsSpec
from rpfc.sim.criteria import CRITERIA_STATUSES, verdict

if TYPE_CHECKING:
    from rpfc.sim.specs import Scenario

__all__ = ["STATUS_CODES", "FlightStatus", "judge", "status_message"]


class FlightStatus(enum.StrEnum):
    """How a flight ended.

    ``OK`` — the whole duration was flown, within the scenario's ``[criteria]``. Four
    statuses stop the flight and keep the record up to the last sample before the
    failure: ``NON_FINITE`` (NaN/inf in the state), ``ATTITUDE_SINGULAR`` (|Theta| reached
    the limit near 90 deg where R_r is singular), ``POSITION_DIVERGED`` (|zeta| beyond the
    position bound), ``TILT_EXCEEDED`` (|roll| or |pitch| beyond the tilt limit for the
    tilt time, by default 60 deg for 0.3 s as PX4's failure detector). Four more are
    given after the flight to one flown whole but badly (:mod:`rpfc.sim.criteria`):
    ``POSITION_ERROR`` (RMS position error), ``YAW_ERROR`` (RMS yaw error),
    ``TILT_HIGH`` (largest tilt) and ``SATURATED`` (share of samples the actuators could
    not give what was asked) above their bounds. :attr:`flown` is True for ``OK`` and
    these four.

    Examples
    --------
    >>> s = FlightStatus("tilt_exceeded")
    >>> s is FlightStatus.TILT_EXCEEDED, s.diverged, s.flown, s.exit_code
    (True, True, False, 4)
    >>> FlightStatus.OK == "ok", FlightStatus.OK.diverged, FlightStatus.OK.exit_code
    (True, False, 0)
    >>> y = FlightStatus.YAW_ERROR
    >>> y.diverged, y.flown, y.exit_code
    (False, True, 9)
    >>> FlightStatus.from_code(FlightStatus.TILT_EXCEEDED.code) is FlightStatus.TILT_EXCEEDED
    True
    """

    OK = "ok"
    NON_FINITE = "non_finite"
    ATTITUDE_SINGULAR = "attitude_singular"
    POSITION_DIVERGED = "position_diverged"
    TILT_EXCEEDED = "tilt_exceeded"
    # flown whole, outside [criteria] (never a kernel's code; the order of
    # rpfc.sim.criteria.CRITERIA_STATUSES)
    POSITION_ERROR = "position_error"
    YAW_ERROR = "yaw_error"
    TILT_HIGH = "tilt_high"
    SATURATED = "saturated"

    @property
    def exit_code(self) -> int:
        """CLI exit code: 0 ok, 3 non_finite, 4 tilt_exceeded, 5 position_diverged,
        6 attitude_singular, 9 flown whole but outside the criteria."""
        return {
            "ok": 0,
            "non_finite": 3,
            "tilt_exceeded": 4,
            "position_diverged": 5,
            "attitude_singular": 6,
        }.get(self.value, 9)

    @property
    def diverged(self) -> bool:
        """True when the flight stopped before its end (not :attr:`flown`)."""
        return not self.flown

    @property
    def flown(self) -> bool:
        """True when the whole duration was flown: OK or a criteria status."""
        return self is FlightStatus.OK or self.value in CRITERIA_STATUSES

    @property
    def code(self) -> int:
        """The integer the flight kernels return for this status: its index in
        :data:`STATUS_CODES` (the order of the members above; 0 is OK)."""
        return STATUS_CODES.index(self.value)

    @classmethod
    def from_code(cls, code: int) -> FlightStatus:
        """The status of a kernel's integer code."""
        return cls(STATUS_CODES[code])

    def message(self, limits: LimitsSpec) -> str:
        """The one-line reason for a status the kernels give (the same from both
        engines), with the limits of a :class:`~rpfc.sim.conditions.LimitsSpec`; a
        criteria status's reason comes from :func:`rpfc.sim.criteria.verdict`."""
        return {
            "ok": "",
            "non_finite": "the state became non-finite",
            "attitude_singular": f"|Theta| reached {limits.attitude_singular:g} deg "
            "(R_r is singular at 90 deg)",
            "tilt_exceeded": f"|roll| or |pitch| exceeded {limits.tilt:g} deg for "
            f"{limits.tilt_time:g} s",
            "position_diverged": f"|zeta| exceeded {limits.position:g} m",
        }.get(self.value, f"flown whole, outside the criteria ({self.value})")


#: Kernel status codes -> FlightStatus values, in the order the members are declared.
STATUS_CODES: tuple[str, ...] = tuple(s.value for s in FlightStatus)


def status_message(status: FlightStatus, lim: LimitsSpec) -> str:
    """The one-line reason for a status (the same from both engines)."""
    return FlightStatus(status).message(lim)


def judge(
    scenario: Scenario,
    *,
    ise: dict[str, float],
    max_tilt_deg: float,
    saturation: Iterable[float],
    clipped_steps: int,
    samples: int,
) -> tuple[FlightStatus, str]:
    """The status of a flight the kernels flew whole (``ok``) under the scenario's
    ``[criteria]`` (:func:`rpfc.sim.criteria.verdict`), and its reason: the one place
    every engine's flight is judged, from the metrics every engine returns (a recorded
    :class:`~rpfc.sim.result.FlightResult` and a campaign batch's metric row alike).

    Examples
    --------
    >>> import rpfc
    >>> s = rpfc.paper_scenario("rpfc", 2)
    >>> ise = dict.fromkeys(("x", "y", "z", "psi"), 0.0)
    >>> judge(s, ise=ise, max_tilt_deg=55.0, saturation=(0.0,) * 4, clipped_steps=0,
    ...       samples=10001)
    (<FlightStatus.TILT_HIGH: 'tilt_high'>, 'largest tilt 55 deg above criteria.tilt = 50 deg')
    """
    name, message = verdict(
        scenario.criteria,
        ise=ise,
        max_tilt_deg=max_tilt_deg,
        saturation=tuple(float(v) for v in saturation),
        clipped_steps=int(clipped_steps),
        samples=int(samples),
        dt=scenario.simulation.dt,
    )
    return FlightStatus(name), message
