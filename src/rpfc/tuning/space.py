"""The search space: knobs with bounds (seconds or samples) and a trial's controller values.

A loop's coincidence points come from two knobs, the first point ``i_1`` and the spread
``i_N / i_1``; the ``N`` points (N of the base design, the number of basis functions)
are evenly spaced from ``i_1`` to ``i_N`` and kept strictly increasing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from rpfc.errors import DesignError
from rpfc.schema.tune import Bounds, KnobSpace

__all__ = ["Knob", "LoopBase", "evenly_spread", "knobs_of", "loop_values"]

_POINT_KNOBS = ("first_point", "sigma_first_point")
_SPREAD_KNOBS = ("point_spread", "sigma_point_spread")


@dataclass(frozen=True)
class Knob:
    """One Optuna parameter: its name (``loop.knob``), bounds in the sampled units, kind."""

    name: str
    low: float
    high: float
    log: bool
    integer: bool

    def suggest(self, trial: Any) -> float:
        """Ask the trial for this knob's value."""
        if self.integer:
            return int(trial.suggest_int(self.name, int(self.low), int(self.high), log=self.log))
        return float(trial.suggest_float(self.name, self.low, self.high, log=self.log))


#: The last coincidence point a tune may ask for, samples (a longer horizon is refused).
MAX_POINT = 10_000_000


def _knob(name: str, knob: str, b: Bounds, dt: float) -> Knob:
    unit = b.unit
    if knob in _POINT_KNOBS:
        unit = unit or "samples"
        if unit == "ratio":
            raise DesignError(f"space.{name}.unit must be 's' or 'samples' for a point")
        lo, hi = (b.low / dt, b.high / dt) if unit == "s" else (b.low, b.high)
        if not (math.isfinite(hi) and hi <= MAX_POINT):  # a point far past any horizon
            raise DesignError(
                f"space.{name}.high: {b.high} {unit} is {hi:.4g} samples at dt = {dt} s; "
                f"at most {MAX_POINT:,}"
            )
        ilo, ihi = max(1, math.ceil(lo - 1e-9)), math.floor(hi + 1e-9)
        if ilo > ihi:
            raise DesignError(
                f"space.{name}: [{b.low}, {b.high}] {unit} holds no sample at dt = {dt} s"
            )
        return Knob(name, ilo, ihi, b.log, True)
    if knob in _SPREAD_KNOBS:
        if unit not in (None, "ratio"):
            raise DesignError(f"space.{name}.unit must be 'ratio' (last point / first point)")
        if b.low < 1.0:
            raise DesignError(f"space.{name}.low must be >= 1 (a ratio of points), got {b.low}")
        if not b.high <= MAX_POINT:
            raise DesignError(f"space.{name}.high must be <= {MAX_POINT:,} (a ratio), got {b.high}")
        return Knob(name, b.low, b.high, b.log, False)
    if knob == "max_downward_force":
        if unit not in (None, "ratio"):
            raise DesignError(f"space.{name}.unit must be 'ratio' (a fraction of M g)")
        return Knob(name, b.low, b.high, b.log, False)
    if unit not in (None, "s"):
        raise DesignError(f"space.{name}.unit must be 's' (a time constant), got {unit!r}")
    return Knob(name, b.low, b.high, b.log, False)


def knobs_of(space: KnobSpace, dt: float, prefix: str = "") -> list[Knob]:
    """The Optuna parameters of one loop's space (names ``prefix`` + knob)."""
    given = space.given()
    if "max_downward_force" in given and prefix != "translational.":
        raise DesignError(
            f"space.{prefix}max_downward_force: only the translational loop of a scenario "
            "has a z force to bound"
        )
    return [_knob(prefix + k, k, b, dt) for k, b in given.items()]


def evenly_spread(first: int, spread: float, count: int) -> tuple[int, ...]:
    """``count`` strictly increasing points from ``first`` to ``round(first * spread)``.

    Examples
    --------
    >>> evenly_spread(80, 1.875, 3), evenly_spread(5, 1.0, 3), evenly_spread(7, 3.0, 1)
    ((80, 115, 150), (5, 6, 7), (7,))
    """
    if count == 1:
        return (int(first),)
    last = max(round(first * spread), first + count - 1)
    pts = [round(v) for v in np.linspace(first, last, count)]
    for j in range(1, count):
        pts[j] = max(pts[j], pts[j - 1] + 1)
    return tuple(pts)


@dataclass(frozen=True)
class LoopBase:
    """The base design's values of one loop (what a knob left out keeps)."""

    coincidence_points: tuple[int, ...]
    time_constant: float
    sigma_coincidence_points: tuple[int, ...] | None = None
    sigma_time_constant: float | None = None


def loop_values(base: LoopBase, values: Mapping[str, float], prefix: str = "") -> dict[str, Any]:
    """The loop's controller keys for one trial (``values`` by knob name with ``prefix``).

    ``sliding_time_constant`` and ``max_downward_force`` are returned as they are (their
    keys depend on the plant).
    """

    def get(k: str) -> Any:
        return values.get(prefix + k)

    out: dict[str, Any] = {}
    pts = base.coincidence_points
    if get("first_point") is not None or get("point_spread") is not None:
        first = int(get("first_point") or pts[0])
        spread = float(get("point_spread") or pts[-1] / pts[0])
        out["coincidence_points"] = list(evenly_spread(first, spread, len(pts)))
    if get("time_constant") is not None:
        out["time_constant"] = float(get("time_constant"))
    spts = base.sigma_coincidence_points
    if spts is not None and (
        get("sigma_first_point") is not None or get("sigma_point_spread") is not None
    ):
        first = int(get("sigma_first_point") or spts[0])
        spread = float(get("sigma_point_spread") or spts[-1] / spts[0])
        out["sigma_coincidence_points"] = list(evenly_spread(first, spread, len(spts)))
    if get("sigma_time_constant") is not None:
        out["sigma_time_constant"] = float(get("sigma_time_constant"))
    for k in ("sliding_time_constant", "max_downward_force"):
        if get(k) is not None:
            out[k] = float(get(k))
    return out
