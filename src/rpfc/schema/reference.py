"""``docs/files.md``: the key reference of every file kind, written from the JSON Schemas
(themselves generated from the declarations), so that it cannot drift from the code."""

from __future__ import annotations

import json
from typing import Any

__all__ = ["markdown"]

INTRO = {
    "scenario": "One flight: `rpfc simulate FILE`, `rpfc compare FILE`, `rpfc export-c FILE`. "
    "Every key is optional; the defaults are the paper's Tables 1-4 "
    "(see docs/readings.md).",
    "design": "One linear plant and one PFC/RPFC: `rpfc design FILE`.",
    "campaign": "Many flights from one base scenario: `rpfc campaign FILE`. The keys of "
    "`[grid]` and `[random]` (the parameters) are the scenario's dotted keys "
    '(above, e.g. `"controller.translational.time_constant"`, quoted in TOML) '
    "and four campaign keys: `condition` (1, 2 or 3: the paper condition's "
    "disturbance, Table 4, set before the other keys), `disturbance.scale` (a "
    "factor on the force and the moment, applied last), "
    "`disturbance.force_scale` and `disturbance.moment_scale` (factors on one "
    "of them).",
    "tune": "A search for a controller's knobs: `rpfc tune FILE` (docs/guide/tuning.md). "
    "A design file (goals from the linear analysis) or a scenario (goals from a Monte "
    "Carlo of flights per trial), the knobs' bounds, the goals and constraints.",
}


def _resolve(node: dict[str, Any], defs: dict[str, Any]) -> dict[str, Any]:
    ref = node.get("$ref")
    return defs[ref.rsplit("/", 1)[-1]] if ref else node


def _strip_null(node: dict[str, Any]) -> dict[str, Any]:
    options = [o for o in node.get("anyOf", []) if o.get("type") != "null"]
    if len(options) == 1:
        return {**options[0], **{k: v for k, v in node.items() if k != "anyOf"}}
    return node


def _type(node: dict[str, Any], defs: dict[str, Any]) -> str:
    node = _strip_null(node)
    if "$ref" in node:
        return "table"
    if "oneOf" in node or "anyOf" in node:
        names = [_type(o, defs) for o in node.get("oneOf", node.get("anyOf", []))]
        return " or ".join(dict.fromkeys(names))
    kind = node.get("type", "any")
    if kind == "array":
        items = node.get("items") or (node.get("prefixItems") or [{}])[0]
        inner = _type(items, defs)
        n, m = node.get("minItems"), node.get("maxItems")
        if inner.startswith("list of") and n == m and n is not None:
            return (
                f"{n} x {items.get('minItems', '?')} matrix"
                if items.get("minItems") == items.get("maxItems")
                else f"list of {n} lists"
            )
        if inner.startswith("list of"):
            return "matrix (list of rows)"
        count = f"{n} " if n is not None and n == m else ""
        if inner == "any":
            return f"list of {count}values"
        return f"list of {count}{inner}s" if inner != "table" else "list of tables"
    return {
        "number": "number",
        "integer": "integer",
        "string": "string",
        "boolean": "boolean",
        "object": "table",
    }.get(kind, kind)


def _default(node: dict[str, Any]) -> str:
    if "x-default" in node:
        return f"`{node['x-default']}`"
    if "default" not in node or node["default"] is None:
        return "required" if node.get("_required") else "—"
    return f"`{json.dumps(node['default'])}`"


def _allowed(node: dict[str, Any]) -> str:
    node = _strip_null(node)
    parts = []
    if "enum" in node:
        parts.append(", ".join(f"`{json.dumps(v)}`" for v in node["enum"]))
    if "const" in node:
        parts.append(f"`{json.dumps(node['const'])}`")
    for word, sym in (
        ("exclusiveMinimum", ">"),
        ("minimum", ">="),
        ("exclusiveMaximum", "<"),
        ("maximum", "<="),
    ):
        if word in node:
            parts.append(f"{sym} {node[word]}")
    return "; ".join(parts)


def _meaning(node: dict[str, Any]) -> str:
    text = str(node.get("description", ""))
    units = node.get("units")
    if units and text.endswith(f" ({units})"):
        text = text[: -len(units) - 3]
    return text.replace("``", "`").replace("|", "\\|")


def _label(variant: dict[str, Any]) -> str:
    if "x-kind" in variant:
        return f"kind = {json.dumps(variant['x-kind'])}"
    for key, prop in variant.get("properties", {}).items():
        if "const" in prop:
            return f"{key} = {json.dumps(prop['const'])}"
    return str(variant.get("title", ""))


def _tables(
    path: str,
    node: dict[str, Any],
    defs: dict[str, Any],
    out: list[str],
    label: str = "",
    array: bool = False,
) -> None:
    node = _resolve(node, defs)
    required = set(node.get("required", []))
    rows: list[str] = []
    subs: list[tuple[str, dict[str, Any], str, bool]] = []
    for key, prop in node.get("properties", {}).items():
        if prop.get("x-unread"):  # another kind's key, accepted at its default only
            continue
        child = f"{path}.{key}" if path else key
        target = _strip_null(prop)
        if "$ref" in target and "properties" in _resolve(target, defs):
            subs.append((child, target, "", False))
            continue
        items = target.get("items", {})
        if target.get("type") == "array" and "$ref" in items:
            subs.append((child, items, "", True))
        variants = target.get("oneOf", [])
        if "x-keys-by-kind" in target:  # a loop: one table per kind (anyOf)
            variants = variants or target.get("anyOf", [])
        for option in variants:
            if "$ref" in option:
                variant = _resolve(option, defs)
                subs.append((child, variant, _label(variant), False))
        cell = {**prop, "_required": key in required}
        rows.append(
            f"| `{key}` | {_type(prop, defs)} | {_default(cell)} | "
            f"{prop.get('units', '')} | {_allowed(prop)} | {_meaning(prop)} |"
        )
    if rows:
        heading = (f"`[[{path}]]`" if array else f"`[{path}]`") if path else "top level"
        out.append(f"\n### {heading}{f' ({label})' if label else ''}\n")
        if node.get("description") and path:
            out.append(_meaning(node) + "\n")
        out.append("| key | type | default | units | allowed | meaning |")
        out.append("| --- | --- | --- | --- | --- | --- |")
        out.extend(rows)
    extra = node.get("additionalProperties")
    if isinstance(extra, dict) and "$ref" in extra:
        subs.append((f'{path}."<parameter>"', extra, "", False))
    for sub_path, sub, sub_label, sub_array in subs:
        _tables(sub_path, sub, defs, out, sub_label, sub_array)


def markdown(schemas: dict[str, dict[str, Any]]) -> str:
    """The Markdown reference of the file kinds from their JSON Schemas."""
    kinds = list(schemas)
    named = ", ".join(kinds[:-1]) + " and " + kinds[-1] if len(kinds) > 1 else kinds[0]
    out = [
        f"# File keys: {named} files",
        "",
        "Generated from the declarations in the package (`rpfc schema --markdown`); do "
        f"not edit by hand. `rpfc schema {'|'.join(kinds)}` prints the JSON Schema "
        "of a kind, for an editor (Even Better TOML / taplo) to validate a file as it is "
        f"typed: `rpfc schema {kinds[0]} > {kinds[0]}.schema.json`, then start the TOML file "
        f"with the line `#:schema ./{kinds[0]}.schema.json` (or map the files to the schema "
        "in `.taplo.toml`). Units are SI, except the angles of `[limits]` and `[criteria]` "
        "(degrees).",
        "",
        "An unknown key, a wrong type (a boolean or a string where a number is meant, a "
        "float where an integer is meant), a list of the wrong length or a value out of "
        "range is refused with an error that names the dotted key, e.g. "
        "`controller.translational.time_constant must be a number (s), got True`. Checks "
        "that involve two keys (`duration` a whole number of `dt`, `omega_min` below "
        "`omega_max`, turbulence needing `airspeed`) are made by rpfc, not by the JSON "
        "Schema.",
        "",
    ]
    for kind, schema in schemas.items():
        out.append(f"\n## {kind.capitalize()} files\n")
        out.append(INTRO.get(kind, "") + "\n")
        root = {k: v for k, v in schema.items() if k != "description"}
        _tables("", root, schema.get("$defs", {}), out)
    return "\n".join(out).replace("\n\n\n", "\n\n").rstrip() + "\n"
