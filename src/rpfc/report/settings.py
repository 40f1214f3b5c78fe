"""The settings a report shows: only the keys that apply to the flight, each with its unit.

A scenario holds every optional section (wind, sensors, limits), and a settings mapping
given by hand may hold keys of other kinds. The report lists what was *used*: per loop,
the keys its controller kind reads (:data:`rpfc.sim.loops.LOOP_KEYS_BY_KIND`, the fields
of the kind's class, :data:`rpfc.sim.loops.LOOP_SPECS`), the loop's kind resolved (never
blank), the command and disturbance keys of their kinds (the components' ``keys``,
:mod:`rpfc.sim.commands`, :mod:`rpfc.sim.disturbances`), and the optional sections only
where they differ from their defaults. Which keys belong to which kind is declared there,
once. Units come from the
scenario's JSON Schema (the declarations), never from a second table.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from functools import lru_cache
from typing import TYPE_CHECKING, Any

from rpfc.sim.commands import COMMAND_KEYS as _COMMAND_KEYS
from rpfc.sim.disturbances import DISTURBANCE_KEYS as _DISTURBANCE_KEYS
from rpfc.sim.loops import LOOP_KEYS_BY_KIND

if TYPE_CHECKING:
    from rpfc.sim.specs import Scenario

__all__ = [
    "LOOP_KEYS_BY_KIND",
    "SettingsGroups",
    "applicable_settings",
    "format_value",
    "paper_settings",
    "scenario_settings",
    "setting_units",
]

#: (group title, [(dotted key, value text, unit)]).
SettingsGroups = list[tuple[str, list[tuple[str, str, str]]]]

#: Always shown (the flight cannot be read without them).
_CORE = ("simulation", "vehicle", "command", "disturbance", "controller")


def format_value(value: Any) -> str:
    """A setting value as text: floats exactly (repr), sequences bracketed, bools lower-case.

    Examples
    --------
    >>> format_value([0.1, True, None, float("inf")])
    '[0.1, true, none, inf]'
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if value is None:
        return "none"
    return str(value)


@lru_cache(maxsize=1)
def _units() -> dict[str, str]:
    from rpfc.schema import json_schema_text

    schema = json.loads(json_schema_text("scenario"))
    defs = schema.get("$defs", {})
    out: dict[str, str] = {}

    def walk(node: dict[str, Any], prefix: str) -> None:
        ref = node.get("$ref")
        if ref:
            node = defs[ref.rsplit("/", 1)[-1]]
        for name, prop in node.get("properties", {}).items():
            key = prefix + name
            if prop.get("units"):
                out[key] = str(prop["units"])
            inner = [prop, *prop.get("anyOf", []), *prop.get("oneOf", [])]  # oneOf: per kind
            for option in inner:
                if "$ref" in option or "properties" in option:
                    walk(option, key + ".")

    walk(schema, "")
    return out


def setting_units(key: str) -> str:
    """The unit of a scenario's dotted key, from its JSON Schema ('' if it has none).

    Examples
    --------
    >>> setting_units("simulation.dt"), setting_units("controller.rotational.time_constant")
    ('s', 's')
    >>> setting_units("vehicle.inertia"), setting_units("name")
    ('kg m^2', '')
    """
    return _units().get(key, "")


def _loop_kind(loop: Mapping[str, Any], kind: str) -> str:
    return str(loop.get("kind") or kind)


def applicable_settings(settings: Mapping[str, Any]) -> dict[str, Any]:
    """``settings`` (a ``Scenario.to_dict()``-like mapping) without the keys that do not apply.

    A group whose title starts with a scenario section (e.g. ``"disturbance (Condition 2)"``)
    is filtered as that section; other keys are kept as they are.

    Examples
    --------
    >>> import rpfc
    >>> d = applicable_settings(rpfc.paper_scenario("pfc", 1).to_dict())
    >>> sorted(d["controller"]["rotational"])
    ['coincidence_points', 'kind', 'time_constant']
    >>> d["controller"]["rotational"]["kind"], d["disturbance"]
    ('pfc', {'kind': 'none'})
    """
    out: dict[str, Any] = {}
    for title, value in settings.items():
        section = str(title).split(" ", 1)[0]
        if not isinstance(value, Mapping):
            out[title] = value
        elif section == "controller":
            kind = str(value.get("kind", ""))
            ctl: dict[str, Any] = {"kind": kind}
            for loop in ("translational", "rotational"):
                if isinstance(value.get(loop), Mapping):
                    lk = _loop_kind(value[loop], kind)
                    keys = LOOP_KEYS_BY_KIND.get(lk, tuple(value[loop]))
                    ctl[loop] = {"kind": lk} | {k: value[loop][k] for k in keys if k in value[loop]}
            out[title] = ctl
        elif section == "disturbance" and value.get("kind") in _DISTURBANCE_KEYS:
            keys = _DISTURBANCE_KEYS[str(value["kind"])]
            out[title] = {"kind": value["kind"]} | {k: value[k] for k in keys if k in value}
        elif section == "command" and value.get("kind") in _COMMAND_KEYS:
            keys = _COMMAND_KEYS[str(value["kind"])]
            out[title] = {"kind": value["kind"]} | {k: value[k] for k in keys if k in value}
        else:
            out[title] = dict(value)
    return out


def _rows(value: Mapping[str, Any], prefix: str, schema_prefix: str) -> SettingsGroups:
    scalars = [(k, v) for k, v in value.items() if not isinstance(v, Mapping)]
    groups: SettingsGroups = []
    rows = [
        (prefix + str(k), format_value(v), setting_units(schema_prefix + str(k)))
        for k, v in scalars
    ]
    if rows:
        groups.append((prefix.rstrip(".") or "scenario", rows))
    for k, v in value.items():
        if isinstance(v, Mapping):
            groups += _rows(v, f"{prefix}{k}.", f"{schema_prefix}{k}.")
    return groups


def settings_groups(settings: Mapping[str, Any]) -> SettingsGroups:
    """Grouped rows ``(key, value, unit)`` of a settings mapping, after
    :func:`applicable_settings`. A group's title is its dotted prefix; the unit is looked up
    with the section name (the title's first word).

    Examples
    --------
    >>> settings_groups({"simulation": {"dt": 0.01}, "engine": "compiled"})
    [('scenario', [('engine', 'compiled', '')]), ('simulation', [('simulation.dt', '0.01', 's')])]
    """
    kept = applicable_settings(settings)
    scalars = {k: v for k, v in kept.items() if not isinstance(v, Mapping)}
    groups = _rows(scalars, "", "") if scalars else []
    for title, value in kept.items():
        if isinstance(value, Mapping):
            section = str(title).split(" ", 1)[0]
            inner = _rows(value, f"{title}.", f"{section}.")
            groups += inner if inner else [(str(title), [])]
    return groups


def scenario_settings(scenario: Scenario) -> dict[str, Any]:
    """The settings of one flight to show: the applicable keys of the core sections, and
    each optional section (wind, sensors, limits, ...) only where it is not the default.

    Examples
    --------
    >>> import rpfc
    >>> s = scenario_settings(rpfc.paper_scenario("rpfc", 3))
    >>> list(s)
    ['name', 'condition', 'simulation', 'vehicle', 'command', 'disturbance', 'controller']
    >>> s["disturbance"]["kind"], s["controller"]["translational"]["kind"]
    ('periodic', 'rpfc')
    """
    from rpfc.sim.scenario import Scenario

    data = scenario.to_dict()
    default = Scenario().to_dict()
    out: dict[str, Any] = {"name": data["name"]}
    if data.get("condition") is not None:
        out["condition"] = data["condition"]
    for key, value in data.items():
        if key in ("name", "description", "condition"):
            continue
        if key in _CORE or value != default.get(key):
            out[key] = value
    return applicable_settings(out)


def paper_settings(engines: str = "") -> dict[str, Any]:
    """The settings of the paper's six flights: the shared sections once, the controller
    of the RPFC and of the PFC flights, and each condition's own disturbance (Condition 2
    constant, Condition 3 periodic; Condition 1 has none).

    Examples
    --------
    >>> s = paper_settings("compiled")
    >>> [k for k in s if k.startswith("disturbance")]
    ['disturbance (Condition 2)', 'disturbance (Condition 3)']
    >>> s["disturbance (Condition 3)"]["kind"], s["controller (PFC flights)"]["rotational"]["kind"]
    ('periodic', 'pfc')
    """
    from rpfc.sim.scenario import paper_scenario

    base = paper_scenario("rpfc", 1).to_dict()
    out: dict[str, Any] = {k: base[k] for k in ("simulation", "vehicle", "command")}
    out["controller (RPFC flights)"] = base["controller"]
    out["controller (PFC flights)"] = paper_scenario("pfc", 1).to_dict()["controller"]
    for condition in (2, 3):
        out[f"disturbance (Condition {condition})"] = paper_scenario("rpfc", condition).to_dict()[
            "disturbance"
        ]
    if engines:
        out["engine"] = engines
    return applicable_settings(out)
