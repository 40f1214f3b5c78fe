"""The PFC/RPFC keys a design file's ``[controller]`` and a scenario's
``[controller.<loop>]`` share are declared once (:mod:`rpfc.control.keys`): walk the two
printed JSON Schemas (``rpfc schema design``, ``rpfc schema scenario``) and check that each
shared key has the same description, units, allowed values and numeric bounds in both,
and that the scenario's bounds are the library's (a value at each bound and just across
it is accepted and refused alike by jsonschema and by the scenario's validation)."""

from __future__ import annotations

import copy
import functools
import json

import jsonschema
import pytest

from rpfc.cli import main
from rpfc.control.keys import SHARED_KEYS
from rpfc.errors import ScenarioError
from rpfc.sim.scenario_file import validate_scenario

BOUNDS = ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum")
LOOPS = ("TranslationalRPFCLoop", "RotationalRPFCLoop")  # RPFC reads every shared key
TABLES = ("PFCTable", "RPFCTable")


@functools.cache
def _printed(kind: str) -> str:
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["schema", kind]) == 0
    return out.getvalue()


def printed(kind: str) -> dict:
    return json.loads(_printed(kind))


@functools.cache
def _validator(kind: str) -> jsonschema.protocols.Validator:
    """The printed schema's validator, the schema checked once (``jsonschema.validate``
    checks it again on every call)."""
    schema = printed(kind)
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def shape(node: dict, path: tuple = ()) -> dict[tuple, object]:
    """Every bound and enum below ``node`` by its relative path (items as ``[]``); the
    ``null`` branch of an optional key and a ``$ref`` (a design file's S methods) left out."""
    out: dict[tuple, object] = {}
    if "$ref" in node or node.get("type") == "null":
        return out
    for b in (*BOUNDS, "enum", "const"):
        if b in node:
            out[(*path, b)] = node[b]
    for branch in node.get("anyOf", []) + node.get("oneOf", []):
        out.update(shape(branch, path))
    if isinstance(node.get("items"), dict):
        out.update(shape(node["items"], (*path, "[]")))
    for item in node.get("prefixItems", []):
        out.update(shape(item, (*path, "[]")))
    return out


def test_the_shared_keys_are_the_keys_both_files_have():
    scenario, design = printed("scenario")["$defs"], printed("design")["$defs"]

    def read(title):  # the keys the kind reads (not another kind's, x-unread)
        props = scenario[title]["properties"]
        return {k for k, p in props.items() if not p.get("x-unread")}

    loop_keys = read(LOOPS[0])
    design_keys = set(design["RPFCTable"]["properties"])
    assert (loop_keys & design_keys) - {"kind"} == set(SHARED_KEYS)
    assert read(LOOPS[1]) == loop_keys


@pytest.mark.parametrize("name", sorted(SHARED_KEYS))
def test_a_shared_key_reads_the_same_in_both_schemas(name):
    scenario, design = printed("scenario")["$defs"], printed("design")["$defs"]
    props = [scenario[t]["properties"][name] for t in LOOPS]
    props += [design[t]["properties"][name] for t in TABLES if name in design[t]["properties"]]
    assert len(props) >= 3
    meaning, units = SHARED_KEYS[name]
    for prop in props:
        assert prop["description"].lower().startswith(meaning.lower()[:20])
        assert prop["description"] == props[0]["description"]
        assert prop.get("units", "") == units
        if name != "switching_matrix":  # S: 3 x 6 in a loop, any size (or a method) here
            assert shape(prop) == shape(props[0]), name


def test_the_shared_bounds_are_the_expected_ones():
    """The bounds themselves (a change of one changes both schemas: this pins them)."""
    scenario = printed("scenario")["$defs"][LOOPS[0]]["properties"]
    design = printed("design")["$defs"]["RPFCTable"]["properties"]
    for props in (scenario, design):
        assert shape(props["time_constant"]) == {("exclusiveMinimum",): 0}
        assert shape(props["sigma_time_constant"]) == {("exclusiveMinimum",): 0}
        assert shape(props["coincidence_points"]) == {("[]", "minimum"): 1}
        assert shape(props["sigma_reference"]) == {("enum",): ["decay", "printed", "zero"]}


def _scenario_library(doc: dict) -> bool:
    try:
        validate_scenario(doc)
    except ScenarioError:
        return False
    return True


def _scenario_cases() -> list[tuple[str, str, object, bool]]:
    out = []
    for loop in ("translational", "rotational"):
        out += [
            (loop, "time_constant", 0.0, False),
            (loop, "time_constant", 1e-6, True),
            (loop, "time_constant", float("inf"), False),
            (loop, "sigma_time_constant", 0.0, False),
            (loop, "sigma_time_constant", 1e-6, True),
            (loop, "coincidence_points", [0, 90, 150], False),
            (loop, "coincidence_points", [1, 90, 150], True),
            (loop, "sigma_coincidence_points", [0], False),
            (loop, "sigma_coincidence_points", [1], True),
            (loop, "sigma_reference", "decay", True),
            (loop, "sigma_reference", "decays", False),
        ]
    return out


@pytest.mark.parametrize("case", _scenario_cases(), ids=lambda c: f"{c[0]}.{c[1]}={c[2]}")
def test_scenario_loop_bounds_equal_the_library(case):
    loop, name, value, ok = case
    doc = {"controller": {"kind": "rpfc", loop: {name: value}}}
    if value != float("inf"):  # JSON Schema cannot say "finite" (TOML has inf): library only
        assert _validator("scenario").is_valid(copy.deepcopy(doc)) is ok
    assert _scenario_library(doc) is ok
