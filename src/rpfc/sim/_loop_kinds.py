"""The ``[controller.<loop>]`` declarations: one class per controller kind.

Each kind is a frozen pydantic dataclass holding exactly the keys it reads
(:data:`LOOP_KEYS_BY_KIND` is derived from them), each key declared with one default for
every kind that reads it. A loop's kind is its own ``kind`` or, when that is empty, the
``[controller] kind``: :class:`~rpfc.sim.loops.ControllerSpec` validates each loop table
as the class of that kind, over the loop's preset (:data:`LOOP_PRESETS`, the paper's
Tables 2 and 3 and the baselines' settings for that loop). ``LoopSettings(kind=..., ...)``
builds the class of the kind named (``isinstance(x, LoopSettings)`` holds for every kind).

The baselines' classes are in :mod:`rpfc.sim._loop_baselines`; :mod:`rpfc.sim.loops` fills
the registry (:data:`LOOP_SPECS` and the tables derived from it) once every class is
declared, and is the public home of these names.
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
from rpfc.fields import Matrix3x6, Number, OneOf, declared, key, length_check
from rpfc.linear import DiscreteModel
from rpfc.sim.kinds import CONTROLLER_KINDS

__all__ = [
    "ALL_LOOP_KEYS",
    "LOOP_KEYS_BY_KIND",
    "LOOP_PRESETS",
    "LOOP_SPECS",
    "LoopKind",
    "LoopSettings",
    "PFCLoop",
    "RPFCLoop",
    "not_read",
    "preset",
    "preset_table",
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
    >>> import rpfc.sim.loops  # the public home: fills the registry of the kinds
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
        __dataclass_fields__: ClassVar[dict[str, Any]]
        __pydantic_fields__: ClassVar[dict[str, Any]]

        def __init__(self, *args: Any, **kwargs: Any) -> None: ...

    @property
    def keys(self) -> tuple[str, ...]:
        """The keys this kind reads (besides ``kind``)."""
        return LOOP_KEYS_BY_KIND[self.KIND]

    @classmethod
    def paper_translational(cls, kind: str | None = None) -> LoopSettings:
        """The translational loop's preset (Table 2, and the baselines' settings: |f_u,i|
        <= 0.5 M g of the scenario's vehicle, which keeps the thrust pointing up, and
        eps = 2 for ISMC).

        Parameters
        ----------
        kind : str or None, optional
            The controller kind; None: this class's kind (on the base, RPFC).

        Returns
        -------
        LoopSettings
            The preset, of the kind's class (its ``kind`` field empty).
        """
        return preset(kind or getattr(cls, "KIND", "rpfc"), "translational")

    @classmethod
    def paper_rotational(cls, kind: str | None = None) -> LoopSettings:
        """The rotational loop's preset (Table 3, and the baselines' settings: ISMC eps =
        100, so that eps dt exceeds the paper's matched moment disturbance |S B d| =
        0.875, and a boundary layer of twice eps dt).

        Parameters
        ----------
        kind : str or None, optional
            The controller kind; None: this class's kind (on the base, RPFC).

        Returns
        -------
        LoopSettings
            The preset, of the kind's class (its ``kind`` field empty).
        """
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
    return limits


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


# The registry, filled by :mod:`rpfc.sim.loops` once every kind's class is declared
# (the baselines' in :mod:`rpfc.sim._loop_baselines`).

#: The declaration of each controller kind's loop (CONTROLLER_KINDS order).
LOOP_SPECS: dict[str, type[LoopSettings]] = {}
#: The ``[controller.<loop>]`` keys each controller kind reads (besides ``kind``): the
#: fields of its class (reports show these keys only).
LOOP_KEYS_BY_KIND: dict[str, tuple[str, ...]] = {}
#: Each loop's preset, every key (the paper's Tables 2 and 3; the baselines' settings
#: of that loop); the other keys keep their declared default.
LOOP_PRESETS: dict[str, dict[str, Any]] = {}
#: Every loop key, of some kind.
ALL_LOOP_KEYS: list[str] = []


def preset_table(kind: str, loop: str) -> dict[str, Any]:
    """The keys of controller ``kind`` in ``loop``'s preset (key -> value)."""
    return {n: LOOP_PRESETS[loop][n] for n in LOOP_KEYS_BY_KIND[kind]}


def preset(kind: str, loop: str) -> LoopSettings:
    """``loop``'s preset as the class of controller ``kind`` (``kind`` field empty)."""
    return LOOP_SPECS[kind](**preset_table(kind, loop))
