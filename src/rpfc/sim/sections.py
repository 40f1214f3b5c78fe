"""The ``[command]`` and ``[disturbance]`` declarations: one class per kind.

Each kind is a frozen pydantic dataclass holding exactly the keys it reads, its defaults
taken from the kind's component (:mod:`rpfc.sim.commands`, :mod:`rpfc.sim.disturbances`:
one set of defaults). A section is validated as the union of its kinds, tagged by
``kind`` (a table without ``kind`` is the default kind: ``paper``, ``none``); a key its
kind does not read is refused, naming the key and the kind, unless it is at its default
(the same flight as the key left out; a file written before the kinds had their own
classes still reads). ``CommandSpec(kind=..., ...)`` and ``DisturbanceSpec(...)`` build the
class of the kind named (and ``isinstance(x, CommandSpec)`` holds for every kind).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal, Union

from pydantic import Discriminator, Tag, ValidationError, ValidatorFunctionWrapHandler
from pydantic_core import PydanticCustomError

from rpfc.errors import ScenarioError
from rpfc.fields import Number, OneOf, Vec3, declared, key, replaced
from rpfc.sim.commands import (
    COMMAND_COMPONENTS,
    COMMAND_KEYS,
    AsPrintedCommand,
    Command,
    PaperCommand,
    StepCommand,
)
from rpfc.sim.disturbances import (
    DISTURBANCE_COMPONENTS,
    DISTURBANCE_KEYS,
    ConstantDisturbance,
    Disturbance,
    PeriodicDisturbance,
)
from rpfc.sim.kinds import COMMAND_KINDS, DISTURBANCE_KINDS, FRAMES
from rpfc.sim.user import UserCommand, UserDisturbance, table_or_object

__all__ = [
    "COMMAND_SPECS",
    "DISTURBANCE_SPECS",
    "KEY_DEFAULTS",
    "AsPrintedCommandSpec",
    "CommandField",
    "CommandSpec",
    "ConstantDisturbanceSpec",
    "DisturbanceField",
    "DisturbanceSpec",
    "HoverCommandSpec",
    "NoDisturbanceSpec",
    "PaperCommandSpec",
    "PeriodicDisturbanceSpec",
    "StepCommandSpec",
    "rebuilt",
]


class _Dispatch(type):
    """``Section(kind=..., ...)`` on the base class builds the class of that kind."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        specs: dict[str, Any] | None = cls.__dict__.get("_specs")
        if specs is None:  # a kind's own class
            return super().__call__(*args, **kwargs)
        where = cls.__dict__["_where"]
        if args:
            kwargs = {"kind": args[0], **kwargs} if "kind" not in kwargs else kwargs
            if len(args) > 1:  # the values after the kind, in that kind's order
                kind = kwargs["kind"]
                names = _own(specs[kind]) if kind in specs else ()
                if len(args) - 1 > len(names):
                    raise ScenarioError(
                        f"{where} kind {kind!r} takes at most {len(names)} values after the "
                        f"kind ({', '.join(names) or 'none'}), got {len(args) - 1}"
                    )
                kwargs.update(zip(names, args[1:], strict=False))
        try:
            kind, table = _sorted(kwargs, specs, where, lambda k, n, v: specs[k](**{n: v}))
        except ValueError as exc:
            raise ScenarioError(str(exc).replace("@", where)) from None
        return specs[kind](**table)


class _Section(metaclass=_Dispatch):
    """What every kind's class of a section has: ``kind``, ``keys``, ``build()``."""

    kind: str
    components: ClassVar[dict[str, Any]]
    reads: ClassVar[dict[str, tuple[str, ...]]]

    if TYPE_CHECKING:  # set on the base of a section, and by pydantic on each kind's class
        _specs: ClassVar[dict[str, Any]]
        _where: ClassVar[str]
        __pydantic_fields__: ClassVar[dict[str, Any]]
        __dataclass_fields__: ClassVar[dict[str, Any]]

        def __init__(self, *args: Any, **kwargs: Any) -> None: ...

    @property
    def keys(self) -> tuple[str, ...]:
        """The keys this kind reads (besides ``kind``)."""
        return self.reads[self.kind]

    def build(self) -> Any:
        """The component of this kind, built from the keys it reads.

        Returns
        -------
        object
            An instance of the kind's class in
            :data:`~rpfc.sim.commands.COMMAND_COMPONENTS` (or
            :data:`~rpfc.sim.disturbances.DISTURBANCE_COMPONENTS`).
        """
        component = self.components[self.kind]
        return component(**{k: getattr(self, k) for k in component.keys})


class CommandSpec(_Section):
    """Position command: the base of the four kinds' declarations.

    ``CommandSpec(kind=..., ...)`` builds the kind's class (default ``paper``).

    Parameters
    ----------
    *args, **kwargs
        ``kind`` (first), then the keys that kind reads (by name, or by position in the
        kind's order): :class:`PaperCommandSpec`, :class:`AsPrintedCommandSpec`,
        :class:`HoverCommandSpec`, :class:`StepCommandSpec`.

    Examples
    --------
    >>> import numpy as np
    >>> c = CommandSpec(kind="step", amplitude=(1.0, 0.0, -1.0), start=0.5)
    >>> type(c).__name__, type(c.build()).__name__, c.build()(np.array([0.0, 1.0])).tolist()
    ('StepCommandSpec', 'StepCommand', [[0.0, 0.0, 0.0], [1.0, 0.0, -1.0]])
    >>> CommandSpec(kind="circle")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: command.kind must be one of 'paper', 'as-printed', 'hover', ...
    >>> CommandSpec(kind="paper", start=5.0)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: command.start = 5.0 is not read by command kind 'paper' (it ...
    """

    components = COMMAND_COMPONENTS
    reads = COMMAND_KEYS

    def build(self) -> Command:
        """The command component of this kind (:data:`~rpfc.sim.commands.COMMAND_COMPONENTS`).

        Returns
        -------
        Command
            The component, built from the keys the kind reads.
        """
        return super().build()


class DisturbanceSpec(_Section):
    """Body-frame disturbance: the base of the three kinds' declarations.

    ``DisturbanceSpec(kind, ...)`` builds the kind's class (default ``none``).

    Parameters
    ----------
    *args, **kwargs
        ``kind`` (first), then the keys that kind reads (by name, or by position in the
        kind's order): :class:`NoDisturbanceSpec`, :class:`ConstantDisturbanceSpec`,
        :class:`PeriodicDisturbanceSpec`.

    Examples
    --------
    >>> import numpy as np
    >>> d = DisturbanceSpec("constant", force=(0.5, -0.5, 0.5), moment=(0.07, 0.07, -0.07))
    >>> d.scaled(force=2.0).force, d.scaled(force=2.0).moment
    ((1.0, -1.0, 1.0), (0.07, 0.07, -0.07))
    >>> f, m = d.build()(np.zeros(2))
    >>> f.shape, m[0].tolist()
    ((2, 3), [0.07, 0.07, -0.07])
    >>> DisturbanceSpec("constant", frame="earth")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: disturbance.frame must be one of 'body', 'inertial', got 'earth'
    """

    components = DISTURBANCE_COMPONENTS
    reads = DISTURBANCE_KEYS

    def build(self) -> Disturbance:
        """The disturbance component of this kind
        (:data:`~rpfc.sim.disturbances.DISTURBANCE_COMPONENTS`).

        Returns
        -------
        Disturbance
            The component, built from the keys the kind reads.
        """
        return super().build()

    def scaled(self, force: float = 1.0, moment: float = 1.0) -> DisturbanceSpec:
        """A copy with the force and moment amplitudes multiplied by factors.

        Parameters
        ----------
        force, moment : float, optional
            Dimensionless factors on the force and on the moment (default 1).

        Returns
        -------
        DisturbanceSpec
            The same kind, frame and frequency, the amplitudes scaled (``none``: itself).
        """
        if "force" not in self.keys:
            return self
        (fx, fy, fz), (mx, my, mz) = getattr(self, "force"), getattr(self, "moment")  # noqa: B009
        return replaced(
            self,
            force=(force * fx, force * fy, force * fz),
            moment=(moment * mx, moment * my, moment * mz),
        )


# ------------------------------------------------------------------- the command kinds

_AMPLITUDE = "(c_x, c_y, c_z)"
_W_C = "w_c"


@declared("command", ScenarioError)
class PaperCommandSpec(CommandSpec):
    """``[command] kind = "paper"``: eq. 90 fitted, ``[c_x sin(w t); c_y (1 - cos(w t)); -c_z]``."""

    kind: Literal["paper"] = key("the paper's command (eq. 90 fitted)", default="paper")
    amplitude: Vec3 = key(_AMPLITUDE, "m", default=PaperCommand.amplitude)
    angular_frequency: Number = key(
        _W_C, "rad/s", default=PaperCommand.angular_frequency, allow_inf_nan=False
    )


@declared("command", ScenarioError)
class AsPrintedCommandSpec(CommandSpec):
    """``[command] kind = "as-printed"``: eq. 90 as printed, ``[c_x sin; c_y cos; +c_z]``."""

    kind: Literal["as-printed"] = key("eq. 90 as printed", default="as-printed")
    amplitude: Vec3 = key(_AMPLITUDE, "m", default=AsPrintedCommand.amplitude)
    angular_frequency: Number = key(
        _W_C, "rad/s", default=AsPrintedCommand.angular_frequency, allow_inf_nan=False
    )


@declared("command", ScenarioError)
class HoverCommandSpec(CommandSpec):
    """``[command] kind = "hover"``: hold the start position (the origin)."""

    kind: Literal["hover"] = key("hold the start position (the origin)", default="hover")


@declared("command", ScenarioError)
class StepCommandSpec(CommandSpec):
    """``[command] kind = "step"``: a step to ``amplitude`` (NED) at ``t >= start``."""

    kind: Literal["step"] = key("a step to amplitude at start", default="step")
    amplitude: Vec3 = key("the target position (NED)", "m", default=StepCommand.amplitude)
    start: Number = key("step time", "s", default=StepCommand.start, allow_inf_nan=False)


# --------------------------------------------------------------- the disturbance kinds

_FORCE = "F_d amplitude (in the frame below)"
_MOMENT = "M_d amplitude, body frame"
_FRAME = "frame of the force: body (the paper) or inertial (e.g. a wind force)"


@declared("disturbance", ScenarioError)
class NoDisturbanceSpec(DisturbanceSpec):
    """``[disturbance] kind = "none"``: no disturbance (Condition 1)."""

    kind: Literal["none"] = key("no disturbance (Condition 1)", default="none")


@declared("disturbance", ScenarioError)
class ConstantDisturbanceSpec(DisturbanceSpec):
    """``[disturbance] kind = "constant"``: constant force and moment (Condition 2)."""

    kind: Literal["constant"] = key("constant force and moment (Condition 2)", default="constant")
    force: Vec3 = key(_FORCE, "N", default=ConstantDisturbance.force)
    moment: Vec3 = key(_MOMENT, "N m", default=ConstantDisturbance.moment)
    frame: Annotated[str, OneOf(FRAMES)] = key(_FRAME, default=ConstantDisturbance.frame)


@declared("disturbance", ScenarioError)
class PeriodicDisturbanceSpec(DisturbanceSpec):
    """``[disturbance] kind = "periodic"``: force ``cos(w t)``, moment ``sin(w t)``
    (Condition 3)."""

    kind: Literal["periodic"] = key(
        "force cos(w t), moment sin(w t) (Condition 3)", default="periodic"
    )
    force: Vec3 = key(_FORCE, "N", default=PeriodicDisturbance.force)
    moment: Vec3 = key(_MOMENT, "N m", default=PeriodicDisturbance.moment)
    angular_frequency: Number = key(
        "w_d", "rad/s", default=PeriodicDisturbance.angular_frequency, allow_inf_nan=False
    )
    frame: Annotated[str, OneOf(FRAMES)] = key(_FRAME, default=PeriodicDisturbance.frame)


#: The declaration of each ``[command] kind`` (COMMAND_KINDS order).
COMMAND_SPECS: dict[str, type[CommandSpec]] = {
    c.kind: c for c in (PaperCommandSpec, AsPrintedCommandSpec, HoverCommandSpec, StepCommandSpec)
}
#: The declaration of each ``[disturbance] kind`` (DISTURBANCE_KINDS order).
DISTURBANCE_SPECS: dict[str, type[DisturbanceSpec]] = {
    c.kind: c for c in (NoDisturbanceSpec, ConstantDisturbanceSpec, PeriodicDisturbanceSpec)
}


def _own(cls: Any) -> tuple[str, ...]:
    """The keys a kind's class declares, besides ``kind``."""
    return tuple(f for f in cls.__pydantic_fields__ if f != "kind")


def _default(cls: Any, name: str) -> Any:
    return cls.__pydantic_fields__[name].default


for _specs, _reads, _kinds in (
    (COMMAND_SPECS, COMMAND_KEYS, COMMAND_KINDS),
    (DISTURBANCE_SPECS, DISTURBANCE_KEYS, DISTURBANCE_KINDS),
):
    if tuple(_specs) != _kinds or any(_own(c) != _reads[k] for k, c in _specs.items()):
        raise ImportError(  # pragma: no cover - a declaration error
            "each kind's declaration must hold exactly the keys its component reads"
        )

#: Every key of each section and its default (the same for every kind that reads it:
#: the default of the kind's component).
KEY_DEFAULTS: dict[str, dict[str, Any]] = {
    where: {k: _default(c, k) for c in specs.values() for k in _own(c)}
    for where, specs in (("command", COMMAND_SPECS), ("disturbance", DISTURBANCE_SPECS))
}
for _where, _specs in (("command", COMMAND_SPECS), ("disturbance", DISTURBANCE_SPECS)):
    if any(_default(c, k) != KEY_DEFAULTS[_where][k] for c in _specs.values() for k in _own(c)):
        raise ImportError("a key must have one default in every kind")  # pragma: no cover
CommandSpec._specs = COMMAND_SPECS
CommandSpec._where = "command"
DisturbanceSpec._specs = DISTURBANCE_SPECS
DisturbanceSpec._where = "disturbance"


def _shown(value: Any) -> str:
    return str(list(value)) if isinstance(value, tuple) else repr(value)


def _same(value: Any, default: Any) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(value, list):
        value = tuple(value)
    try:
        return bool(value == default)
    except Exception:
        return False


def _sorted(
    table: dict[str, Any], specs: dict[str, Any], where: str, check: Callable[[str, str, Any], Any]
) -> tuple[str, dict[str, Any]]:
    """The kind of ``table`` (the default kind when left out) and the table without the
    keys of other kinds that are at their default; ValueError (``@`` for the section)
    for an unknown kind or another kind's key given other than its default, after
    ``check(kind, key, value)`` has validated the value by a kind that reads it (a wrong
    value is reported as such first)."""
    kinds = tuple(specs)
    kind = table.get("kind", kinds[0])
    if not isinstance(kind, str) or kind not in specs:
        raise ValueError(f"@.kind must be one of {', '.join(map(repr, kinds))}, got {kind!r}")
    own = specs[kind].__pydantic_fields__
    defaults = KEY_DEFAULTS[where]
    out: dict[str, Any] = {}
    for name, value in table.items():
        if name in own or name not in defaults:  # an unknown key: left to the validation
            out[name] = value
        elif not _same(value, defaults[name]):
            keys = _own(specs[kind])
            takers = [k for k, c in specs.items() if name in c.__pydantic_fields__]
            check(takers[0], name, value)
            raise ValueError(
                f"@.{name} = {_shown(value)} is not read by {where} kind {kind!r} (it reads "
                f"{', '.join(keys) or 'no other key'}); leave it out, or choose a kind that "
                f"reads it ({', '.join(takers)})"
            )
    return kind, out


def rebuilt(section: CommandSpec | DisturbanceSpec, changes: dict[str, Any]) -> Any:
    """``section`` with ``changes`` (key -> value) applied; a new ``kind`` rebuilds the
    section of that kind, keeping the keys of ``section`` that the new kind reads.

    Parameters
    ----------
    section : CommandSpec or DisturbanceSpec
        A section of some kind.
    changes : dict
        Key -> new value (``kind`` among them, to switch kind).

    Returns
    -------
    CommandSpec or DisturbanceSpec
        The validated section, of the kind ``changes`` names (else of ``section``'s).

    Raises
    ------
    ScenarioError
        Naming the key at fault (e.g. a key the kind does not read).

    Examples
    --------
    >>> rebuilt(CommandSpec(amplitude=(1.0, 0.0, -1.0)), {"kind": "step", "start": 2.0})
    StepCommandSpec(kind='step', amplitude=(1.0, 0.0, -1.0), start=2.0)
    """
    values = {k: getattr(section, k) for k in section.__pydantic_fields__}
    base = CommandSpec if isinstance(section, CommandSpec) else DisturbanceSpec
    kind = changes.get("kind", section.kind)
    specs: dict[str, Any] = base._specs
    if kind != section.kind and kind in specs:
        values = {k: v for k, v in values.items() if k in specs[kind].__pydantic_fields__}
    return base(**{**values, **changes})


def _prepared(specs: dict[str, Any], where: str) -> Any:
    def prepare(value: dict[str, Any], handler: ValidatorFunctionWrapHandler) -> Any:
        def check(kind: str, name: str, v: Any) -> None:
            handler({"kind": kind, name: v})

        try:
            kind, table = _sorted(value, specs, where, check)
        except ValidationError:  # the value is wrong for the kind that reads it
            raise
        except ValueError as exc:
            raise PydanticCustomError("kind_keys", str(exc)) from None
        return handler({**table, "kind": kind})

    return prepare


def _tag(value: Any) -> str:
    return str(value.get("kind", "?")) if isinstance(value, dict) else str(value.kind)


def _union(specs: dict[str, Any]) -> Any:
    return Union[tuple(Annotated[c, Tag(k)] for k, c in specs.items())]  # noqa: UP007


#: Union tags that appear in error locations (left out of the dotted key).
SECTION_TAGS = frozenset({*COMMAND_KINDS, *DISTURBANCE_KINDS})

if TYPE_CHECKING:
    CommandField = CommandSpec | UserCommand
    DisturbanceField = DisturbanceSpec | UserDisturbance
else:
    CommandField = Annotated[
        _union(COMMAND_SPECS),
        Discriminator(_tag),
        table_or_object(
            CommandSpec,
            UserCommand,
            COMMAND_COMPONENTS,
            "command",
            _prepared(COMMAND_SPECS, "command"),
        ),
    ]
    DisturbanceField = Annotated[
        _union(DISTURBANCE_SPECS),
        Discriminator(_tag),
        table_or_object(
            DisturbanceSpec,
            UserDisturbance,
            DISTURBANCE_COMPONENTS,
            "disturbance",
            _prepared(DISTURBANCE_SPECS, "disturbance"),
        ),
    ]
