"""After a tune: knobs that ended at a bound of the space, and the chosen design's check on
fresh true plants (a design file with ``[mismatch]``)."""

from __future__ import annotations

import math
from typing import Any

from rpfc.tuning.problem import TuneProblem, design_dict, mismatch_goals
from rpfc.tuning.space import Knob

__all__ = ["AT_BOUND", "bound_warnings", "linear_validation"]

#: A knob within this share of its range (log range for a log knob) of a bound sits there.
AT_BOUND = 0.02


def bound_warnings(knobs: list[Knob], params: dict[str, float]) -> list[str]:
    """One line per chosen knob at (within :data:`AT_BOUND` of) a bound of the space.

    Examples
    --------
    >>> k = Knob("time_constant", 0.01, 0.5, True, False)
    >>> print(*bound_warnings([k], {"time_constant": 0.0101}))
    time_constant = 0.0101 sits at the low bound 0.01 of the space: the best may lie
    below; widen [space] time_constant
    >>> bound_warnings([k], {"time_constant": 0.1})
    []
    """
    out = []
    for k in knobs:
        if k.name not in params or k.high <= k.low:
            continue
        v = float(params[k.name])
        f = (lambda x: math.log(x)) if k.log else (lambda x: x)
        share = (f(v) - f(k.low)) / (f(k.high) - f(k.low))
        if k.integer:
            side = "low" if v <= k.low else ("high" if v >= k.high else None)
        else:
            side = "low" if share <= AT_BOUND else ("high" if share >= 1 - AT_BOUND else None)
        if side is None:
            continue
        bound = k.low if side == "low" else k.high
        where = "below" if side == "low" else "above"
        out.append(
            f"{k.name} = {v:.4g} sits at the {side} bound {bound:.4g} of the space: the best "
            f"may lie {where}; widen [space] {k.name}"
        )
    return out


def linear_validation(
    problem: TuneProblem, params: dict[str, float], draws: int, seed: int
) -> dict[str, Any]:
    """The goals over ``draws`` fresh true plants (``seed``) of the base design and of the
    chosen one (``params``)."""
    base = mismatch_goals(problem, design_dict(problem, {}), draws, seed)
    chosen = mismatch_goals(problem, design_dict(problem, params), draws, seed)
    return {"draws": draws, "seed": seed, "baseline": base, "chosen": chosen}
