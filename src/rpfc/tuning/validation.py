"""After a tune: knobs that ended at a bound of the space, and the chosen design's check on
fresh true plants (a design file with ``[mismatch]``)."""

from __future__ import annotations

import math
from typing import Any

from rpfc.tuning.problem import TuneProblem, design_dict, mismatch_goals
from rpfc.tuning.space import Knob, held_values

__all__ = ["AT_BOUND", "bound_warnings", "held_knobs", "linear_validation"]

#: A knob within this share of its range (log range for a log knob) of a bound sits there.
AT_BOUND = 0.02


def bound_warnings(
    knobs: list[Knob], params: dict[str, float], held: dict[str, float] | None = None
) -> list[str]:
    """One line per chosen knob at (within :data:`AT_BOUND` of) a bound of the space.

    A knob at a low bound that is its smallest possible value (:attr:`Knob.least`: a
    point of 1 sample, a spread of 1) is said to be there, with no advice to widen the
    space. ``held``: the values the tuned controller holds (:func:`held_knobs`), named
    beside a sampled value they differ from.

    Examples
    --------
    >>> k = Knob("time_constant", 0.01, 0.5, True, False)
    >>> print(*bound_warnings([k], {"time_constant": 0.0101}))
    time_constant = 0.0101 sits at the low bound 0.01 of the space: the best may lie
    below; widen [space] time_constant
    >>> bound_warnings([k], {"time_constant": 0.1})
    []
    >>> print(*bound_warnings([Knob("first_point", 1, 50, True, True, least=1)],
    ...                       {"first_point": 1}))
    first_point = 1 sits at the low bound 1 of the space, the smallest value it can take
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
        text = f"{k.name} = {v:.4g}"
        if held is not None and k.name in held and f"{held[k.name]:.4g}" != f"{v:.4g}":
            text += f" (the tuned controller holds {held[k.name]:.4g})"
        if side == "low" and k.least is not None and k.low <= k.least:
            out.append(f"{text} sits at the low bound {bound:.4g} of the space, the smallest "
                       "value it can take")  # fmt: skip
            continue
        where = "below" if side == "low" else "above"
        out.append(
            f"{text} sits at the {side} bound {bound:.4g} of the space: the best may lie "
            f"{where}; widen [space] {k.name}"
        )
    return out


def held_knobs(problem: TuneProblem, params: dict[str, float]) -> dict[str, float]:
    """The chosen knob values the tuned file holds, by knob name (``loop.knob``): a
    spread after its points are rounded to whole samples
    (:func:`~rpfc.tuning.space.held_values`), the others as sampled.

    Parameters
    ----------
    problem : TuneProblem
        The tune's problem (its loops' base designs).
    params : dict
        The trial's knob values as Optuna sampled them.

    Returns
    -------
    dict
        Knob name -> held value (samples, ratio or s, as sampled), in ``params``' order.
    """
    out: dict[str, float] = {}
    for loop, base in problem.bases.items():
        out.update(held_values(base, params, f"{loop}." if loop else ""))
    return {k: out.get(k, v) for k, v in params.items()}


def linear_validation(
    problem: TuneProblem, params: dict[str, float], draws: int, seed: int
) -> dict[str, Any]:
    """The goals over ``draws`` fresh true plants (``seed``) of the base design and of the
    chosen one (``params``)."""
    base = mismatch_goals(problem, design_dict(problem, {}), draws, seed)
    chosen = mismatch_goals(problem, design_dict(problem, params), draws, seed)
    return {"draws": draws, "seed": seed, "baseline": base, "chosen": chosen}
