"""Robust tuning of a design file: true plants drawn from ``[mismatch]`` and goals over them.

Draw ``j`` of a seed is the same whatever the number of draws and in every trial (one
:class:`numpy.random.SeedSequence` child per draw), so trials are compared on the same
plants (common random numbers); the validation uses another seed.

A factor multiplies the design file's plant matrix (``A``, ``B``, ``C``) or one entry of it
(``A[i][j]``) as written, before the zero-order hold of a continuous plant. Each draw's
loop is analysed as the nominal one (:func:`rpfc.tuning.problem.linear_goals`, with the
draw as the true plant); the goals over the draws are the median, the quantile (the bad
side) and the worst value of each, and ``failed_share``, the share of draws whose loop is
not STABLE or whose run did not end ``ok``.
"""

from __future__ import annotations

import copy
import re
from typing import Any

import numpy as np

from rpfc.campaign.spec import draw_value
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel
from rpfc.schema.tune import LINEAR_OBJECTIVES, MAXIMIZED

__all__ = ["draw_plants", "robust_goals"]

_ENTRY = re.compile(r"([ABC])(?:\[(\d+)\]\[(\d+)\])?")


def _model(plant: dict[str, Any]) -> DiscreteModel:
    A, B, C = (np.asarray(plant[k], dtype=float) for k in ("A", "B", "C"))
    if plant.get("form", "continuous") == "continuous":
        return DiscreteModel.from_continuous(A, B, C, float(plant["dt"]))
    return DiscreteModel(A, B, C, float(plant["dt"]))


def draw_plants(
    plant: dict[str, Any], mismatch: dict[str, Any], count: int, seed: int
) -> list[DiscreteModel]:
    """The true plants of a ``[mismatch]`` table: ``count`` draws of its factors from
    ``seed``, or its list of plants.

    Parameters
    ----------
    plant : dict
        The design file's ``[plant]`` table.
    mismatch : dict
        ``{"factors": {name: {dist: args}}}`` or ``{"plants": [{"A": ...}, ...]}``.

    Raises
    ------
    DesignError
        A factor's entry outside its matrix, or a listed plant of the wrong shape.

    Examples
    --------
    >>> p = {"form": "discrete", "A": [[0.5]], "B": [[1.0]], "C": [[1.0]], "dt": 1.0}
    >>> ms = draw_plants(p, {"factors": {"B": {"uniform": [2.0, 2.0]}}}, 3, 0)
    >>> [float(m.B[0, 0]) for m in ms]
    [2.0, 2.0, 2.0]
    """
    plants = mismatch.get("plants") or []
    if plants:
        out = []
        for i, listed in enumerate(plants):
            table = dict(plant)
            table.update({k: v for k, v in listed.items() if v is not None})
            try:
                out.append(_model(table))
            except DesignError as exc:
                raise DesignError(f"mismatch.plants[{i}]: {exc}") from None
        return out
    factors = mismatch.get("factors") or {}
    children = np.random.SeedSequence(seed).spawn(count)
    out = []
    for child in children:
        rng = np.random.default_rng(child)  # draw j: its own child, whatever the count
        table = copy.deepcopy(plant)
        mats = {k: np.asarray(table[k], dtype=float) for k in ("A", "B", "C")}
        for name, dist in factors.items():
            f = float(draw_value(rng, dist))
            m = _ENTRY.fullmatch(name)
            if m is None:  # pragma: no cover - refused by the schema
                raise DesignError(f"mismatch.factors: {name!r} is not A, B, C or A[i][j]")
            mat, row, col = m.group(1), m.group(2), m.group(3)
            if row is None:
                mats[mat] = mats[mat] * f
                continue
            r, c = int(row), int(col)
            if r >= mats[mat].shape[0] or c >= mats[mat].shape[1]:
                raise DesignError(
                    f"mismatch.factors.{name}: the plant's {mat} is "
                    f"{mats[mat].shape[0]} x {mats[mat].shape[1]}"
                )
            mats[mat] = mats[mat].copy()
            mats[mat][r, c] *= f
        table.update({k: v.tolist() for k, v in mats.items()})
        out.append(_model(table))
    return out


def _stat(values: list[float], goal: str, quantile: float) -> dict[str, float]:
    v = np.asarray(values, dtype=float)
    high = goal not in MAXIMIZED  # the bad side of a minimised goal is high
    if not high:
        v = -v
    with np.errstate(invalid="ignore"):
        med = float(np.median(v))
        q = float(np.quantile(v, quantile, method="higher"))
    worst = float(np.max(v))
    sign = 1.0 if high else -1.0
    return {
        f"median_{goal}": sign * med,
        f"quantile_{goal}": sign * q,
        f"worst_{goal}": sign * worst,
    }


def robust_goals(per_draw: list[dict[str, float]], quantile: float) -> dict[str, float]:
    """The goals over the draws (module docstring) from each draw's linear goals.

    Examples
    --------
    >>> g = robust_goals([{"ise": 1.0, "failed": 0.0}, {"ise": 3.0, "failed": 0.0},
    ...                   {"ise": float("inf"), "failed": 1.0}], 0.5)
    >>> g["median_ise"], g["worst_ise"], round(g["failed_share"], 3)
    (3.0, inf, 0.333)
    """
    out: dict[str, float] = {}
    for goal in LINEAR_OBJECTIVES:
        vals = [d[goal] for d in per_draw if goal in d]
        if vals:
            out.update(_stat(vals, goal, quantile))
    out["failed_share"] = float(np.mean([d.get("failed", 1.0) for d in per_draw]))
    return out
