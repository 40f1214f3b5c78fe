"""Declarations of the controller sections: ``[controller]`` and its two loops'
``[controller.translational]`` / ``[controller.rotational]`` (Tables 2-3)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
from pydantic import BeforeValidator, ValidatorFunctionWrapHandler, WrapValidator

from rpfc.control import keys
from rpfc.control.keys import AntiWindup, SamplePoints, SigmaReference, TimeConstant
from rpfc.control.law import LoopDesign, LoopLaw
from rpfc.control.pfc import PFCDesign, design_pfc
from rpfc.control.rpfc import RPFCDesign, design_rpfc
from rpfc.errors import DesignError, ResourceBudgetError, ScenarioError
from rpfc.fields import Integer, Matrix3x6, Number, OneOf, declared, key, length_check
from rpfc.linear import DiscreteModel
from rpfc.sim.kinds import CONTROLLER_KINDS

__all__ = ["LOOP_KEYS_BY_KIND", "ControllerSpec", "LoopSettings", "UserLoop"]

#: The paper's baselines bound each translational input to this fraction of the weight.
WEIGHT_FRACTION = 0.5

_PFC_KEYS = ("coincidence_points", "time_constant", "input_limits")
_ISMC_KEYS = (
    "coincidence_points",
    "time_constant",
    "switching_matrix",
    "sigma_time_constant",
    "reaching_rate",
    "switching_gain",
)
#: The ``[controller.<loop>]`` keys each controller kind reads (besides ``kind``): the
#: keys :meth:`LoopSettings.design` passes on for that kind (the one home of this list;
#: reports show these keys only).
LOOP_KEYS_BY_KIND: dict[str, tuple[str, ...]] = {
    "pfc": _PFC_KEYS,
    "rpfc": (
        *_PFC_KEYS,
        "switching_matrix",
        "sigma_coincidence_points",
        "sigma_time_constant",
        "sigma_reference",
        "anti_windup",
    ),
    "mpc": (
        "coincidence_points",
        "time_constant",
        "horizon",
        "input_weight",
        "input_bound",
        "input_weight_fraction",
    ),
    "pid": ("coincidence_points", "time_constant", "input_bound", "input_weight_fraction"),
    "ismc": _ISMC_KEYS,
    "ismc-bl": (*_ISMC_KEYS, "boundary_layer"),
}
if set(LOOP_KEYS_BY_KIND) != set(CONTROLLER_KINDS):  # pragma: no cover - a declaration error
    raise ImportError("LOOP_KEYS_BY_KIND must list every controller kind")


#: Three numbers, +-inf allowed (one bound per input channel).
Bounds3 = Annotated[
    tuple[Number, Number, Number],
    BeforeValidator(length_check(3, "a list of 3 numbers")),
]


def _paper_s() -> tuple[tuple[float, ...], ...]:
    from rpfc.control.hypersurface import paper_switching_matrix

    return tuple(map(tuple, paper_switching_matrix().tolist()))


@declared("loop", ScenarioError)
class LoopSettings:
    """Parameters of one loop's PFC/RPFC (Tables 2-3) and of the baselines.

    Attributes
    ----------
    coincidence_points : tuple of int
        Samples.
    time_constant : float
        T, s.
    switching_matrix : tuple of tuples
        S (3 x 6), RPFC only.
    sigma_coincidence_points : tuple of int
        RPFC only.
    sigma_time_constant : float
        T_sigma, s, RPFC only.
    sigma_reference : str
        "decay", "printed" or "zero" (fitted paper preset).
    kind : str
        This loop's controller ("" = the ``[controller] kind``).
    horizon : int
        MPC horizon N, steps.
    input_bound : float or None
        MPC and PID symmetric input bound |u_i| <= bound (inf: none), in the loop's input
        units (N translational, N m rotational). None (translational loop only): the
        weight fraction ``input_weight_fraction`` M g of the scenario's vehicle.
    input_weight_fraction : float
        The fraction of M g that ``input_bound = None`` means, 1.
    input_weight : float
        MPC R = input_weight I (0: tuned to the PFC speed, see :mod:`rpfc.baselines.mpc`).
    switching_gain : float
        ISMC eps, sigma units per s.
    boundary_layer : float
        ISMC "ismc-bl" phi, sigma units.
    reaching_rate : float
        ISMC q, 1/s (0: 1 / sigma_time_constant).
    input_limits : tuple or None
        PFC/RPFC ``[lower, upper]`` bounds of the loop's input per channel (N or N m;
        docs/guide/saturation.md); None: unbounded (the paper).
    anti_windup : str
        RPFC anti-windup mode, one of ``ANTI_WINDUP_MODES`` ("none": the paper).

    Examples
    --------
    The scenario's controller kind designs the loop unless the loop names its own:

    >>> from dataclasses import replace
    >>> from rpfc.quadrotor.models import translational_model
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> loop = LoopSettings.paper_translational()
    >>> model = translational_model(QuadrotorParams(), 0.01)
    >>> d = loop.design(model, "rpfc", "translational")
    >>> type(d).__name__, d.Ksigma.shape, d.pfc.coincidence_points
    ('RPFCDesign', (3, 3), (80, 90, 150))
    >>> weight = 0.5 * 9.80665  # M g, N
    >>> type(replace(loop, kind="pid").design(model, "rpfc", "translational", weight)).__name__
    'PIDDesign'
    >>> LoopSettings((90, 80, 150), 0.2).design(model, "pfc", "translational")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: controller.translational: coincidence_points must be strictly ...
    >>> LoopSettings((80, 90, 150), -1.0)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: loop.time_constant must be positive (s), got -1.0
    >>> LoopSettings((80, 90, 150), True)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: loop.time_constant must be a number (s), got True
    """

    coincidence_points: SamplePoints = key(*keys.COINCIDENCE_POINTS)
    time_constant: TimeConstant = key(*keys.TIME_CONSTANT)
    switching_matrix: Matrix3x6 = key(*keys.SWITCHING_MATRIX, factory=_paper_s)
    sigma_coincidence_points: SamplePoints = key(
        *keys.SIGMA_COINCIDENCE_POINTS, default=(100, 110, 200)
    )
    sigma_time_constant: TimeConstant = key(*keys.SIGMA_TIME_CONSTANT, default=0.5)
    sigma_reference: SigmaReference = key(*keys.SIGMA_REFERENCE, default="zero")
    kind: Annotated[str, OneOf(("", *CONTROLLER_KINDS))] = key(
        "this loop's controller; empty: the [controller] kind", default=""
    )
    horizon: Integer = key("MPC horizon N", "steps", default=20, ge=1)
    input_bound: Number | None = key(
        "MPC and PID bound |u_i| <= input_bound "
        "(inf: none; translational loop: omitted means "
        "input_weight_fraction M g)",
        "N or N m",
        default=math.inf,
        ge=0,
    )
    input_weight_fraction: Number = key(
        "the fraction of the weight M g that an omitted input_bound means",
        "1",
        default=WEIGHT_FRACTION,
        gt=0,
    )
    input_weight: Number = key(
        "MPC R = input_weight I (0: tuned to the PFC speed)", default=0.0, ge=0, allow_inf_nan=False
    )
    switching_gain: Number = key("ISMC switching gain eps", "sigma units per s", default=20.0, ge=0)
    boundary_layer: Number = key(
        "ISMC boundary layer phi (ismc-bl)", "sigma units", default=0.05, ge=0
    )
    reaching_rate: Number = key(
        "ISMC reaching rate q (0: 1 / sigma_time_constant)", "1/s", default=0.0, ge=0
    )

    input_limits: tuple[Bounds3, Bounds3] | None = key(*keys.INPUT_LIMITS, default=None)
    anti_windup: AntiWindup = key(*keys.ANTI_WINDUP, default="none")

    @classmethod
    def paper_translational(cls) -> LoopSettings:
        """Table 2 (and the baselines' settings for this loop: |f_u,i| <= 0.5 M g of the
        scenario's vehicle, which keeps the thrust pointing up, and eps = 2 for ISMC)."""
        return cls(
            (80, 90, 150),
            0.2,
            sigma_coincidence_points=(100, 110, 200),
            sigma_time_constant=0.5,
            input_bound=None,
            switching_gain=2.0,
        )

    @classmethod
    def paper_rotational(cls) -> LoopSettings:
        """Table 3 (and the baselines' settings for this loop: ISMC eps = 100, so that
        eps dt exceeds the paper's matched moment disturbance |S B d| = 0.875, and a
        boundary layer of twice eps dt)."""
        return cls(
            (15, 20, 100),
            0.05,
            sigma_coincidence_points=(15, 20, 100),
            sigma_time_constant=0.2,
            switching_gain=100.0,
            boundary_layer=2.0,
        )

    def bound(self, weight: float | None) -> float:
        """The input bound of the MPC and PID baselines.

        Parameters
        ----------
        weight : float or None
            The vehicle's weight M g, N (for ``input_bound = None``).

        Returns
        -------
        float
            ``input_bound``, or (None) ``input_weight_fraction * weight``; N or N m.

        Examples
        --------
        >>> LoopSettings.paper_translational().bound(0.5 * 9.80665) == 0.5 * 0.5 * 9.80665
        True
        """
        if self.input_bound is None:
            if weight is None:
                raise ScenarioError(
                    "input_bound is omitted (a fraction of the weight M g): "
                    "design the loop with the vehicle's weight"
                )
            return self.input_weight_fraction * weight
        return self.input_bound

    def design(
        self,
        model: DiscreteModel,
        kind: str,
        loop: str,
        weight: float | None = None,
        limited: bool = False,
    ) -> LoopDesign:
        """Design this loop's controller on ``model``; errors name the loop.

        Parameters
        ----------
        model : DiscreteModel
            The loop's linear model (6 states, 3 inputs, the control period).
        kind : str
            The scenario's controller kind; this loop's own ``kind`` wins.
        loop : str
            "translational" or "rotational" (for the messages).
        weight : float or None, optional
            The vehicle's M g, N (for ``input_bound = None``).
        limited : bool, optional
            The cascade limits act (``[limits] max_tilt``), so a PFC/RPFC loop gets input
            limits (unbounded ones if none are set) through which it sees the input the
            cascade really applied.

        Returns
        -------
        LoopDesign
            A PFC, RPFC or baseline design.

        Raises
        ------
        ScenarioError
            The design fails, naming ``controller.<loop>``.
        """
        kind = self.kind or kind
        bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None
        bounds = self.input_limits
        if bounds is None and limited:
            bounds = ((-math.inf,) * 3, (math.inf,) * 3)
        try:
            if kind == "rpfc":
                return design_rpfc(
                    model,
                    self.coincidence_points,
                    self.time_constant,
                    np.asarray(self.switching_matrix, dtype=float),
                    self.sigma_coincidence_points,
                    self.sigma_time_constant,
                    self.sigma_reference,
                    input_limits=bounds,
                    anti_windup=self.anti_windup,
                )
            if kind == "pfc":
                return design_pfc(
                    model, self.coincidence_points, self.time_constant, input_limits=bounds
                )
            if self.input_limits is not None:
                raise DesignError(
                    f"input_limits is for PFC and RPFC loops; the {kind} baseline "
                    "has its own input_bound"
                )
            pfc = design_pfc(model, self.coincidence_points, self.time_constant)
            from rpfc import baselines

            bound = self.bound(weight)
            if kind == "mpc":
                return baselines.design_mpc(
                    model,
                    self.horizon,
                    R=self.input_weight if self.input_weight > 0 else None,
                    u_min=-bound,
                    u_max=bound,
                    like=pfc,
                )
            if kind == "pid":
                return baselines.design_pid(model, like=pfc, u_min=-bound, u_max=bound)
            rate = self.reaching_rate if self.reaching_rate > 0 else 1 / self.sigma_time_constant
            return baselines.design_ismc(
                pfc,
                np.asarray(self.switching_matrix, dtype=float),
                rate,
                self.switching_gain,
                self.boundary_layer if kind == "ismc-bl" else None,
            )
        except DesignError as exc:
            raise ScenarioError(f"controller.{loop}: {exc}") from exc
        except ResourceBudgetError as exc:
            raise ResourceBudgetError(f"controller.{loop}.{exc}") from exc


@dataclass(frozen=True, eq=False)
class UserLoop:
    """A user's loop law in a scenario (the Python API): any :class:`~rpfc.LoopLaw`
    object given as ``ControllerSpec(translational=law)`` flies that loop as it is.

    The Python engine flies any law; the compiled engines fly a
    :class:`~rpfc.PFCDesign` or :class:`~rpfc.RPFCDesign` (their gain form) and refuse
    the others, naming the loop (``engine="auto"`` then falls back to Python).

    Attributes
    ----------
    law : LoopLaw
        The designed law; its model must have the loop's sizes (6 states, 3 inputs).

    Examples
    --------
    >>> from rpfc.quadrotor.models import translational_model
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> from rpfc import design_pfc
    >>> model = translational_model(QuadrotorParams(), 0.01)
    >>> loop = UserLoop(design_pfc(model, (80, 90, 150), 0.3))
    >>> loop.kind, loop.design(model, "rpfc", "translational") is loop.law
    ('pfc', True)
    """

    law: LoopDesign
    input_limits: None = None  # the law's own limits act; none are added

    def __repr__(self) -> str:
        return f"UserLoop(law={type(self.law).__name__})"

    @property
    def kind(self) -> str:
        """ "pfc" or "rpfc" for the gain-form designs (compiled engines), else "custom"."""
        if isinstance(self.law, RPFCDesign):
            return "rpfc"
        return "pfc" if isinstance(self.law, PFCDesign) else "custom"

    def design(
        self,
        model: DiscreteModel,
        kind: str,
        loop: str,
        weight: float | None = None,
        limited: bool = False,
    ) -> LoopDesign:
        """The user's law, once its model's sizes are checked against ``model``.

        Parameters
        ----------
        model : DiscreteModel
            The loop's linear model.
        kind : str
            Unused (the law is already designed).
        loop : str
            "translational" or "rotational" (for the message).
        weight : float or None, optional
            Unused.
        limited : bool, optional
            Unused (the law's own limits act).

        Returns
        -------
        LoopDesign
            :attr:`law`.
        """
        own = self.law.model
        if (own.n, own.m) != (model.n, model.m):
            raise ScenarioError(
                f"controller.{loop}: the law's model has {own.n} states and {own.m} inputs, "
                f"the {loop} loop {model.n} and {model.m}"
            )
        return self.law


def _onto(preset: Any) -> Any:
    """A loop table in a file overrides the loop's preset key by key; a user's
    :class:`~rpfc.LoopLaw` object is held as a :class:`UserLoop`."""

    def merge(value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        if isinstance(value, UserLoop):
            return value
        if isinstance(value, dict):
            return handler({**asdict(preset()), **value})
        if not isinstance(value, LoopSettings) and isinstance(value, LoopLaw):
            return UserLoop(value)
        return handler(value)

    return WrapValidator(merge)


if TYPE_CHECKING:
    TranslationalField = LoopSettings | UserLoop
    RotationalField = LoopSettings | UserLoop
else:
    TranslationalField = Annotated[LoopSettings, _onto(LoopSettings.paper_translational)]
    RotationalField = Annotated[LoopSettings, _onto(LoopSettings.paper_rotational)]


@declared("controller", ScenarioError)
class ControllerSpec:
    """Controller kind and the two loops' settings.

    Attributes
    ----------
    kind : str
        The controller of both loops (a loop's own ``kind`` wins).
    translational, rotational : LoopSettings or UserLoop
        Each loop's settings (default the paper's Tables 2 and 3), or a user's law.

    Examples
    --------
    The loops default to the paper's Tables 2 and 3:

    >>> c = ControllerSpec(kind="pfc")
    >>> c.translational.coincidence_points, c.rotational.time_constant
    ((80, 90, 150), 0.05)
    >>> ControllerSpec(kind="lqr")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: controller.kind must be one of 'pfc', 'rpfc', ..., got 'lqr'
    """

    kind: Annotated[str, OneOf(CONTROLLER_KINDS)] = key(
        "the controller of both loops (a loop's own kind wins)", default="rpfc"
    )
    translational: TranslationalField = field(default_factory=LoopSettings.paper_translational)
    rotational: RotationalField = field(default_factory=LoopSettings.paper_rotational)
