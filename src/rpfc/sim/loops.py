"""Declarations of the controller sections: ``[controller]`` and its two loops'
``[controller.translational]`` / ``[controller.rotational]`` (Tables 2-3).

Each loop is declared per controller kind (:data:`LOOP_SPECS`: :class:`PFCLoop`,
:class:`RPFCLoop`, :class:`MPCLoop`, :class:`PIDLoop`, :class:`ISMCLoop`,
:class:`ISMCBLLoop`, on the base :class:`LoopSettings`): a loop table is
validated as the class of its kind (the loop's own ``kind``, else the ``[controller]
kind``) over the loop's preset, and a key that kind does not read is refused, naming the
key and the kind, unless it is at the preset's value (the same flight as the key left
out: a file written when every loop held every key still reads). A loop object of another
kind (``dataclasses.replace(controller, kind=...)``, a campaign's ``controller.kind``)
becomes the new kind's loop, keeping the keys both kinds read
(``LoopSettings.as_kind``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Union

from pydantic import (
    Discriminator,
    Field,
    Tag,
    ValidationInfo,
    ValidatorFunctionWrapHandler,
    WrapValidator,
)
from pydantic_core import PydanticCustomError

from rpfc.control.law import LoopDesign, LoopLaw
from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign
from rpfc.errors import ScenarioError
from rpfc.fields import OneOf, declared, key
from rpfc.linear import DiscreteModel
from rpfc.sim._loop_baselines import ISMCBLLoop, ISMCLoop, MPCLoop, PIDLoop
from rpfc.sim._loop_kinds import (
    ALL_LOOP_KEYS,
    LOOP_KEYS_BY_KIND,
    LOOP_PRESETS,
    LOOP_SPECS,
    WEIGHT_FRACTION,
    LoopSettings,
    PFCLoop,
    RPFCLoop,
    not_read,
    preset_table,
)
from rpfc.sim.kinds import CONTROLLER_KINDS

__all__ = [
    "ALL_LOOP_KEYS",
    "LOOP_KEYS_BY_KIND",
    "LOOP_PRESETS",
    "LOOP_SPECS",
    "WEIGHT_FRACTION",
    "ControllerSpec",
    "ISMCBLLoop",
    "ISMCLoop",
    "LoopSettings",
    "MPCLoop",
    "PFCLoop",
    "PIDLoop",
    "RPFCLoop",
    "UserLoop",
]


# ------------------------------------------------------------------- the registry

LOOP_SPECS.update({c.KIND: c for c in (PFCLoop, RPFCLoop, MPCLoop, PIDLoop, ISMCLoop, ISMCBLLoop)})


def _own(cls: Any) -> tuple[str, ...]:
    return tuple(f for f in cls.__pydantic_fields__ if f != "kind")


def _default(cls: Any, name: str) -> Any:
    info = cls.__pydantic_fields__[name]
    return info.default_factory() if info.default_factory is not None else info.default


LOOP_KEYS_BY_KIND.update({k: _own(c) for k, c in LOOP_SPECS.items()})
ALL_LOOP_KEYS.extend(dict.fromkeys(k for v in LOOP_KEYS_BY_KIND.values() for k in v))
if tuple(LOOP_SPECS) != CONTROLLER_KINDS:  # pragma: no cover - a declaration error
    raise ImportError("LOOP_SPECS must list every controller kind, in CONTROLLER_KINDS order")
_DEFAULTS = {n: _default(c, n) for c in LOOP_SPECS.values() for n in _own(c)}
if any(_default(c, n) != _DEFAULTS[n] for c in LOOP_SPECS.values() for n in _own(c)):
    raise ImportError("a loop key must have one default in every kind")  # pragma: no cover
LOOP_PRESETS.update(
    {
        "translational": {  # Table 2; |f_u,i| <= 0.5 M g, ISMC eps = 2
            **_DEFAULTS,
            "coincidence_points": (80, 90, 150),
            "time_constant": 0.2,
            "sigma_coincidence_points": (100, 110, 200),
            "sigma_time_constant": 0.5,
            "input_bound": None,
            "switching_gain": 2.0,
        },
        "rotational": {  # Table 3; ISMC eps = 100 > |S B d| / dt, a layer of 2 eps dt
            **_DEFAULTS,
            "coincidence_points": (15, 20, 100),
            "time_constant": 0.05,
            "sigma_coincidence_points": (15, 20, 100),
            "sigma_time_constant": 0.2,
            "switching_gain": 100.0,
            "boundary_layer": 2.0,
        },
    }
)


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


def _tupled(value: Any) -> Any:
    return tuple(map(_tupled, value)) if isinstance(value, (list, tuple)) else value


def _same(value: Any, preset: Any) -> bool:
    """``value`` (a file's, lists for tuples) is the preset's value (never a bool)."""
    if isinstance(value, bool):
        return False
    try:
        return bool(_tupled(value) == preset)
    except Exception:  # an odd object: not the preset
        return False


def _read(
    table: dict[str, Any], kind: str, loop: str, handler: ValidatorFunctionWrapHandler
) -> dict[str, Any]:
    """``table`` without the keys ``kind`` does not read that are at the loop's preset;
    another kind's key at another value is refused naming the key and the kind (after
    its value has been validated by a kind that reads it: a wrong value is reported as
    such first). Unknown keys are left to the validation."""
    out: dict[str, Any] = {}
    for name, value in table.items():
        if name in LOOP_KEYS_BY_KIND[kind] or name not in ALL_LOOP_KEYS:
            out[name] = value
        elif not _same(value, LOOP_PRESETS[loop][name]):
            taker = next(k for k, names in LOOP_KEYS_BY_KIND.items() if name in names)
            handler({**preset_table(taker, loop), name: value, "kind": taker})
            raise PydanticCustomError(
                "kind_keys", "{message}", {"message": not_read(f"@.{name}", value, kind)}
            )
    return out


def _loop_field(loop: str) -> Any:
    """The validation of ``[controller.<loop>]``: the class of the loop's kind over the
    loop's preset; a user's :class:`~rpfc.LoopLaw` object is held as a :class:`UserLoop`."""

    def choose(value: Any, handler: ValidatorFunctionWrapHandler, info: ValidationInfo) -> Any:
        if isinstance(value, UserLoop):
            return value
        if not isinstance(value, LoopSettings) and isinstance(value, LoopLaw):
            return UserLoop(value)
        controller = info.data.get("kind", "rpfc")  # absent if wrong: reported already
        if isinstance(value, LoopSettings):
            kind = value.kind or controller
            if type(value) is LOOP_SPECS.get(kind):
                return value
            own = value.kind  # another kind's settings: the keys both kinds read kept
            table = {n: getattr(value, n) for n in value.keys if n in LOOP_KEYS_BY_KIND[kind]}
        elif isinstance(value, dict):
            own = value.get("kind", "")
            kind = own or controller if isinstance(own, str) else own
            if not isinstance(kind, str) or kind not in LOOP_SPECS:
                kinds = ", ".join(map(repr, ("", *LOOP_SPECS)))
                raise PydanticCustomError(
                    "loop_kind",
                    "{message}",
                    {"message": f"@.kind must be one of {kinds}, got {kind!r}"},
                )
            table = _read(value, kind, loop, handler)
        else:
            raise PydanticCustomError(
                "not_a_table", "{message}", {"message": f"[@] must be a table, got {value!r}"}
            )
        out = handler({**preset_table(kind, loop), **table, "kind": kind})
        if not own:  # the loop follows the [controller] kind (validated with it as its tag)
            object.__setattr__(out, "kind", "")
        return out

    return WrapValidator(choose)


def _tag(value: Any) -> str:
    return str(value.get("kind", "?")) if isinstance(value, dict) else str(value.kind)


if TYPE_CHECKING:
    TranslationalField = LoopSettings | UserLoop
    RotationalField = LoopSettings | UserLoop
else:
    _UNION = Union[tuple(Annotated[c, Tag(k)] for k, c in LOOP_SPECS.items())]  # noqa: UP007
    TranslationalField = Annotated[_UNION, Discriminator(_tag), _loop_field("translational")]
    RotationalField = Annotated[_UNION, Discriminator(_tag), _loop_field("rotational")]


@declared("controller", ScenarioError)
class ControllerSpec:
    """Controller kind and the two loops' settings.

    Attributes
    ----------
    kind : str
        The controller of both loops (a loop's own ``kind`` wins).
    translational, rotational : LoopSettings or UserLoop
        Each loop's settings, of its kind's class (default the loop's preset: the paper's
        Tables 2 and 3, the baselines' settings), or a user's law.

    Examples
    --------
    The loops default to the paper's Tables 2 and 3, in the class of the kind:

    >>> c = ControllerSpec(kind="pfc")
    >>> c.translational.coincidence_points, c.rotational.time_constant
    ((80, 90, 150), 0.05)
    >>> type(c.translational).__name__, c.translational.keys
    ('PFCLoop', ('coincidence_points', 'time_constant', 'input_limits'))
    >>> type(ControllerSpec(kind="pfc", rotational={"kind": "ismc"}).rotational).__name__
    'ISMCLoop'
    >>> ControllerSpec(kind="pfc", translational={"sigma_time_constant": 0.7})
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: controller.translational.sigma_time_constant = 0.7 is not read ...
    >>> ControllerSpec(kind="lqr")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: controller.kind must be one of 'pfc', 'rpfc', ..., got 'lqr'
    """

    kind: Annotated[str, OneOf(CONTROLLER_KINDS)] = key(
        "the controller of both loops (a loop's own kind wins)", default="rpfc"
    )
    translational: TranslationalField = Field(default_factory=dict, validate_default=True)
    rotational: RotationalField = Field(default_factory=dict, validate_default=True)
