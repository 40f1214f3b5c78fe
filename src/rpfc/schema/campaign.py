"""The campaign file declaration: a base scenario, the grid and the random draws.

The parameter names (the keys of ``[grid]`` and ``[random]``) are the scenario's dotted
keys, taken from its declaration, plus the special keys of :data:`SPECIAL_KEYS`.
"""

from __future__ import annotations

import difflib
import functools
import math
from typing import Annotated, Any

import pydantic
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, Strict
from pydantic_core import PydanticCustomError

from rpfc.errors import CampaignError
from rpfc.fields import Finite, Integer, Text, _bare, _members, error_message, key, length_check
from rpfc.sim.specs import Scenario

__all__ = [
    "DISTRIBUTIONS",
    "SPECIAL_KEYS",
    "CampaignFile",
    "Distribution",
    "parameter_keys",
    "validate_campaign",
]

#: Campaign-only parameters: the paper condition's disturbance, and factors on it.
SPECIAL_KEYS = (
    "condition",
    "disturbance.scale",
    "disturbance.force_scale",
    "disturbance.moment_scale",
)
#: The distributions of a ``[random]`` parameter.
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "choice")


@functools.cache
def parameter_keys() -> tuple[str, ...]:
    """Every dotted scenario key a campaign may vary, and the special keys.

    Examples
    --------
    >>> keys = parameter_keys()
    >>> "controller.translational.time_constant" in keys, "vehicle.inertia" in keys
    (True, True)
    """

    def walk(cls: Any, prefix: str) -> list[str]:
        out: list[str] = []
        for name, info in cls.__pydantic_fields__.items():
            subs = [_bare(m) for m in _members(info.annotation)]  # a section tagged by kind: each
            if all(isinstance(s, type) and hasattr(s, "__pydantic_fields__") for s in subs):
                for sub in subs:
                    out += walk(sub, f"{prefix}{name}.")
            else:
                out.append(prefix + name)
        return out

    keys = [k for k in walk(Scenario, "") if k not in ("name", "description")]
    return tuple(dict.fromkeys([*keys, *SPECIAL_KEYS]))


def _known(names: Any) -> Any:
    known = parameter_keys()
    for name in names:
        if name not in known:
            close = difflib.get_close_matches(name, known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(
                f"@: unknown key {name}{hint}; the parameters are the "
                "scenario's dotted keys (docs/files.md) and "
                f"{', '.join(SPECIAL_KEYS)}"
            )
    return names


Pair = Annotated[
    tuple[Finite, Finite],
    BeforeValidator(length_check(2, "a list of 2 numbers")),
    Field(description="[lo, hi] or [mean, std]"),
]


class Distribution(BaseModel):
    """One distribution: exactly one of uniform, loguniform, normal, choice."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, json_schema_extra={"minProperties": 1, "maxProperties": 1}
    )

    uniform: Pair | None = key("uniform on [lo, hi]", default=None)
    loguniform: Pair | None = key("log-uniform on [lo, hi] (0 < lo)", default=None)
    normal: Pair | None = key("normal with [mean, std]", default=None)
    choice: Annotated[list[Any], Field(min_length=1)] | None = key(
        "one of the listed values, equally likely", default=None
    )

    @pydantic.model_validator(mode="before")
    @classmethod
    def _exactly_one(cls, data: Any) -> Any:
        if not isinstance(data, dict) or len(data) != 1 or next(iter(data)) not in DISTRIBUTIONS:
            choices = ", ".join(d + " = [...]" for d in DISTRIBUTIONS)
            raise PydanticCustomError(
                "distribution", "@ must be one of {" + choices + "}, got {got}", {"got": repr(data)}
            )
        return data

    @pydantic.model_validator(mode="after")
    def _parameters(self) -> Any:
        name, args = self.pick()
        if name == "choice":
            return self
        lo, hi = args
        if name == "normal":
            problem = "" if hi >= 0 else f"the standard deviation must be >= 0, got {hi!r}"
        elif name == "loguniform" and not lo > 0:
            problem = f"the low bound must be positive (a logarithm), got {lo!r}"
        elif lo > hi:
            problem = f"needs lo <= hi, got [{lo!r}, {hi!r}]"
        elif not math.isfinite(hi - lo):
            problem = f"the range [{lo!r}, {hi!r}] is too wide (hi - lo overflows)"
        else:
            problem = ""
        if problem:
            raise PydanticCustomError(
                "distribution_parameters", "@.{name}: {problem}", {"name": name, "problem": problem}
            )
        return self

    def pick(self) -> tuple[str, Any]:
        """(name, parameters) of the distribution."""
        (name,) = self.model_fields_set
        return name, getattr(self, name)


class RandomTable(BaseModel):
    """``[random]``: draws, pairing, and one distribution per varied parameter."""

    model_config = ConfigDict(
        extra="allow", frozen=True, json_schema_extra={"propertyNames": {"enum": []}}
    )
    __pydantic_extra__: dict[str, Distribution] = Field(init=False)

    draws: Integer = key("random draws per grid point", default=1, ge=1)
    paired: Annotated[bool, Strict()] = key(
        "true: draw j is the same at every grid point (a paired comparison)", default=False
    )

    @pydantic.model_validator(mode="after")
    def _known_parameters(self) -> Any:
        _known(self.__pydantic_extra__ or {})
        return self


class CampaignFile(BaseModel):
    """A campaign file."""

    model_config = ConfigDict(extra="forbid", frozen=True, title="Campaign")

    base: Text = key(
        meaning="the scenario every run starts from: a paper preset name "
        "(paper-rpfc-condition2[-variant]) or a scenario file (relative path)"
    )
    name: Text | None = key("the campaign's name (the file's stem when omitted)", default=None)
    description: Text = key("one line on what the campaign studies", default="")
    seed: Integer = key("root entropy of numpy.random.SeedSequence", default=0, ge=0)
    grid: Annotated[
        dict[str, Annotated[list[Any], Field(min_length=1)]], AfterValidator(_known)
    ] = key(factory=dict, meaning="full factorial: parameter = [values]")
    random: RandomTable = key(factory=RandomTable, meaning="random draws per grid point")


def validate_campaign(data: Any) -> CampaignFile:
    """Validate a parsed campaign file against its declaration.

    Raises
    ------
    CampaignError
        Naming the dotted key at fault (``campaign seed must be >= 0, got -1``).

    Examples
    --------
    >>> validate_campaign({"base": "paper-pfc-condition1", "grid": {"vehicle.mas": [1.0]}})
    Traceback (most recent call last):
    ...
    rpfc.errors.CampaignError: campaign file: grid: unknown key vehicle.mas (did you mean ...
    """
    if not isinstance(data, dict):
        raise CampaignError(f"a campaign must be a table, got {type(data).__name__}")
    try:
        return CampaignFile.model_validate(data)
    except pydantic.ValidationError as exc:
        raise CampaignError("campaign file: " + error_message(exc, CampaignFile)) from None
