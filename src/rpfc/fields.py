"""Building blocks of the file declarations: strict scalar types, sized vectors, kinds,
the ``key(...)`` field helper (default, meaning, units, range) and the translation of
pydantic's validation errors into one-line messages that name the dotted key.

The declarations use pydantic v2 dataclasses (see :mod:`rpfc.schema` for why).
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import types
import typing
from collections.abc import Callable
from typing import Annotated, Any, TypeVar

import pydantic
from pydantic import (
    AfterValidator,
    AllowInfNan,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    Tag,
    ValidationError,
)
from pydantic.json_schema import JsonDict
from pydantic_core import PydanticCustomError, core_schema

__all__ = [
    "CONFIG",
    "Finite",
    "Integer",
    "Matrix",
    "Matrix3x6",
    "Number",
    "OneOf",
    "PositiveVec3",
    "Text",
    "Vec3",
    "declared",
    "error_message",
    "key",
    "length_check",
    "plain_number",
    "replaced",
]

#: Unknown keys are refused; assignment is impossible (the dataclasses are frozen).
CONFIG = ConfigDict(extra="forbid", arbitrary_types_allowed=False)

#: A number: an int or a float (never a bool, never a string); ints become floats.
Number = Annotated[float, Strict()]
#: A finite number (not inf, not nan).
Finite = Annotated[float, Strict(), AllowInfNan(False)]
#: An integer (never a bool, never a float such as 1.0).
Integer = Annotated[int, Strict()]
#: A string.
Text = Annotated[str, Strict()]

T = TypeVar("T")


def plain_number(value: Any) -> float | None:
    """``value`` as a float if it is a real number (int, float or a numpy number), else
    None: a bool, a string or anything else is not a number (the API's rule, the same as
    :data:`Number` in the files).

    Examples
    --------
    >>> plain_number(2), plain_number(True), plain_number("0.2"), plain_number(0.5)
    (2.0, None, None, 0.5)
    """
    import numpy as np

    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        return None
    return float(value)


@dataclasses.dataclass(frozen=True)
class OneOf:
    """``Annotated[str, OneOf(("a", "b"))]``: one of the listed names (a JSON Schema enum)."""

    choices: tuple[str, ...]

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> core_schema.CoreSchema:
        return core_schema.literal_schema(list(self.choices))


def length_check(size: int, shape: str) -> Callable[[Any], Any]:
    def check(value: Any) -> Any:
        if not isinstance(value, (list, tuple)):
            raise PydanticCustomError(
                "not_a_list", "@ must be {shape}, got {got}", {"shape": shape, "got": repr(value)}
            )
        if len(value) != size:
            raise PydanticCustomError(
                "wrong_length",
                "@ must have {size} entries ({shape}), got {actual}",
                {"size": size, "shape": shape, "actual": len(value)},
            )
        return value

    return check


#: Three numbers (a vector: x, y, z or NED components).
Vec3 = Annotated[
    tuple[Finite, Finite, Finite],
    BeforeValidator(length_check(3, "a list of 3 numbers")),
]
#: Three positive numbers (the moments of inertia).
PositiveVec3 = Annotated[
    tuple[
        Annotated[Finite, Field(gt=0)],
        Annotated[Finite, Field(gt=0)],
        Annotated[Finite, Field(gt=0)],
    ],
    BeforeValidator(length_check(3, "a list of 3 positive numbers")),
]


def _matrix_check(rows: int, cols: int) -> Callable[[Any], Any]:
    def check(value: Any) -> Any:
        if (
            not isinstance(value, (list, tuple))
            or len(value) != rows
            or any(isinstance(r, (list, tuple)) and len(r) != cols for r in value)
        ):
            raise PydanticCustomError(
                "matrix_shape",
                "@ must be a {rows} x {cols} matrix (a list of {rows} rows of {cols} numbers)",
                {"rows": rows, "cols": cols},
            )
        return value

    return check


#: The 3 x 6 switching matrix S of a quadrotor loop, as a list of rows.
Matrix3x6 = Annotated[
    tuple[Annotated[tuple[Finite, ...], Field(min_length=6, max_length=6)], ...],
    Field(min_length=3, max_length=3),
    BeforeValidator(_matrix_check(3, 6)),
]


def _rectangular(value: Any) -> Any:
    if isinstance(value, list) and value and all(isinstance(r, list) for r in value):
        widths = {len(r) for r in value}
        if len(widths) > 1 or 0 in widths:
            raise PydanticCustomError(
                "matrix_rows",
                "@ must be a matrix: a list of rows of equal, non-zero length, got rows of "
                "{widths} entries",
                {"widths": ", ".join(str(len(r)) for r in value)},
            )
    return value


#: A matrix of any shape, as a list of rows of numbers (all rows of one length).
Matrix = Annotated[list[list[Finite]], Field(min_length=1), AfterValidator(_rectangular)]


def key(
    meaning: str = "",
    units: str = "",
    *,
    default: Any = dataclasses.MISSING,
    factory: Callable[[], Any] | None = None,
    **constraints: Any,
) -> Any:
    """A declared key: its default, one-line meaning, units and range constraints
    (``gt``, ``ge``, ``lt``, ``allow_inf_nan``, ...), as a pydantic ``Field``."""
    extra = typing.cast("JsonDict", {"units": units}) if units else None
    description = f"{meaning} ({units})" if units else meaning
    description = description[:1].upper() + description[1:]
    if factory is not None:
        return Field(
            default_factory=factory, description=description, json_schema_extra=extra, **constraints
        )
    if default is dataclasses.MISSING:
        return Field(description=description, json_schema_extra=extra, **constraints)
    return Field(default, description=description, json_schema_extra=extra, **constraints)


@typing.dataclass_transform(frozen_default=True, field_specifiers=(dataclasses.field, Field, key))
def declared(where: str, error: type[Exception]) -> Callable[[type[T]], type[T]]:
    """Make ``cls`` a frozen pydantic dataclass whose constructor raises ``error`` (naming
    ``where.<key>``) instead of pydantic's ValidationError: the Python API validates
    exactly as the file parser does."""

    def wrap(cls: type[T]) -> type[T]:
        pcls = pydantic.dataclasses.dataclass(frozen=True, config=CONFIG)(cls)
        init = pcls.__init__
        validate = pcls.__pydantic_validator__.validate_python
        names = tuple(f.name for f in dataclasses.fields(pcls) if f.init)

        @functools.wraps(init)
        def __init__(self: Any, *args: Any, **kwargs: Any) -> None:  # noqa: N807
            if args:  # by name, so that an error names the key, not the position
                if len(args) > len(names):
                    raise error(
                        f"{where or 'Scenario'} takes at most {len(names)} "
                        f"positional values, got {len(args)}"
                    )
                given = dict(zip(names, args, strict=False))
                twice = sorted(set(given) & set(kwargs))
                if twice:
                    raise error(f"{where}.{twice[0]} is given twice (by position and by name)")
                kwargs = {**given, **kwargs}
            try:  # from the values by name: half the cost of pydantic's own __init__
                made = validate(kwargs)
            except ValidationError as exc:
                raise error(error_message(exc, pcls, where)) from None
            self.__dict__.update(made.__dict__)  # frozen: the fields, set once here

        pcls.__init__ = __init__  # type: ignore[method-assign]
        _DECLARED[pcls] = (where, error, names)
        return typing.cast("type[T]", pcls)

    return wrap


#: Each declared class -> (where, its error, its field names), set by :func:`declared`.
_DECLARED: dict[type, tuple[str, type[Exception], tuple[str, ...]]] = {}


def replaced(obj: T, **changes: Any) -> T:
    """A :func:`declared` object with some fields changed, validated as its constructor
    validates (the same typed error, naming ``where.<key>``): what
    :func:`dataclasses.replace` makes, straight from the validator (a third of its cost:
    the campaigns make one per run).

    Parameters
    ----------
    obj : object
        An instance of a :func:`declared` class.
    **changes
        Field name -> new value.

    Returns
    -------
    object
        A new, validated instance of the same class.

    Raises
    ------
    Exception
        The class's declared error (e.g. ScenarioError), naming the key at fault.

    Examples
    --------
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> replaced(QuadrotorParams(), mass=0.6).mass
    0.6
    >>> replaced(QuadrotorParams(), mass=-1.0)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: vehicle.mass must be positive (kg), got -1.0
    """
    cls = type(obj)
    where, error, names = _DECLARED[cls]
    unknown = sorted(set(changes) - set(names))
    if unknown:
        raise error(f"{where}: unknown key {unknown[0]!r}")
    values = {name: getattr(obj, name) for name in names}
    values.update(changes)
    try:
        made: T = cls.__pydantic_validator__.validate_python(values)  # type: ignore[attr-defined]
    except ValidationError as exc:
        raise error(error_message(exc, cls, where)) from None
    return made


# ----------------------------------------------------------------------------- messages


def _dotted(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def _members(tp: Any) -> tuple[Any, ...]:
    """The members of a union annotation (``None`` left out), else ``(tp,)``."""
    if typing.get_origin(tp) is Annotated:
        return _members(typing.get_args(tp)[0])
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return tuple(a for a in typing.get_args(tp) if a is not type(None))
    return (tp,)


def _bare(tp: Any) -> Any:
    while typing.get_origin(tp) is Annotated:
        tp = typing.get_args(tp)[0]
    return tp


def _member_named(members: tuple[Any, ...], tag: str) -> Any:
    """The union member whose pydantic tag is ``tag`` (a Tag(...) or the class name)."""
    for member in members:
        meta = getattr(member, "__metadata__", ())
        if any(isinstance(m, Tag) and m.tag == tag for m in meta):
            return member
        if getattr(_bare(member), "__name__", None) == tag:
            return member
    classes = [m for m in members if _inner_class(m) is not None]
    return classes[0] if len(classes) == 1 else None


def _walk(root: Any, loc: tuple[Any, ...], tags: frozenset[str]) -> tuple[tuple[Any, ...], Any]:
    """``loc`` without pydantic's union-member steps (``float``, ``literal['baseline']``,
    a tag) and the declared class holding its last key (None when unknown)."""
    clean: list[Any] = []
    tp: Any = root
    parent: Any = None
    for part in loc:
        members = _members(tp) if tp is not None else ()
        if len(members) > 1 and isinstance(part, str):  # a union: this step names a member
            tp = _member_named(members, part)
            continue
        if isinstance(part, str) and part in tags:
            continue
        base = _bare(members[0]) if members else None
        fields = getattr(base, "__pydantic_fields__", None)
        origin = typing.get_origin(base)
        clean.append(part)
        if fields is not None:
            parent = base
            tp = fields[part].annotation if part in fields else None
        elif origin is dict:
            parent, tp = None, typing.get_args(base)[1]
        elif origin in (list, tuple) and isinstance(part, int):
            args = [a for a in typing.get_args(base) if a is not Ellipsis]
            parent = None
            tp = (
                args[part]
                if origin is tuple and len(args) > 1 and part < len(args)
                else (args[0] if args else None)
            )
        else:
            parent, tp = None, None
    return tuple(clean), parent


def _inner_class(tp: Any) -> Any:
    if isinstance(tp, type) and hasattr(tp, "__pydantic_fields__"):
        return tp
    for arg in typing.get_args(tp):
        found = _inner_class(arg)
        if found is not None:
            return found
    return None


def _allowed(expected: str) -> str:
    head, _, last = expected.rpartition(" or ")
    return f"{head}, {last}" if head else expected


_UNKNOWN = ("unexpected_keyword_argument", "extra_forbidden")
_MISSING = ("missing", "missing_argument", "missing_keyword_only_argument")


def _unknown_key(name: str, where: str, parent: Any, last: Any) -> str:
    if parent is None:
        return f"unknown key {name} in [{where}]"
    allowed = list(parent.__pydantic_fields__)
    close = difflib.get_close_matches(str(last), allowed, n=1, cutoff=0.75)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown key {name}; allowed keys in [{where}]: {', '.join(allowed)}{hint}"


def _one(err: Any, root: Any, prefix: str, tags: frozenset[str]) -> str:
    loc, cls = _walk(root, tuple(err["loc"]), tags)
    full = tuple(prefix.split(".")) + loc if prefix else loc
    name = _dotted(full)
    got = err.get("input")
    kind = err["type"]
    ctx = err.get("ctx", {})
    if kind in _UNKNOWN:
        return _unknown_key(name, _dotted(full[:-1]) or "top level", cls, full[-1])
    if kind in _MISSING:
        return f"[{_dotted(full[:-1]) or 'top level'}] is missing the key {full[-1]!r}"
    units, noun = "", "number"
    if cls is not None and loc and isinstance(loc[-1], str):
        info = cls.__pydantic_fields__.get(loc[-1])
        noun = "integer" if getattr(info, "annotation", None) is int else "number"
        extra = getattr(info, "json_schema_extra", None)
        if isinstance(extra, dict) and extra.get("units") not in (None, "", "1"):
            units = f" ({extra['units']})"
    messages = {
        "float_type": f"{name} must be a number{units}, got {got!r}",
        "int_type": f"{name} must be an integer, got {got!r}",
        "string_type": f"{name} must be a string, got {got!r}",
        "bool_type": f"{name} must be true or false, got {got!r}",
        "tuple_type": f"{name} must be a list, got {got!r}",
        "list_type": f"{name} must be a list, got {got!r}",
        "dict_type": f"[{name}] must be a table, got {got!r}",
        "dataclass_type": f"[{name}] must be a table, got {got!r}",
        "model_type": f"[{name}] must be a table, got {got!r}",
        "literal_error": f"{name} must be one of {_allowed(ctx.get('expected', ''))}, got {got!r}",
        "greater_than": (
            f"{name} must be positive{units}, got {got!r}"
            if ctx.get("gt") == 0
            else f"{name} must be > {ctx.get('gt')}{units}, got {got!r}"
        ),
        "greater_than_equal": (
            f"{name} must be a non-negative {noun}{units}, got {got!r}"
            if ctx.get("ge") == 0
            else f"{name} must be a positive integer, got {got!r}"
            if ctx.get("ge") == 1 and noun == "integer"
            else f"{name} must be >= {ctx.get('ge')}{units}, got {got!r}"
        ),
        "less_than": f"{name} must be below {ctx.get('lt')}{units}, got {got!r}",
        "less_than_equal": f"{name} must be <= {ctx.get('le')}{units}, got {got!r}",
        "finite_number": f"{name} must be a finite number{units}, got {got!r}",
        "too_short": f"{name} must have at least {ctx.get('min_length')} entries, got "
        f"{ctx.get('actual_length')}",
        "too_long": f"{name} must have at most {ctx.get('max_length')} entries, got "
        f"{ctx.get('actual_length')}",
    }
    if kind in messages:
        return messages[kind]
    msg = str(err["msg"]).removeprefix("Value error, ")
    if "@" in msg:
        return msg.replace("@", name)
    return f"{name}.{msg}" if name else msg


def _first(errors: list[Any]) -> Any:
    """The error to report: an unknown key before a missing one (a misspelt key is
    what leaves the right one missing), else pydantic's first."""
    if errors[0]["type"] in _MISSING:
        for err in errors:
            if err["type"] in _UNKNOWN:
                return err
    return errors[0]


def _alternatives(errors: list[Any], first: Any, root: Any, tags: frozenset[str]) -> str:
    """``" or 'baseline'"`` when the other members of a union at the same key are literals."""
    here = _walk(root, tuple(first["loc"]), tags)[0]
    if len(here) == len(first["loc"]):
        return ""
    names = [
        _allowed(str(e.get("ctx", {}).get("expected", "")))
        for e in errors
        if e is not first
        and e["type"] == "literal_error"
        and _walk(root, tuple(e["loc"]), tags)[0] == here
    ]
    return "".join(f" or {n}" for n in names if n)


def error_message(
    exc: ValidationError, root: Any, prefix: str = "", tags: frozenset[str] = frozenset()
) -> str:
    """One error of ``exc`` as one line naming the dotted key (``prefix`` + its location
    in ``root``, without pydantic's union-member steps such as ``.float``) and, where
    there are some, the allowed keys or values. An unknown key is reported before a
    missing one, with the closest allowed key (``did you mean``).

    Examples
    --------
    >>> from rpfc.schema.tune import Limit
    >>> try:
    ...     Limit.model_validate({"maxx": 0.25})
    ... except ValidationError as exc:
    ...     print(error_message(exc, Limit, "overshoot"))
    unknown key overshoot.maxx; allowed keys in [overshoot]: max, min; did you mean 'max'?
    """
    errors = exc.errors(include_url=False)
    first = _first(errors)
    message = _one(first, root, prefix, tags)
    extra = _alternatives(errors, first, root, tags)
    if extra and first["type"] in ("float_type", "int_type"):
        head, sep, tail = message.partition(", got ")
        message = f"{head}{extra}{sep}{tail}"
    return message
