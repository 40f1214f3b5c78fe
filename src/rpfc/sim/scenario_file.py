"""Reading and writing scenario files (TOML) through the declaration in
:mod:`rpfc.sim.specs`."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import Any

import pydantic
import tomli_w

from rpfc.errors import ScenarioError
from rpfc.fields import error_message
from rpfc.io import read_toml
from rpfc.sim.commands import COMMAND_KEYS
from rpfc.sim.disturbances import DISTURBANCE_KEYS
from rpfc.sim.layout import LOOP_NAMES
from rpfc.sim.loops import LOOP_KEYS_BY_KIND
from rpfc.sim.presets import paper_scenario, parse_preset_name
from rpfc.sim.specs import CommandSpec, DisturbanceSpec, Scenario
from rpfc.sim.xframe import preset_loop_error

__all__ = [
    "is_preset_name",
    "load_scenario",
    "read_keys_only",
    "scenario_to_toml",
    "validate_scenario",
]

_ADAPTER = pydantic.TypeAdapter(Scenario)


def validate_scenario(data: Any) -> Scenario:
    """Validate a parsed scenario table (a dict) into a :class:`Scenario`.

    Raises
    ------
    ScenarioError
        Naming the dotted key at fault and, where there are some, the allowed values.
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"a scenario must be a table, got {type(data).__name__}")
    try:
        scenario = _ADAPTER.validate_python(data)
    except pydantic.ValidationError as exc:
        raise ScenarioError(error_message(exc, Scenario)) from None
    controller, preset = data.get("controller"), scenario.vehicle.preset
    if preset is not None and isinstance(controller, dict):
        for loop in LOOP_NAMES:  # even at its defaults: they are not what flies
            if loop in controller:
                raise preset_loop_error(preset, loop)
    return scenario


def is_preset_name(source: str | Path) -> bool:
    """True for a string that names a paper preset rather than a file."""
    return isinstance(source, str) and source.startswith("paper-") and not source.endswith(".toml")


def load_scenario(source: str | Path | dict[str, Any] | Scenario) -> Scenario:
    """Load and validate a scenario from a TOML file, a dictionary, a Scenario or a
    preset name (``"paper-rpfc-condition2"``, see :func:`~rpfc.sim.presets.parse_preset_name`).

    Parameters
    ----------
    source : path, dict, Scenario or preset name

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Unknown key, wrong type or shape (naming the key), unreadable file.

    Examples
    --------
    >>> s = load_scenario({"controller": {"kind": "pfc"}, "disturbance": {"kind": "constant",
    ...                    "force": [0.5, -0.5, 0.5], "moment": [0.07, 0.07, -0.07]}})
    >>> s.controller.kind, s.disturbance.force
    ('pfc', (0.5, -0.5, 0.5))
    >>> load_scenario("paper-pfc-condition3-as-printed").command.kind
    'as-printed'
    >>> load_scenario({"simulation": {"step": 1}})
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: unknown key simulation.step; allowed keys in [simulation]:
    duration, dt, integrator, engine
    """
    if isinstance(source, Scenario):
        return source
    if isinstance(source, dict):
        return validate_scenario(source)
    if not isinstance(source, (str, os.PathLike)):
        raise ScenarioError(
            "a scenario is a Scenario, a dict, a TOML file's path or a preset name, "
            f"got {type(source).__name__} {source!r:.60}"
        )
    if is_preset_name(source):
        return paper_scenario(*parse_preset_name(str(source)))
    path = Path(source)
    scenario = validate_scenario(read_toml(path, ScenarioError, "scenario"))
    if scenario.name == "custom":
        scenario = replace(scenario, name=path.stem)
    return scenario


def scenario_to_toml(scenario: Scenario) -> str:
    """The scenario as TOML text (round-trips via :func:`load_scenario`).

    Parameters
    ----------
    scenario : Scenario
        A scenario of declared sections (a user's object is described, not written).

    Returns
    -------
    str
        The TOML text of :meth:`Scenario.to_dict`.

    Examples
    --------
    >>> import tomllib
    >>> from rpfc.sim.presets import paper_scenario
    >>> text = scenario_to_toml(paper_scenario("pfc", 1))
    >>> load_scenario(tomllib.loads(text)) == paper_scenario("pfc", 1)
    True
    """
    return tomli_w.dumps(scenario.to_dict())


def read_keys_only(table: dict[str, Any]) -> dict[str, Any]:
    """A scenario table whose ``[command]``, ``[disturbance]`` and ``[controller.<loop>]``
    keep only the keys their kinds read (e.g. a generated table that draws every key
    whatever the kind).

    Parameters
    ----------
    table : dict
        A scenario table (file layout); it is not changed.

    Returns
    -------
    dict
        A copy with the sections reduced (a section without ``kind`` is the default
        kind's; a loop without ``kind`` is the ``[controller] kind``'s).

    Examples
    --------
    >>> read_keys_only({"command": {"kind": "hover", "amplitude": [1, 2, 3]}})
    {'command': {'kind': 'hover'}}
    """
    out = dict(table)
    for section, cls, reads in (
        ("command", CommandSpec, COMMAND_KEYS),
        ("disturbance", DisturbanceSpec, DISTURBANCE_KEYS),
    ):
        t = out.get(section)
        if isinstance(t, dict):
            kind = str(t.get("kind", cls().kind))
            keep = reads.get(kind, tuple(t))  # an unknown kind: left to the validation
            out[section] = {k: v for k, v in t.items() if k == "kind" or k in keep}
    ctl = out.get("controller")
    if isinstance(ctl, dict):
        ctl = out["controller"] = dict(ctl)
        for loop in ("translational", "rotational"):
            t = ctl.get(loop)
            if isinstance(t, dict):
                keep = LOOP_KEYS_BY_KIND.get(
                    str(t.get("kind") or ctl.get("kind", "rpfc")), tuple(t)
                )
                ctl[loop] = {k: v for k, v in t.items() if k == "kind" or k in keep}
    return out
