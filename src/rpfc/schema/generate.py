"""JSON Schema (draft 2020-12) of each file kind, generated from its declaration.

Two touches on pydantic's output: a non-finite default (``inf``, which JSON cannot hold)
becomes ``"x-default": "inf"``, and the scenario's two controller loops get their own
definitions whose defaults are the loop's preset (Tables 2 and 3) and whose keys are all
optional (a loop table overrides its preset key by key).
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict
from typing import Any

import pydantic
from pydantic.json_schema import GenerateJsonSchema

from rpfc.schema.campaign import parameter_keys
from rpfc.sim.loops import LoopSettings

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


def _loops(schema: dict[str, Any]) -> None:
    defs = schema["$defs"]
    generic = defs.pop("LoopSettings")
    ctl = defs["ControllerSpec"]["properties"]
    for loop, preset, title in (
        ("translational", LoopSettings.paper_translational(), "TranslationalLoop"),
        ("rotational", LoopSettings.paper_rotational(), "RotationalLoop"),
    ):
        d = copy.deepcopy(generic)
        d.pop("required", None)
        d["title"] = title
        d["description"] = (
            f"[controller.{loop}]: the {loop} loop; keys omitted keep the "
            f"preset ({'Table 2' if loop == 'translational' else 'Table 3'})"
        )
        for name, value in asdict(preset).items():
            prop = d["properties"][name]
            prop.pop("default", None)
            prop.pop("x-default", None)
            if value is None and name == "input_bound":
                prop["x-default"] = "input_weight_fraction * M g"
            elif isinstance(value, float) and not math.isfinite(value):
                prop["x-default"] = repr(value)
            else:
                prop["default"] = _plain(value)
        defs[title] = d
        ctl[loop] = {"$ref": f"#/$defs/{title}"}


def _kinds(schema: dict[str, Any]) -> None:
    """Per-kind keys of ``[command]`` and ``[disturbance]``: the keys each kind reads
    (``x-keys-by-kind``, and a sentence in the description) and, per kind, every other
    key held at its default (``allOf`` of ``if kind = ... then key = default``), as the
    declaration refuses it otherwise."""
    from rpfc.sim.commands import COMMAND_KEYS
    from rpfc.sim.disturbances import DISTURBANCE_KEYS

    for name, reads in (("CommandSpec", COMMAND_KEYS), ("DisturbanceSpec", DISTURBANCE_KEYS)):
        d = schema["$defs"][name]
        props = d["properties"]
        default_kind = props["kind"]["default"]
        rules = []
        for kind, keys in reads.items():
            this: dict[str, Any] = {"properties": {"kind": {"const": kind}}, "required": ["kind"]}
            when = (
                {"anyOf": [this, {"not": {"required": ["kind"]}}]} if kind == default_kind else this
            )
            held = {
                k: {"const": p["default"]}
                for k, p in props.items()
                if k != "kind" and k not in keys
            }
            if held:
                rules.append({"if": when, "then": {"properties": held}})
        d["allOf"] = rules
        d["x-keys-by-kind"] = {kind: list(keys) for kind, keys in reads.items()}
        each = "; ".join(
            f"`{kind}`: {', '.join(f'`{k}`' for k in keys) or 'no other key'}"
            for kind, keys in reads.items()
        )
        d["description"] = (
            f"{d['description']} The keys each kind reads: {each}. A key its kind does not read "
            "is refused unless left at its default."
        )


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
