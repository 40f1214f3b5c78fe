"""The tune file declaration (``rpfc tune FILE``): a target, a search space, the goals.

Example (``examples/tuning/dc-motor-pfc.toml``)::

    name = "dc-motor-pfc"
    design = "dc-motor.toml"            # a design file (linear analysis) ...
    # scenario = "paper-rpfc-condition2" # ... or a scenario / paper preset (flights)
    objectives = ["ise", "effort"]
    trials = 60
    seed = 1

    [space]
    first_point = {low = 0.01, high = 0.2, unit = "s"}
    time_constant = {low = 0.01, high = 0.5}

    [constraints]
    settling_time = {max = 0.3}
    overshoot = {max = 2.0}

A scenario target puts its knobs per loop (``[space.translational]``,
``[space.rotational]``) and flies a Monte Carlo campaign per trial (``[flights]``).

A design target can draw the true plant of each trial (``[mismatch]``): factors on the
design file's plant matrices from stated distributions, or a list of plants; the goals
are then statistics over the draws (``median_ise``, ``quantile_ise``, ``worst_ise``,
``failed_share``, ...; :data:`ROBUST_STATISTICS`).
"""

from __future__ import annotations

import difflib
import re
from typing import Annotated, Any, Literal

import pydantic
from pydantic import BaseModel, ConfigDict, Field, Strict
from pydantic_core import PydanticCustomError

from rpfc.fields import Finite, Integer, Matrix, OneOf, Text, key
from rpfc.schema.campaign import Distribution, parameter_keys

__all__ = [
    "FLIGHT_GOAL_UNITS",
    "FLIGHT_OBJECTIVES",
    "GOAL_UNITS",
    "KNOBS",
    "KNOB_UNITS",
    "LINEAR_OBJECTIVES",
    "MAXIMIZED",
    "ROBUST_OBJECTIVES",
    "ROBUST_STATISTICS",
    "SAMPLERS",
    "Bounds",
    "FlightsTable",
    "FractionBounds",
    "KnobSpace",
    "Limit",
    "MismatchPlant",
    "MismatchTable",
    "PointBounds",
    "SpaceTable",
    "SpreadBounds",
    "TimeBounds",
    "TuneFile",
]

_CONFIG = ConfigDict(extra="forbid", frozen=True)
_FACTOR_KEY = re.compile(r"[ABC](\[\d+\]\[\d+\])?")

#: The knobs of one PFC/RPFC loop a tune may vary (the others keep the base value).
KNOBS: tuple[str, ...] = (
    "first_point",
    "point_spread",
    "time_constant",
    "sliding_time_constant",
    "sigma_first_point",
    "sigma_point_spread",
    "sigma_time_constant",
    "max_downward_force",
)
#: Goals from the linear analysis of a design file (its ``[simulation]`` step and
#: disturbance, the closed-loop eigenvalues, the margins).
LINEAR_OBJECTIVES: tuple[str, ...] = (
    "settling_time",
    "overshoot",
    "undershoot",
    "rise_time",
    "ise",
    "effort",
    "peak_input",
    "spectral_radius",
    "dominant_time_constant",
    "disk_margin",
    "gain_margin",
    "phase_margin",
    "delay_margin",
)
#: Statistics of a linear goal over the drawn true plants (``[mismatch]``): the median,
#: the ``[mismatch] quantile`` (the bad side: high for a minimised goal, low for a
#: maximised one) and the worst draw, named ``median_ise``, ``quantile_ise``,
#: ``worst_ise``, ...
ROBUST_STATISTICS: tuple[str, ...] = ("median", "quantile", "worst")
#: Goals of a tune with ``[mismatch]``: every statistic of every linear goal, and
#: ``failed_share``: the share of draws whose loop is not STABLE or whose run did not end
#: ``ok`` (0-1).
ROBUST_OBJECTIVES: tuple[str, ...] = (
    *(f"{s}_{g}" for s in ROBUST_STATISTICS for g in LINEAR_OBJECTIVES),
    "failed_share",
)
#: Goals from the flights of a Monte Carlo campaign (quadrotor scenario).
FLIGHT_OBJECTIVES: tuple[str, ...] = (
    "median_ise",
    "p95_ise",
    "failed_share",
    "median_max_tilt",
)
#: The units of each goal of a design file (linear, and the statistics of [mismatch]):
#: ISE = integral of the squared error (summed over the outputs), effort = integral of
#: the squared input (sums over the samples times dt).
GOAL_UNITS: dict[str, str] = {
    "settling_time": "s",
    "overshoot": "%",
    "undershoot": "%",
    "rise_time": "s",
    "ise": "output² s",
    "effort": "input² s",
    "peak_input": "input",
    "spectral_radius": "1",
    "dominant_time_constant": "s",
    "disk_margin": "1",
    "gain_margin": "dB",
    "phase_margin": "deg",
    "delay_margin": "s",
    "failed_share": "fraction",
}
#: The units of each flight goal (a scenario): a flight's ISE is the paper's sum over
#: the samples of the squared error (no dt), in m² (``metric = "position"``) or rad²
#: (``"attitude"``, :func:`rpfc.tuning.outputs.goal_unit`).
FLIGHT_GOAL_UNITS: dict[str, str] = {
    "median_ise": "m²",
    "p95_ise": "m²",
    "failed_share": "fraction",
    "median_max_tilt": "deg",
}
#: The units of each knob's sampled value (a point is sampled in samples whatever the
#: unit of its bounds; a spread is last point / first point).
KNOB_UNITS: dict[str, str] = {
    "first_point": "samples",
    "point_spread": "ratio",
    "time_constant": "s",
    "sliding_time_constant": "s",
    "sigma_first_point": "samples",
    "sigma_point_spread": "ratio",
    "sigma_time_constant": "s",
    "max_downward_force": "of M g",
}
GOAL_UNITS.update({f"{s}_{g}": GOAL_UNITS[g] for s in ROBUST_STATISTICS for g in LINEAR_OBJECTIVES})
#: Goals that are maximised (the others are minimised).
_MARGINS = ("disk_margin", "gain_margin", "phase_margin", "delay_margin")
MAXIMIZED: frozenset[str] = frozenset(
    {*_MARGINS, *(f"{s}_{g}" for s in ROBUST_STATISTICS for g in _MARGINS)}
)
#: Optuna samplers by name.
SAMPLERS: tuple[str, ...] = ("tpe", "nsga2", "random")


class Bounds(BaseModel):
    """One knob's search interval."""

    model_config = _CONFIG
    low: Finite = key(meaning="lowest value", gt=0)
    high: Finite = key(meaning="highest value", gt=0)
    unit: Annotated[str, OneOf(("s", "samples", "ratio"))] | None = key(
        "units of low and high: s or samples for a point (default samples), s for a time "
        "constant, ratio for a spread (last point / first point)",
        default=None,
    )
    log: Annotated[bool, Strict()] = key("sample on a log scale", default=True)

    @pydantic.model_validator(mode="after")
    def _ordered(self) -> Any:
        if self.low > self.high:
            raise PydanticCustomError(
                "bounds_order",
                "@: needs low <= high, got low = {low}, high = {high}",
                {"low": self.low, "high": self.high},
            )
        return self


class PointBounds(Bounds):
    """The interval of a coincidence point, in s or samples."""

    unit: Annotated[str, OneOf(("s", "samples"))] | None = key(
        "units of low and high: s or samples (default samples)", default=None
    )


class SpreadBounds(Bounds):
    """The interval of a spread: last point / first point, a ratio >= 1."""

    low: Finite = key(meaning="lowest ratio", ge=1)
    high: Finite = key(meaning="highest ratio", ge=1)
    unit: Annotated[str, OneOf(("ratio",))] | None = key("ratio (the default)", default=None)


class TimeBounds(Bounds):
    """The interval of a time constant, s."""

    unit: Annotated[str, OneOf(("s",))] | None = key("s (the default)", default=None)


class FractionBounds(Bounds):
    """The interval of a fraction (of the vehicle weight)."""

    unit: Annotated[str, OneOf(("ratio",))] | None = key("ratio (the default)", default=None)


def _spread_meaning(what: str) -> str:
    return (
        f"{what}: the last point over the first (ratio >= 1); the points in between are "
        "evenly spaced (the number of points is the base design's)"
    )


class KnobSpace(BaseModel):
    """The knobs of one loop; a knob left out keeps the base design's value."""

    model_config = _CONFIG
    first_point: PointBounds | None = key("first coincidence point i_1", default=None)
    point_spread: SpreadBounds | None = key(_spread_meaning("coincidence points"), default=None)
    time_constant: TimeBounds | None = key("T, the reference time constant (s)", default=None)
    sliding_time_constant: TimeBounds | None = key(
        "RPFC: tau of the sliding surface, S = [I, tau I] (quadrotor) or its n - m poles at "
        "exp(-dt / tau) (a design file), s",
        default=None,
    )
    sigma_first_point: PointBounds | None = key("RPFC: first sigma coincidence point", default=None)
    sigma_point_spread: SpreadBounds | None = key(
        _spread_meaning("RPFC: sigma coincidence points"), default=None
    )
    sigma_time_constant: TimeBounds | None = key("RPFC: T_sigma (s)", default=None)
    max_downward_force: FractionBounds | None = key(
        "quadrotor translational loop: the upper bound of the z force f_u,z as a fraction of "
        "the nominal weight M g (input_limits, with the applied anti-windup); the rotors "
        "cannot pull down, and a demand near M g leaves little thrust, so the tilt for "
        "the horizontal force grows until the rotors saturate",
        default=None,
    )

    def given(self) -> dict[str, Bounds]:
        """The knobs with bounds, by name."""
        return {k: getattr(self, k) for k in KNOBS if getattr(self, k) is not None}


class SpaceTable(KnobSpace):
    """``[space]``: the knobs of a design file's controller, or per loop of a scenario."""

    translational: KnobSpace | None = key("scenario: the translational loop", default=None)
    rotational: KnobSpace | None = key("scenario: the rotational loop", default=None)


class Limit(BaseModel):
    """A constraint on one goal: at most ``max`` and/or at least ``min``."""

    model_config = _CONFIG
    max: Finite | Literal["baseline"] | None = key(
        'upper bound, or "baseline": the base design\'s own value', default=None
    )
    min: Finite | None = key("lower bound", default=None)


def _known_parameters(data: dict[str, Distribution]) -> dict[str, Distribution]:
    known = parameter_keys()
    for name in data:
        if name not in known:
            raise PydanticCustomError(
                "unknown_parameter",
                "@: unknown key {name}; the parameters are the scenario's dotted keys "
                "(docs/files.md)",
                {"name": name},
            )
    return data


class FlightsTable(BaseModel):
    """``[flights]``: the Monte Carlo campaign each trial flies (scenario target)."""

    model_config = _CONFIG
    draws: Integer = key("vehicles per trial", default=150, ge=1)
    seed: Integer = key(
        "seed of the trials' draws (the same vehicles every trial)", default=506, ge=0
    )
    random: Annotated[dict[str, Distribution], pydantic.AfterValidator(_known_parameters)] = key(
        "parameter = distribution, as a campaign's [random] (docs/guide/campaigns.md)",
        factory=dict,
    )
    metric: Annotated[str, OneOf(("position", "attitude"))] = key(
        "ISE summed over x, y, z (position) or phi, theta, psi (attitude)", default="position"
    )
    validate_draws: Integer = key(
        "vehicles of the final validation on a fresh draw (0: none)", default=1000, ge=0
    )
    validate_seed: Integer = key(
        "seed of the validation draw (not seen by the tuner)", default=1, ge=0
    )


class MismatchPlant(BaseModel):
    """One true plant of ``[mismatch] plants``: the design file's plant with these matrices
    (same form and dt; a matrix left out keeps the design file's)."""

    model_config = _CONFIG
    A: Matrix | None = key("state matrix, n x n", default=None)
    B: Matrix | None = key("input matrix, n x m", default=None)
    C: Matrix | None = key("output matrix, m x n", default=None)


class MismatchTable(BaseModel):
    """``[mismatch]`` (design target): the true plants each trial is analysed on."""

    model_config = _CONFIG
    factors: dict[str, Distribution] = key(
        "matrix or entry = distribution of a factor on it: A, B, C (the whole matrix) or "
        "`A[i][j]` (one entry, 0-based), on the design file's plant as written (before the "
        "zero-order hold of a continuous plant); every draw draws each factor",
        factory=dict,
    )
    plants: list[MismatchPlant] = key(
        "a list of true plants instead of factors (each analysed every trial)", factory=list
    )
    draws: Integer = key("true plants drawn per trial (the same every trial)", default=50, ge=1)
    seed: Integer = key("seed of the trials' draws", default=506, ge=0)
    quantile: Finite = key(
        "the quantile of the quantile_ goals (the bad side), 0-1", default=0.95, ge=0, le=1
    )
    validate_draws: Integer = key(
        "fresh draws of the final validation of the base and the chosen design (0: none)",
        default=1000,
        ge=0,
    )
    validate_seed: Integer = key(
        "seed of the validation draws (not seen by the tuner)", default=1, ge=0
    )

    @pydantic.model_validator(mode="after")
    def _one_source(self) -> Any:
        if bool(self.factors) == bool(self.plants):
            raise PydanticCustomError(
                "mismatch_source", "give factors (distributions) or plants (a list), not both"
            )
        for name in self.factors:
            if not _FACTOR_KEY.fullmatch(name):
                raise PydanticCustomError(
                    "mismatch_factor",
                    "factors: {name!r} is not A, B, C or an entry such as `A[0][1]`",
                    {"name": name},
                )
        return self


class TuneFile(BaseModel):
    """A tune file."""

    model_config = ConfigDict(extra="forbid", frozen=True, title="Tune")

    name: Text | None = key("the study's name (the file's stem when omitted)", default=None)
    description: Text = key("one line on what the tune is for", default="")
    design: Text | None = key(
        "a design file (path relative to this file): tuned on its linear analysis",
        default=None,
    )
    scenario: Text | None = key(
        "a scenario file or paper preset (paper-rpfc-condition2): tuned on flights",
        default=None,
    )
    objectives: Annotated[list[Text], Field(min_length=1)] = key(
        meaning="goals, the first one chooses the design from the Pareto front; "
        f"linear: {', '.join(LINEAR_OBJECTIVES)}; flights: {', '.join(FLIGHT_OBJECTIVES)}"
    )
    constraints: dict[str, Limit] = key(
        "goal = {max = ..., min = ...}: a design outside is infeasible", factory=dict
    )
    space: SpaceTable = key(meaning="the search space")
    flights: FlightsTable = key(factory=FlightsTable, meaning="scenario target: the Monte Carlo")
    mismatch: MismatchTable | None = key(
        "design target: the true plants of each trial (robust tuning); goals over the draws",
        default=None,
    )
    trials: Integer = key("trials in the study (a resumed study counts its own)", default=100, ge=1)
    timeout: Finite | None = key("stop starting trials after this long (s)", default=None, gt=0)
    seed: Integer = key("seed of the sampler", default=0, ge=0)
    sampler: Annotated[str, OneOf(SAMPLERS)] = key(
        "Optuna sampler: tpe (multi-objective TPE), nsga2 or random", default="tpe"
    )
    batch: Integer = key(
        "trials asked together and evaluated in parallel (fixed, so a seed gives one result "
        "whatever the number of workers)",
        default=4,
        ge=1,
    )

    @pydantic.model_validator(mode="after")
    def _consistent(self) -> Any:
        if self.design is None and self.scenario is None:
            raise PydanticCustomError(
                "tune_target",
                "the target is missing: give design (a design file) or scenario (flights)",
            )
        if self.design is not None and self.scenario is not None:
            raise PydanticCustomError(
                "tune_target", "give design (a design file) or scenario (flights), not both"
            )
        if self.scenario is not None and self.mismatch is not None:
            raise PydanticCustomError(
                "tune_target",
                "mismatch: a scenario draws its vehicles in [flights] random, not [mismatch]",
            )
        if self.scenario is not None:
            names, what = FLIGHT_OBJECTIVES, "flights (scenario)"
        elif self.mismatch is not None:
            names, what = ROBUST_OBJECTIVES, "a design file with [mismatch]"
        else:
            names, what = LINEAR_OBJECTIVES, "a design file"
        for where, goals in (("objectives", self.objectives), ("constraints", self.constraints)):
            for goal in goals:
                if goal not in names:
                    close = difflib.get_close_matches(goal, names, n=1, cutoff=0.75)
                    raise PydanticCustomError(
                        "tune_goal",
                        "{where}: '{goal}' is not a goal of {what}; one of {names}{hint}",
                        {
                            "where": where,
                            "goal": goal,
                            "what": what,
                            "names": ", ".join(names),
                            "hint": f"; did you mean {close[0]!r}?" if close else "",
                        },
                    )
        loops = (self.space.translational, self.space.rotational)
        if self.scenario is not None and self.space.given():
            raise PydanticCustomError(
                "tune_space",
                "space: a scenario's knobs go per loop: [space.translational], [space.rotational]",
            )
        if self.design is not None and any(loop is not None for loop in loops):
            raise PydanticCustomError(
                "tune_space", "space: a design file's knobs go in [space] itself (no loop tables)"
            )
        if not self.space.given() and not any(loop and loop.given() for loop in loops):
            raise PydanticCustomError(
                "tune_space", "space names no knob; give one of {k}", {"k": ", ".join(KNOBS)}
            )
        return self
