"""Starting designs from the PFC literature's rules of thumb.

``step-fraction``
    The coincidence point where the open-loop step response reaches a stated fraction
    of its final value: Richalet & O'Donovan, *Predictive Functional Control*, Springer
    2009, and Rossiter & Haber, "The effect of coincidence horizon on predictive
    functional control", *Processes* 3(1), 25-45, 2015, who analyse the choice and find
    points where the step response has risen to roughly 40-80 % a reliable range (a point
    far beyond the plant's dynamics gives the open-loop speed whatever T; a very early one
    an aggressive, fragile loop). One point, one basis function (a step input). Needs a
    stable plant (a final value); T defaults to the plant's dominant time constant.
``lambda``
    This package's rule, from the ``lambda(i_1) > 0.95`` diagnostic
    (:func:`rpfc.control.diagnostics.design_diagnostics`): put the first point where the
    reference has covered a fraction ``target`` of the way, ``i_1 = -T ln(1 - target) / dt``
    (``target = 1 - 1/e``: ``i_1 = T / dt``), so T sets the loop's speed; the other points
    spread evenly up to ``spread i_1``. Works on integrating and unstable plants too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel
from rpfc.tuning.space import evenly_spread

__all__ = ["RULES", "StartingDesign", "starting_design", "step_fraction_point"]

#: The rules :func:`starting_design` knows.
RULES: tuple[str, ...] = ("step-fraction", "lambda")


@dataclass(frozen=True)
class StartingDesign:
    """A rule's starting design (a design file's ``[controller]`` keys and why).

    Attributes
    ----------
    rule : str
    coincidence_points : tuple of int
        Samples.
    time_constant : float
        T, s.
    lambda_first : float
        ``lambda(i_1)`` of the result.
    reason : str
        How the rule arrived at the points.
    """

    rule: str
    coincidence_points: tuple[int, ...]
    time_constant: float
    lambda_first: float
    reason: str

    def controller_table(self) -> dict[str, Any]:
        """The ``[controller]`` keys of a PFC design file.

        Returns
        -------
        dict
            ``kind = "pfc"``, ``coincidence_points`` (a list, samples) and
            ``time_constant`` (s), ready to write as a design file's ``[controller]``.
        """
        return {
            "kind": "pfc",
            "coincidence_points": list(self.coincidence_points),
            "time_constant": self.time_constant,
        }


def _final_and_response(model: DiscreteModel, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    n, m = model.n, model.m
    rho = float(np.max(np.abs(np.linalg.eigvals(model.A))))
    if rho >= 1.0 - 1e-9:
        raise DesignError(
            f"the step-fraction rule needs a stable plant (a final value of the step "
            f"response); this one has a pole at |z| = {rho:.6g} (integrating or unstable): "
            "use rule='lambda'"
        )
    final = model.C @ np.linalg.solve(np.eye(n) - model.A, model.B)  # DC gain, m x m
    x = np.zeros((n, m))
    resp = np.empty((horizon + 1, m))
    resp[0] = 0.0
    for k in range(1, horizon + 1):
        x = model.A @ x + model.B  # unit step on every input, one at a time (columns)
        resp[k] = np.diag(model.C @ x)
    return np.diag(final), resp


def step_fraction_point(model: DiscreteModel, fraction: float = 0.5) -> int:
    """First sample where every output's open-loop step response (a unit step on its own
    input) reaches ``fraction`` of its final value.

    Parameters
    ----------
    model : DiscreteModel
        A stable plant with a nonzero DC gain on every channel (square: output i is
        driven by input i).
    fraction : float, optional
        The fraction of the final value, in (0, 1).

    Returns
    -------
    int
        The sample (>= 1) by which every channel has reached ``fraction``.

    Raises
    ------
    DesignError
        ``fraction`` is not in (0, 1), the plant is integrating or unstable, or a
        channel's DC gain is zero.

    Examples
    --------
    First-order plant ``y+ = 0.9 y + 0.1 u``: ``1 - 0.9^k >= 0.5`` first at k = 7.

    >>> step_fraction_point(DiscreteModel([[0.9]], [[0.1]], [[1.0]], 0.01))
    7
    """
    if not (isinstance(fraction, (int, float)) and 0.0 < fraction < 1.0):
        raise DesignError(f"fraction must be a number in (0, 1), got {fraction!r}")
    rho = float(np.max(np.abs(np.linalg.eigvals(model.A))))
    tau = -1.0 / math.log(rho) if 0.0 < rho < 1.0 else 1.0  # samples
    horizon = int(min(1e6, max(50.0, 50.0 * tau)))
    final, resp = _final_and_response(model, horizon)
    if np.any(np.abs(final) < 1e-12):
        raise DesignError("the step-fraction rule needs a nonzero DC gain on every channel")
    frac = resp / final[None, :]
    k = [int(np.flatnonzero(frac[:, i] >= fraction)[0]) for i in range(model.m)]
    return max(1, max(k))


def starting_design(
    model: DiscreteModel,
    rule: str = "step-fraction",
    *,
    fraction: float = 0.5,
    time_constant: float | None = None,
    points: int = 1,
    target: float = 1.0 - math.exp(-1.0),
    spread: float = 2.5,
) -> StartingDesign:
    """A starting PFC design from one of :data:`RULES` (module docstring).

    Parameters
    ----------
    model : DiscreteModel
        The plant (its dt sets the sample of each point).
    rule : {"step-fraction", "lambda"}
        step-fraction: one point where the open-loop step response reaches
        ``fraction`` (:func:`step_fraction_point`); lambda: points from ``target``.
    fraction : float
        step-fraction: the fraction of the final value (0-1; the literature's range 0.4-0.8).
    time_constant : float, optional
        T, s. step-fraction: default the plant's dominant time constant; lambda: required.
    points : int
        lambda: number of coincidence points (basis functions).
    target : float
        lambda: ``lambda(i_1)``, 0-1 (default 1 - 1/e = 0.632).
    spread : float
        lambda: last point / first point (>= 1).

    Returns
    -------
    StartingDesign
        The coincidence points (samples), T (s), ``lambda(i_1)`` of the result and the
        reason.

    Raises
    ------
    DesignError
        An unknown rule, or a value out of its range (naming it).

    Examples
    --------
    >>> di = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> s = starting_design(di, "lambda", time_constant=0.2, points=3)
    >>> s.coincidence_points, round(s.lambda_first, 3)
    ((20, 35, 50), 0.632)
    """
    dt = model.dt
    if rule == "step-fraction":
        k = step_fraction_point(model, fraction)
        rho = float(np.max(np.abs(np.linalg.eigvals(model.A))))
        tau_p = -dt / math.log(rho) if rho > 0.0 else dt
        T = tau_p if time_constant is None else float(time_constant)
        reason = (
            f"the open-loop step response reaches {fraction:.0%} of its final value at "
            f"sample {k} ({k * dt:g} s); T = "
            + ("the plant's dominant time constant" if time_constant is None else "given")
        )
        pts: tuple[int, ...] = (k,)
    elif rule == "lambda":
        if time_constant is None or not time_constant > 0:
            raise DesignError(f"rule 'lambda' needs time_constant > 0 (s), got {time_constant!r}")
        if not 0.0 < target < 1.0:
            raise DesignError(f"target must be in (0, 1), got {target!r}")
        if not isinstance(points, int) or points < 1:
            raise DesignError(f"points must be a positive integer, got {points!r}")
        T = float(time_constant)
        first = max(1, round(-T * math.log(1.0 - target) / dt))
        pts = evenly_spread(first, spread, points)
        reason = f"lambda(i1) = {target:.3g}: i1 = -T ln(1 - {target:.3g}) / dt = {first}"
    else:
        raise DesignError(f"rule must be one of {', '.join(map(repr, RULES))}, got {rule!r}")
    lam = 1.0 - math.exp(-pts[0] * dt / T)
    return StartingDesign(rule, pts, T, lam, reason)
