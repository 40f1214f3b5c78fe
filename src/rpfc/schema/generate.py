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
        each = "; ".join(
            f"`{kind}`: {', '.join(f'`{k}`' for k in keys) or 'no other key'}"
            for kind, keys in reads.items()
        )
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
