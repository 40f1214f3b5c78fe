"""The search space: knobs with bounds (seconds or samples) and a trial's controller values.

A loop's coincidence points come from two knobs, the first point ``i_1`` and the spread
``i_N / i_1``; the ``N`` points (N of the base design, the number of basis functions)
are evenly spaced from ``i_1`` to ``i_N`` and kept strictly increasing.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from rpfc.errors import DesignError, TuneError
from rpfc.schema.tune import KNOBS, Bounds, KnobSpace

__all__ = [
    "KNOB_KEYS",
    "Knob",
    "LoopBase",
    "check_knobs",
    "evenly_spread",
    "held_values",
    "knobs_of",
    "loop_values",
]

_POINT_KNOBS = ("first_point", "sigma_first_point")
_SPREAD_KNOBS = ("point_spread", "sigma_point_spread")


@dataclass(frozen=True)
class Knob:
    """One Optuna parameter: its name (``loop.knob``), bounds in the sampled units, kind,
    and ``least``, the smallest value the knob can take whatever the space (a point: 1
    sample; a spread: 1), None when the knob can go as near 0 as wanted."""

    name: str
    low: float
    high: float
    log: bool
    integer: bool
    least: float | None = None

    def suggest(self, trial: Any) -> float:
        """Ask the trial for this knob's value."""
        if self.integer:
            return int(trial.suggest_int(self.name, int(self.low), int(self.high), log=self.log))
        return float(trial.suggest_float(self.name, self.low, self.high, log=self.log))


#: The controller keys each knob sets: a knob is only for a loop that has them all.
KNOB_KEYS: dict[str, tuple[str, ...]] = {
    "first_point": ("coincidence_points",),
    "point_spread": ("coincidence_points",),
    "time_constant": ("time_constant",),
    "sliding_time_constant": ("switching_matrix",),
    "sigma_first_point": ("sigma_coincidence_points",),
    "sigma_point_spread": ("sigma_coincidence_points",),
    "sigma_time_constant": ("sigma_time_constant",),
    "max_downward_force": ("input_limits", "anti_windup"),
}


def check_knobs(space: KnobSpace, keys: Collection[str], what: str, prefix: str = "") -> None:
    """Refuse a knob of ``space`` whose controller keys the loop has not.

    Parameters
    ----------
    space : KnobSpace
        One loop's knobs (``[space]`` of a design file, ``[space.LOOP]`` of a scenario).
    keys : collection of str
        The keys of that loop's controller table (its kind's).
    what : str
        The loop as the message names it, e.g. ``"the design file's controller (kind pfc)"``.
    prefix : str
        ``""`` or ``"LOOP."``: the knobs' dotted names below ``space``.

    Raises
    ------
    TuneError
        Naming ``space.<prefix><knob>``, the key the loop lacks and the knobs it has.

    Examples
    --------
    >>> check_knobs(KnobSpace(sigma_time_constant={"low": 0.1, "high": 1.0}),
    ...             ("coincidence_points", "time_constant"), "the controller (kind pfc)")
    Traceback (most recent call last):
    ...
    rpfc.errors.TuneError: space.sigma_time_constant: the controller (kind pfc) has no key
    sigma_time_constant (what this knob sets); its knobs are first_point, point_spread, ...
    """
    has = set(keys)
    for knob in space.given():
        if knob == "max_downward_force" and prefix != "translational.":
            continue  # refused by knobs_of, with its own reason
        missing = [k for k in KNOB_KEYS[knob] if k not in has]
        if missing:
            fit = [k for k in KNOBS if all(key in has for key in KNOB_KEYS[k])]
            if prefix != "translational.":
                fit = [k for k in fit if k != "max_downward_force"]
            raise TuneError(
                f"space.{prefix}{knob}: {what} has no key {' or '.join(missing)} (what this "
                f"knob sets); its knobs are {', '.join(fit) or 'none'}"
            )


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
        return Knob(name, ilo, ihi, b.log, True, least=1)
    if knob in _SPREAD_KNOBS:
        if unit not in (None, "ratio"):
            raise DesignError(f"space.{name}.unit must be 'ratio' (last point / first point)")
        if b.low < 1.0:
            raise DesignError(f"space.{name}.low must be >= 1 (a ratio of points), got {b.low}")
        if not b.high <= MAX_POINT:
            raise DesignError(f"space.{name}.high must be <= {MAX_POINT:,} (a ratio), got {b.high}")
        return Knob(name, b.low, b.high, b.log, False, least=1.0)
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


def held_values(base: LoopBase, values: Mapping[str, float], prefix: str = "") -> dict[str, float]:
    """The knob values (by name with ``prefix``) the loop's controller holds for a trial:
    a spread as ``last / first`` of the points :func:`loop_values` gives (rounded to whole
    samples and kept increasing), the other knobs as sampled.

    Parameters
    ----------
    base : LoopBase
        The loop's base design (what a knob left out keeps).
    values : mapping
        The trial's sampled knob values by name (points in samples, a spread a ratio,
        time constants in s).
    prefix : str
        ``""`` or ``"LOOP."``: the loop's knobs are those named ``prefix + knob``.

    Returns
    -------
    dict
        Knob name -> held value, in the units of the sampled one.

    Examples
    --------
    Three points cannot start at 1 sample and spread less than 3 (1, 2, 3):

    >>> held_values(LoopBase((80, 90, 150), 0.2), {"first_point": 1, "point_spread": 2.089})
    {'first_point': 1, 'point_spread': 3.0}
    """
    new = loop_values(base, values, prefix)
    out: dict[str, float] = {}
    for knob in KNOBS:
        name = prefix + knob
        if name not in values:
            continue
        key = "sigma_coincidence_points" if knob.startswith("sigma_") else "coincidence_points"
        if knob in _POINT_KNOBS and key in new:
            out[name] = new[key][0]
        elif knob in _SPREAD_KNOBS and key in new:
            out[name] = new[key][-1] / new[key][0]
        else:
            out[name] = values[name]
    return out
