"""A campaign run's parameters applied to the base scenario, validated as a scenario
file's sections are.

Each run's dotted keys change only the sections they name: those sections are validated
by their declarations (a bad drawn value fails that run only, naming its key), the
others are the base's, already validated, and are shared, not validated again.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import pydantic

from rpfc.errors import CampaignError, ScenarioError
from rpfc.fields import error_message
from rpfc.schema.campaign import SPECIAL_KEYS
from rpfc.sim.scenario import Scenario, paper_scenario
from rpfc.sim.sections import CommandSpec, DisturbanceSpec, rebuilt

__all__ = ["apply_parameters"]


@functools.cache
def _field_names(cls: Any) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def _nest(params: dict[str, Any]) -> dict[str, Any]:
    """``{"a.b": 1, "a.c": 2}`` -> ``{"a": {"b": 1, "c": 2}}`` (special keys left out)."""
    tree: dict[str, Any] = {}
    for dotted, value in params.items():
        if dotted in SPECIAL_KEYS:
            continue
        *parents, last = dotted.split(".")
        node = tree
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise CampaignError(f"campaign parameter {dotted!r}: {part} is not a table")
        node[last] = value
    return tree


#: The sections the scenario's own check (its budgets) reads: a run that changes one of
#: them, or a top-level key, validates the whole scenario again.
_CHECKED_WITH_SCENARIO = frozenset({"simulation", "actuators", "wind"})
#: False: every run validates the whole scenario and every section it changes, nothing
#: remembered (the reference the tests compare with).
_FAST = [True]


def _clone(scenario: Scenario) -> Scenario:
    """A shallow copy (what :func:`copy.copy` makes, without its generic machinery)."""
    new: Scenario = object.__new__(Scenario)
    new.__dict__.update(scenario.__dict__)
    return new


def _sections_only(scenario: Scenario, changes: dict[str, Any]) -> bool:
    """True if ``changes`` only changes keys inside sections that the scenario's own
    check does not read: each changed section is validated by its declaration, and the
    validation of the scenario around them would keep every section as it is."""
    return all(
        isinstance(value, dict)
        and name not in _CHECKED_WITH_SCENARIO
        and dataclasses.is_dataclass(getattr(scenario, name, None))
        for name, value in changes.items()
    )


#: Sections already made from (a section, its changes): the runs of a grid point share
#: their grid values' sections (a drawn value is new each run and simply not found).
_MADE: dict[tuple[int, str], tuple[Any, Any]] = {}


def _with(obj: Any, changes: dict[str, Any], where: str) -> Any:
    """``obj`` (a declared section) with ``changes`` applied, validated by its declaration
    (a section made from the same object with the same changes before is reused: the
    sections are immutable)."""
    if type(obj) is Scenario or not _FAST[0]:
        return _make(obj, changes, where)
    key = (id(obj), repr(changes))  # repr: -0.0 and 0.0 are equal, yet differ
    hit = _MADE.get(key)
    if hit is not None and hit[0] is obj:
        return hit[1]
    made = _make(obj, changes, where)
    if len(_MADE) >= 4096:
        _MADE.clear()
    _MADE[key] = (obj, made)  # holds obj: its id is not reused meanwhile
    return made


def _make(obj: Any, changes: dict[str, Any], where: str) -> Any:
    if isinstance(obj, (CommandSpec, DisturbanceSpec)):  # tagged by kind: a new kind rebuilds
        try:
            return rebuilt(obj, changes)
        except ScenarioError as exc:
            raise CampaignError(str(exc)) from None
    cls: Any = type(obj)
    if cls is Scenario and _FAST[0] and _sections_only(obj, changes):
        new = _clone(obj)  # the other sections shared, as the validation would keep them
        for name, value in changes.items():
            object.__setattr__(new, name, _with(getattr(obj, name), value, f"{where}{name}."))
        return new
    values = {name: getattr(obj, name) for name in _field_names(cls)}
    for name, value in changes.items():
        current = values.get(name)
        if isinstance(value, dict) and dataclasses.is_dataclass(current):
            value = _with(current, value, f"{where}{name}.")
        values[name] = value  # an unknown name is refused by the validation below
    try:
        return cls.__pydantic_validator__.validate_python(values)
    except pydantic.ValidationError as exc:
        raise CampaignError(error_message(exc, cls, where.rstrip("."))) from None


@functools.lru_cache(maxsize=8)
def _condition_disturbance(condition: int) -> dict[str, Any]:
    """The disturbance table of the paper's condition (Table 4, fitted reading)."""
    return dataclasses.asdict(paper_scenario("rpfc", condition).disturbance)


def apply_parameters(base: Scenario, params: dict[str, Any]) -> Scenario:
    """The scenario ``base`` with the campaign parameters applied, each section validated
    by its declaration (the same validation as a scenario file).

    ``condition`` sets the paper condition's disturbance (for the run's controller kind)
    before the other keys apply; ``disturbance.scale`` (and ``force_scale``,
    ``moment_scale``) multiply the disturbance afterwards.

    Parameters
    ----------
    base : Scenario
        The scenario every run starts from.
    params : dict
        Dotted scenario key (or a campaign key of :data:`SPECIAL_KEYS`) -> value.

    Returns
    -------
    Scenario
        The validated scenario of the run.

    Raises
    ------
    CampaignError
        Naming the key at fault.

    Examples
    --------
    >>> s = apply_parameters(paper_scenario("rpfc", 1), {"condition": 2, "disturbance.scale": 2.0})
    >>> s.disturbance.force, s.condition
    ((1.0, -1.0, 1.0), 2)
    >>> apply_parameters(s, {"mismatch.mass": True})
    Traceback (most recent call last):
    ...
    rpfc.errors.CampaignError: mismatch.mass must be a number, got True
    """
    changes = _nest(params)
    if "condition" in params:
        cond = params["condition"]
        if isinstance(cond, bool) or not isinstance(cond, int):
            raise CampaignError(f"condition must be 1, 2 or 3, got {cond!r}")
        changes["disturbance"] = {**_condition_disturbance(cond), **changes.get("disturbance", {})}
        changes["condition"] = cond
    scenario = _with(base, changes, "") if changes else base
    return _scale(scenario, params)


def _factor(params: dict[str, Any], key: str) -> float:
    if key not in params:
        return 1.0
    value = params[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise CampaignError(f"{key} must be a finite number (a factor), got {value!r}")
    return float(value)


def _scale(scenario: Scenario, params: dict[str, Any]) -> Scenario:
    fs = _factor(params, "disturbance.scale")
    f = fs * _factor(params, "disturbance.force_scale")
    m = fs * _factor(params, "disturbance.moment_scale")
    if f != 1.0 or m != 1.0:
        scenario = _with_disturbance(scenario, scenario.disturbance.scaled(f, m))
    return scenario


def _with_disturbance(scenario: Scenario, disturbance: Any) -> Scenario:
    """``scenario.replace(disturbance=disturbance)`` without validating again what is
    valid already: ``disturbance`` is a validated section (:meth:`DisturbanceSpec.scaled`
    validates it) of the type the scenario holds, and the scenario's own check (its
    budgets) reads only ``simulation``, ``actuators`` and ``wind``."""
    if not _FAST[0] or type(disturbance) is not type(scenario.disturbance):
        return scenario.replace(disturbance=disturbance)
    new = _clone(scenario)  # the same field values, shared (they are immutable)
    object.__setattr__(new, "disturbance", disturbance)
    return new
