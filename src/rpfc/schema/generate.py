"""JSON Schema (draft 2020-12) of each file kind, generated from its declaration.

Two touches on pydantic's output: a non-finite default (``inf``, which JSON cannot hold)
becomes ``"x-default": "inf"``, and the scenario's two controller loops get one
definition per (loop, controller kind) whose defaults are the loop's preset (Tables 2 and
3) and whose keys are all optional (a loop table overrides its preset key by key), chosen
by a rule per ``[controller] kind``.
"""

from __future__ import annotations

import copy
import math
import sys
from collections.abc import Iterable, Mapping
from typing import Any

import pydantic
from pydantic.json_schema import GenerateJsonSchema

from rpfc.schema.campaign import parameter_keys
from rpfc.sim.loops import (
    ALL_LOOP_KEYS,
    LOOP_KEYS_BY_KIND,
    LOOP_PRESETS,
    LOOP_SPECS,
    preset_table,
)

__all__ = ["schema_of"]

DIALECT = "https://json-schema.org/draft/2020-12/schema"


def _finite_defaults(node: Any) -> Any:
    if isinstance(node, dict):
        out = {k: _finite_defaults(v) for k, v in node.items()}
        d = node.get("default")
        if isinstance(d, float) and not math.isfinite(d):
            del out["default"]
            out["x-default"] = repr(d)
        return out
    if isinstance(node, list):
        return [_finite_defaults(v) for v in node]
    return node


def _plain(v: Any) -> Any:
    if isinstance(v, (tuple, list)):
        return [_plain(e) for e in v]
    return v


_TABLES = {"translational": "Table 2", "rotational": "Table 3"}


def _loop_definition(
    defs: dict[str, Any], loop: str, kind: str, cls: Any, reads: tuple[str, ...]
) -> dict[str, Any]:
    """``[controller.<loop>]`` of one kind: its keys with the loop's preset as defaults
    (all optional: a loop table overrides its preset key by key); another kind's key is
    accepted at the preset's value only (``const``, marked ``x-unread``)."""
    d = copy.deepcopy(defs[cls.__name__])
    d.pop("required", None)
    d["title"] = f"{loop.capitalize()}{cls.__name__}"
    d["x-kind"] = kind
    d["properties"]["kind"]["enum"] = ["", kind]  # another kind: another table
    d["description"] = (
        f"[controller.{loop}] of kind {kind} (the loop's own kind, else the [controller] "
        f"kind): keys omitted keep the preset ({_TABLES[loop]} and the baselines' settings)"
    )
    for name, value in preset_table(kind, loop).items():
        prop = d["properties"][name]
        prop.pop("default", None)
        prop.pop("x-default", None)
        if value is None and name == "input_bound":
            prop["x-default"] = "input_weight_fraction * M g"
        elif isinstance(value, float) and not math.isfinite(value):
            prop["x-default"] = repr(value)
        else:
            prop["default"] = _plain(value)
    for name in ALL_LOOP_KEYS:
        if name not in reads:
            value = LOOP_PRESETS[loop][name]
            only: dict[str, Any] = {"const": _plain(value)}
            if isinstance(value, float) and math.isinf(value):  # JSON has no inf: above max
                only = {"type": "number", "exclusiveMinimum": sys.float_info.max}
                only["x-const"] = repr(value)
            d["properties"][name] = {
                **only,
                "description": f"not read by kind {kind!r}: only the preset's value",
                "x-unread": True,
            }
    return d


def _loops(schema: dict[str, Any]) -> None:
    """The two loops: one definition per (loop, kind), and on ``[controller]`` one rule
    per controller kind: a loop table without its own ``kind`` is that kind's table."""
    defs = schema["$defs"]
    ctl = defs["ControllerSpec"]
    refs: dict[str, dict[str, str]] = {}
    for loop in _TABLES:
        refs[loop] = {}
        for kind, cls in LOOP_SPECS.items():
            d = _loop_definition(defs, loop, kind, cls, LOOP_KEYS_BY_KIND[kind])
            defs[d["title"]] = d
            refs[loop][kind] = f"#/$defs/{d['title']}"
        each = _reads_text(LOOP_KEYS_BY_KIND)
        ctl["properties"][loop] = {
            "title": loop.capitalize(),
            "description": (
                f"[controller.{loop}]: one table per kind (the loop's `kind`, else the "
                f"[controller] `kind`), over the loop's preset ({_TABLES[loop]}). The keys "
                f"each kind reads: {each}. A key its kind does not read is refused unless "
                "left at the preset's value."
            ),
            "anyOf": [{"$ref": ref} for ref in refs[loop].values()],
            "x-keys-by-kind": {k: list(v) for k, v in LOOP_KEYS_BY_KIND.items()},
        }
    for cls in LOOP_SPECS.values():
        defs.pop(cls.__name__)
    rules = []
    default = ctl["properties"]["kind"].get("default")
    for kind in LOOP_SPECS:
        condition: dict[str, Any] = {"properties": {"kind": {"const": kind}}}
        if kind != default:  # without kind: the default kind
            condition["required"] = ["kind"]
        others = [k for k in LOOP_SPECS if k != kind]
        named = {"required": ["kind"], "properties": {"kind": {"enum": others}}}
        rules.append(
            {
                "if": condition,
                "then": {
                    "properties": {
                        loop: {"anyOf": [{"$ref": refs[loop][kind]}, named]} for loop in _TABLES
                    }
                },
            }
        )
    ctl["allOf"] = rules


def _kinds(schema: dict[str, Any]) -> None:
    """``[command]`` and ``[disturbance]``: a ``oneOf`` of one definition per kind with a
    ``discriminator`` on ``kind`` (required but for the default kind), the keys each kind
    reads (``x-keys-by-kind``, and a sentence in the description); another kind's key is
    accepted at its default only (``const``, marked ``x-unread``), as the declaration
    does."""
    from rpfc.sim.sections import COMMAND_SPECS, DISTURBANCE_SPECS, KEY_DEFAULTS

    defs = schema["$defs"]
    for section, specs in (("command", COMMAND_SPECS), ("disturbance", DISTURBANCE_SPECS)):
        refs = {kind: f"#/$defs/{cls.__name__}" for kind, cls in specs.items()}
        reads = {kind: list(cls.reads[kind]) for kind, cls in specs.items()}
        default_kind = next(iter(specs))
        for kind, cls in specs.items():
            d = defs[cls.__name__]
            if kind != default_kind:  # named in the table (without kind: the default kind)
                d["required"] = ["kind"]
                d["properties"]["kind"].pop("default", None)
            for name, value in KEY_DEFAULTS[section].items():
                if name not in d["properties"]:
                    d["properties"][name] = {
                        "const": _plain(value),
                        "description": f"not read by kind {kind!r}: only its default",
                        "x-unread": True,
                    }
        each = _reads_text(reads)
        schema["properties"][section] = {
            "title": section.capitalize(),
            "description": (
                f"[{section}]: one table per kind (`kind`, default `{default_kind}`). The keys "
                f"each kind reads: {each}. A key its kind does not read is refused unless "
                "left at its default."
            ),
            "oneOf": [{"$ref": ref} for ref in refs.values()],
            "discriminator": {"propertyName": "kind", "mapping": refs},
            "x-keys-by-kind": reads,
        }


def _campaign(schema: dict[str, Any]) -> None:
    keys = list(parameter_keys())
    schema["properties"]["grid"]["propertyNames"] = {"enum": keys}
    random = schema["$defs"]["RandomTable"]
    random["propertyNames"] = {"enum": ["draws", "paired", *keys]}


def schema_of(root: Any, kind: str) -> dict[str, Any]:
    """The JSON Schema of the declaration ``root`` (kind ``scenario``, ``design`` or
    ``campaign``)."""
    generated = pydantic.TypeAdapter(root).json_schema(schema_generator=GenerateJsonSchema)
    schema = _finite_defaults(generated)
    for definition in schema.get("$defs", {}).values():
        if "description" in definition:  # a class docstring: its first paragraph
            definition["description"] = " ".join(definition["description"].split("\n\n")[0].split())
    if kind == "scenario":
        _loops(schema)
        _kinds(schema)
    elif kind == "campaign":
        _campaign(schema)
    title = {
        "scenario": "rpfc scenario file",
        "design": "rpfc design file",
        "campaign": "rpfc campaign file",
        "tune": "rpfc tune file",
    }[kind]
    return {
        "$schema": DIALECT,
        "title": title,
        "description": f"{title} (TOML); every key is described in docs/files.md",
        **{k: v for k, v in schema.items() if k not in ("title", "description")},
    }


def _reads_text(reads: Mapping[str, Iterable[str]]) -> str:
    """ "`kind`: `key`, ...; ..." for a section's descriptions: the keys each kind reads."""
    return "; ".join(
        f"`{kind}`: {', '.join(f'`{k}`' for k in keys) or 'no other key'}"
        for kind, keys in reads.items()
    )
