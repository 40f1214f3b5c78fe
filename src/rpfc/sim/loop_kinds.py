"""The ``[controller.<loop>]`` declarations: one class per controller kind.

Each kind is a frozen pydantic dataclass holding exactly the keys it reads
(:data:`LOOP_KEYS_BY_KIND` is derived from them), each key declared with one default for
every kind that reads it. A loop's kind is its own ``kind`` or, when that is empty, the
``[controller] kind``: :class:`~rpfc.sim.loops.ControllerSpec` validates each loop table
as the class of that kind, over the loop's preset (:data:`LOOP_PRESETS`, the paper's
Tables 2 and 3 and the baselines' settings for that loop). ``LoopSettings(kind=..., ...)``
builds the class of the kind named (``isinstance(x, LoopSettings)`` holds for every kind).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Annotated, Any, ClassVar

import numpy as np
from pydantic import BeforeValidator

from rpfc.control import keys
from rpfc.control.keys import AntiWindup, SamplePoints, SigmaReference, TimeConstant
from rpfc.control.law import LoopDesign
from rpfc.control.pfc import design_pfc
from rpfc.control.rpfc import design_rpfc
from rpfc.errors import DesignError, ResourceBudgetError, ScenarioError
from rpfc.fields import Integer, Matrix3x6, Number, OneOf, declared, key, length_check
from rpfc.linear import DiscreteModel
from rpfc.sim.kinds import CONTROLLER_KINDS

__all__ = [
    "LOOP_KEYS_BY_KIND",
    "LOOP_PRESETS",
    "LOOP_SPECS",
    "ISMCBLLoop",
    "ISMCLoop",
    "LoopSettings",
    "MPCLoop",
    "PFCLoop",
    "PIDLoop",
    "RPFCLoop",
]

#: The paper's baselines bound each translational input to this fraction of the weight.
WEIGHT_FRACTION = 0.5

#: Three numbers, +-inf allowed (one bound per input channel).
Bounds3 = Annotated[
    tuple[Number, Number, Number],
    BeforeValidator(length_check(3, "a list of 3 numbers")),
]
InputLimits = tuple[Bounds3, Bounds3] | None


def _paper_s() -> tuple[tuple[float, ...], ...]:
    from rpfc.control.hypersurface import paper_switching_matrix

    return tuple(map(tuple, paper_switching_matrix().tolist()))


#: A loop's own kind: "" (the ``[controller] kind``) or a controller kind; a kind other
#: than its class's asks :class:`~rpfc.sim.loops.ControllerSpec` for that kind's loop
#: (``dataclasses.replace(loop, kind="pid")``, a campaign's ``controller.<loop>.kind``).
LoopKind = Annotated[str, OneOf(("", *CONTROLLER_KINDS))]


def _kind(kind: str) -> Any:
    return key(f"this loop's controller ({kind}); empty: the [controller] kind", default="")


# Each key's declaration, once (meaning, units, default, range): the classes call these.
def _cp() -> Any:
    return key(*keys.COINCIDENCE_POINTS)


def _t() -> Any:
    return key(*keys.TIME_CONSTANT)


def _s() -> Any:
    return key(*keys.SWITCHING_MATRIX, factory=_paper_s)


def _sigma_cp() -> Any:
    return key(*keys.SIGMA_COINCIDENCE_POINTS, default=(100, 110, 200))


def _sigma_t() -> Any:
    return key(*keys.SIGMA_TIME_CONSTANT, default=0.5)


def _input_limits() -> Any:
    return key(*keys.INPUT_LIMITS, default=None)


def _input_bound() -> Any:
    return key(
        "MPC and PID bound |u_i| <= input_bound (inf: none; translational loop: omitted "
        "means input_weight_fraction M g)",
        "N or N m",
        default=math.inf,
        ge=0,
    )


def _fraction() -> Any:
    return key(
        "the fraction of the weight M g that an omitted input_bound means",
        "1",
        default=WEIGHT_FRACTION,
        gt=0,
    )


def _gain() -> Any:
    return key("ISMC switching gain eps", "sigma units per s", default=20.0, ge=0)


def _rate() -> Any:
    return key("ISMC reaching rate q (0: 1 / sigma_time_constant)", "1/s", default=0.0, ge=0)


class _Dispatch(type):
    """``LoopSettings(..., kind=...)`` on the base class builds the class of that kind
    (no kind: an RPFC loop that follows the ``[controller] kind``)."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        if cls is not LoopSettings:  # a kind's own class
            return super().__call__(*args, **kwargs)
        kind = kwargs.get("kind") or "rpfc"
        if not isinstance(kind, str) or kind not in LOOP_SPECS:
            raise ScenarioError(
                f"loop.kind must be one of {', '.join(map(repr, ('', *LOOP_SPECS)))}, got {kind!r}"
            )
        for name in kwargs:
            if name in ALL_LOOP_KEYS and name not in LOOP_KEYS_BY_KIND[kind]:
                raise ScenarioError(not_read(f"loop.{name}", kwargs[name], kind))
        return LOOP_SPECS[kind](*args, **kwargs)


def not_read(dotted: str, value: Any, kind: str) -> str:
    """The message refusing ``dotted = value``, a key that controller ``kind`` does not read."""
    name = dotted.rsplit(".", 1)[-1]
    takers = [k for k, names in LOOP_KEYS_BY_KIND.items() if name in names]
    shown = str(list(value)) if isinstance(value, tuple) else repr(value)
    return (
        f"{dotted} = {shown} is not read by controller kind {kind!r} (it reads "
        f"{', '.join(LOOP_KEYS_BY_KIND[kind])}); leave it out, or choose a kind that reads "
        f"it ({', '.join(takers)})"
    )


class LoopSettings(metaclass=_Dispatch):
    """One loop's settings: the base of the six kinds' declarations.

    ``LoopSettings(..., kind=...)`` builds the class of the kind named
    (:class:`PFCLoop`, :class:`RPFCLoop`, :class:`MPCLoop`, :class:`PIDLoop`,
    :class:`ISMCLoop`, :class:`ISMCBLLoop`); without ``kind``, an :class:`RPFCLoop` that
    follows the ``[controller] kind`` (and takes that kind's class in a
    :class:`~rpfc.sim.loops.ControllerSpec`).

    Parameters
    ----------
    *args, **kwargs
        The keys of the kind (by name, or by position in the kind's order), and ``kind``.

    Examples
    --------
    >>> from rpfc.quadrotor.models import translational_model
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> loop = LoopSettings.paper_translational()
    >>> model = translational_model(QuadrotorParams(), 0.01)
    >>> d = loop.design(model, "rpfc", "translational")
    >>> type(loop).__name__, type(d).__name__, d.Ksigma.shape, d.pfc.coincidence_points
    ('RPFCLoop', 'RPFCDesign', (3, 3), (80, 90, 150))
    >>> pid = loop.as_kind("pid", "translational")
    >>> type(pid).__name__, pid.keys
    ('PIDLoop', ('coincidence_points', 'time_constant', 'input_bound', 'input_weight_fraction'))
    >>> PFCLoop((90, 80, 150), 0.2).design(model, "pfc", "translational")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: controller.translational: coincidence_points must be strictly ...
    >>> LoopSettings((80, 90, 150), -1.0)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: loop.time_constant must be positive (s), got -1.0
    >>> LoopSettings((80, 90, 150), 0.2, kind="pfc", sigma_time_constant=0.5)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: loop.sigma_time_constant = 0.5 is not read by controller kind ...
    """

    #: The controller kind this class declares (its ``kind`` field is "" or this).
    KIND: ClassVar[str]
    kind: str
    coincidence_points: tuple[int, ...]
    time_constant: float

    if TYPE_CHECKING:  # set by pydantic on each kind's class

        def __init__(self, *args: Any, **kwargs: Any) -> None: ...

    @property
    def keys(self) -> tuple[str, ...]:
        """The keys this kind reads (besides ``kind``)."""
        return LOOP_KEYS_BY_KIND[self.KIND]

    @classmethod
    def paper_translational(cls, kind: str | None = None) -> LoopSettings:
        """The translational loop's preset (Table 2, and the baselines' settings: |f_u,i|
        <= 0.5 M g of the scenario's vehicle, which keeps the thrust pointing up, and
        eps = 2 for ISMC), of ``kind`` (default this class's kind; on the base, RPFC)."""
        return preset(kind or getattr(cls, "KIND", "rpfc"), "translational")

    @classmethod
    def paper_rotational(cls, kind: str | None = None) -> LoopSettings:
        """The rotational loop's preset (Table 3, and the baselines' settings: ISMC eps =
        100, so that eps dt exceeds the paper's matched moment disturbance |S B d| =
        0.875, and a boundary layer of twice eps dt), of ``kind`` (as
        :meth:`paper_translational`)."""
        return preset(kind or getattr(cls, "KIND", "rpfc"), "rotational")

    def as_kind(self, kind: str, loop: str) -> LoopSettings:
        """These settings as the loop of controller ``kind``: the keys both kinds read
        kept, the others from the loop's preset (:data:`LOOP_PRESETS`).

        Parameters
        ----------
        kind : str
            A controller kind (:data:`~rpfc.sim.kinds.CONTROLLER_KINDS`).
        loop : str
            "translational" or "rotational" (whose preset fills the new kind's keys).

        Returns
        -------
        LoopSettings
            An instance of ``LOOP_SPECS[kind]`` (its ``kind`` field kept if empty).
        """
        if type(self) is LOOP_SPECS.get(kind):
            return self
        own = {n: getattr(self, n) for n in self.keys if n in LOOP_KEYS_BY_KIND.get(kind, ())}
        table = {**preset_table(kind, loop), **own}
        return LOOP_SPECS[kind](**table, kind=kind if self.kind else "")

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
            The scenario's controller kind; this loop's own ``kind`` wins. It must be the
            kind of this class (:meth:`as_kind` gives another kind's settings).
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
            The design fails, or ``kind`` is not this class's kind, naming
            ``controller.<loop>``.
        """
        if (self.kind or kind) != self.KIND:
            raise ScenarioError(
                f"controller.{loop}: {type(self).__name__} settings design a {self.KIND} "
                f"loop, not {self.kind or kind!r} (LoopSettings.as_kind converts them)"
            )
        try:
            return self._design(model, weight, limited)
        except DesignError as exc:
            raise ScenarioError(f"controller.{loop}: {exc}") from exc
        except ResourceBudgetError as exc:
            raise ResourceBudgetError(f"controller.{loop}.{exc}") from exc

    def _design(self, model: DiscreteModel, weight: float | None, limited: bool) -> LoopDesign:
        raise NotImplementedError  # pragma: no cover - each kind's class designs


def _bounds(
    limits: Any, limited: bool
) -> tuple[tuple[float, float, float], tuple[float, float, float]] | None:
    if limits is None and limited:
        return ((-math.inf,) * 3, (math.inf,) * 3)
    return limits  # type: ignore[no-any-return]


class _Baseline(LoopSettings):
    """The baselines: designed like the PFC of the same points and time constant."""

    #: No PFC/RPFC input limits (the baselines have their own bound).
    input_limits: ClassVar[None] = None

    def _like(self, model: DiscreteModel) -> Any:
        return design_pfc(model, self.coincidence_points, self.time_constant)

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
        >>> LoopSettings.paper_translational("pid").bound(0.5 * 9.80665) == 0.5 * 0.5 * 9.80665
        True
        """
        bound: float | None = getattr(self, "input_bound")  # noqa: B009 - MPC and PID
        if bound is None:
            if weight is None:
                raise ScenarioError(
                    "input_bound is omitted (a fraction of the weight M g): "
                    "design the loop with the vehicle's weight"
                )
            return float(getattr(self, "input_weight_fraction")) * weight  # noqa: B009
        return bound


@declared("loop", ScenarioError)
class PFCLoop(LoopSettings):
    """``kind = "pfc"``: the PFC of eqs. 12-24 (Tables 2-3 without the sigma keys)."""

    KIND: ClassVar[str] = "pfc"
    coincidence_points: SamplePoints = _cp()
    time_constant: TimeConstant = _t()
    input_limits: InputLimits = _input_limits()
    kind: LoopKind = _kind("pfc")

    def _design(self, model: DiscreteModel, weight: float | None, limited: bool) -> LoopDesign:
        return design_pfc(
            model,
            self.coincidence_points,
            self.time_constant,
            input_limits=_bounds(self.input_limits, limited),
        )


@declared("loop", ScenarioError)
class RPFCLoop(LoopSettings):
    """``kind = "rpfc"``: the RPFC of eqs. 25-60 (Tables 2-3)."""

    KIND: ClassVar[str] = "rpfc"
    coincidence_points: SamplePoints = _cp()
    time_constant: TimeConstant = _t()
    switching_matrix: Matrix3x6 = _s()
    sigma_coincidence_points: SamplePoints = _sigma_cp()
    sigma_time_constant: TimeConstant = _sigma_t()
    sigma_reference: SigmaReference = key(*keys.SIGMA_REFERENCE, default="zero")
    input_limits: InputLimits = _input_limits()
    anti_windup: AntiWindup = key(*keys.ANTI_WINDUP, default="none")
    kind: LoopKind = _kind("rpfc")

    def _design(self, model: DiscreteModel, weight: float | None, limited: bool) -> LoopDesign:
        return design_rpfc(
            model,
            self.coincidence_points,
            self.time_constant,
            np.asarray(self.switching_matrix, dtype=float),
            self.sigma_coincidence_points,
            self.sigma_time_constant,
            self.sigma_reference,
            input_limits=_bounds(self.input_limits, limited),
            anti_windup=self.anti_windup,
        )


@declared("loop", ScenarioError)
class MPCLoop(_Baseline):
    """``kind = "mpc"``: the MPC baseline (:mod:`rpfc.baselines.mpc`)."""

    KIND: ClassVar[str] = "mpc"
    coincidence_points: SamplePoints = _cp()
    time_constant: TimeConstant = _t()
    horizon: Integer = key("MPC horizon N", "steps", default=20, ge=1)
    input_weight: Number = key(
        "MPC R = input_weight I (0: tuned to the PFC speed)", default=0.0, ge=0, allow_inf_nan=False
    )
    input_bound: Number | None = _input_bound()
    input_weight_fraction: Number = _fraction()
    kind: LoopKind = _kind("mpc")

    def _design(self, model: DiscreteModel, weight: float | None, limited: bool) -> LoopDesign:
        from rpfc import baselines

        pfc = self._like(model)
        bound = self.bound(weight)
        return baselines.design_mpc(
            model,
            self.horizon,
            R=self.input_weight if self.input_weight > 0 else None,
            u_min=-bound,
            u_max=bound,
            like=pfc,
        )


@declared("loop", ScenarioError)
class PIDLoop(_Baseline):
    """``kind = "pid"``: the PID baseline (:mod:`rpfc.baselines.pid`)."""

    KIND: ClassVar[str] = "pid"
    coincidence_points: SamplePoints = _cp()
    time_constant: TimeConstant = _t()
    input_bound: Number | None = _input_bound()
    input_weight_fraction: Number = _fraction()
    kind: LoopKind = _kind("pid")

    def _design(self, model: DiscreteModel, weight: float | None, limited: bool) -> LoopDesign:
        from rpfc import baselines

        pfc = self._like(model)
        bound = self.bound(weight)
        return baselines.design_pid(model, like=pfc, u_min=-bound, u_max=bound)


class _Sliding(_Baseline):
    """The two ISMC baselines: the sliding surface S x of the PFC of the same points."""

    if TYPE_CHECKING:
        switching_matrix: tuple[tuple[float, ...], ...]
        sigma_time_constant: float
        reaching_rate: float
        switching_gain: float

    def _design(self, model: DiscreteModel, weight: float | None, limited: bool) -> LoopDesign:
        from rpfc import baselines

        rate = self.reaching_rate if self.reaching_rate > 0 else 1 / self.sigma_time_constant
        layer: float | None = getattr(self, "boundary_layer", None)  # ismc-bl only
        return baselines.design_ismc(
            self._like(model),
            np.asarray(self.switching_matrix, dtype=float),
            rate,
            self.switching_gain,
            layer,
        )


@declared("loop", ScenarioError)
class ISMCLoop(_Sliding):
    """``kind = "ismc"``: the integral sliding-mode baseline (:mod:`rpfc.baselines.ismc`)."""

    KIND: ClassVar[str] = "ismc"
    coincidence_points: SamplePoints = _cp()
    time_constant: TimeConstant = _t()
    switching_matrix: Matrix3x6 = _s()
    sigma_time_constant: TimeConstant = _sigma_t()
    reaching_rate: Number = _rate()
    switching_gain: Number = _gain()
    kind: LoopKind = _kind("ismc")


@declared("loop", ScenarioError)
class ISMCBLLoop(_Sliding):
    """``kind = "ismc-bl"``: the ISMC baseline with a boundary layer."""

    KIND: ClassVar[str] = "ismc-bl"
    coincidence_points: SamplePoints = _cp()
    time_constant: TimeConstant = _t()
    switching_matrix: Matrix3x6 = _s()
    sigma_time_constant: TimeConstant = _sigma_t()
    reaching_rate: Number = _rate()
    switching_gain: Number = _gain()
    boundary_layer: Number = key(
        "ISMC boundary layer phi (ismc-bl)", "sigma units", default=0.05, ge=0
    )
    kind: LoopKind = _kind("ismc-bl")


#: The declaration of each controller kind's loop (CONTROLLER_KINDS order).
LOOP_SPECS: dict[str, type[LoopSettings]] = {
    c.KIND: c for c in (PFCLoop, RPFCLoop, MPCLoop, PIDLoop, ISMCLoop, ISMCBLLoop)
}


def _own(cls: Any) -> tuple[str, ...]:
    return tuple(f for f in cls.__pydantic_fields__ if f != "kind")


#: The ``[controller.<loop>]`` keys each controller kind reads (besides ``kind``): the
#: fields of its class (reports show these keys only).
LOOP_KEYS_BY_KIND: dict[str, tuple[str, ...]] = {k: _own(c) for k, c in LOOP_SPECS.items()}
#: Every loop key, of some kind.
ALL_LOOP_KEYS: tuple[str, ...] = tuple(
    dict.fromkeys(k for v in LOOP_KEYS_BY_KIND.values() for k in v)
)


def _default(cls: Any, name: str) -> Any:
    info = cls.__pydantic_fields__[name]
    return info.default_factory() if info.default_factory is not None else info.default


if tuple(LOOP_SPECS) != CONTROLLER_KINDS:  # pragma: no cover - a declaration error
    raise ImportError("LOOP_SPECS must list every controller kind, in CONTROLLER_KINDS order")
_DEFAULTS = {n: _default(c, n) for c in LOOP_SPECS.values() for n in _own(c)}
if any(_default(c, n) != _DEFAULTS[n] for c in LOOP_SPECS.values() for n in _own(c)):
    raise ImportError("a loop key must have one default in every kind")  # pragma: no cover

#: Each loop's preset, every key (the paper's Tables 2 and 3; the baselines' settings
#: of that loop); the other keys keep their declared default.
LOOP_PRESETS: dict[str, dict[str, Any]] = {
    "translational": {
        **_DEFAULTS,
        "coincidence_points": (80, 90, 150),
        "time_constant": 0.2,
        "sigma_coincidence_points": (100, 110, 200),
        "sigma_time_constant": 0.5,
        "input_bound": None,
        "switching_gain": 2.0,
    },
    "rotational": {
        **_DEFAULTS,
        "coincidence_points": (15, 20, 100),
        "time_constant": 0.05,
        "sigma_coincidence_points": (15, 20, 100),
        "sigma_time_constant": 0.2,
        "switching_gain": 100.0,
        "boundary_layer": 2.0,
    },
}


def preset_table(kind: str, loop: str) -> dict[str, Any]:
    """The keys of controller ``kind`` in ``loop``'s preset (key -> value)."""
    return {n: LOOP_PRESETS[loop][n] for n in LOOP_KEYS_BY_KIND[kind]}


def preset(kind: str, loop: str) -> LoopSettings:
    """``loop``'s preset as the class of controller ``kind`` (``kind`` field empty)."""
    return LOOP_SPECS[kind](**preset_table(kind, loop))
