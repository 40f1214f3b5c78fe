"""The JSON Schema's numeric bounds are the library's: walk every bound the schemas of
design and tune files declare, put a file at the edge and just across it, and check that
the schema (jsonschema) and the library (reading the file and building what it
describes) accept and refuse the same values."""

from __future__ import annotations

import copy
import functools
import shutil
import warnings
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from rpfc.designfile import controller_from_dict, simulation_of
from rpfc.errors import RpfcError, UnstableDesignWarning
from rpfc.schema import json_schema as _json_schema


@functools.cache
def json_schema(kind: str) -> dict:
    return _json_schema(kind)


BOUNDS = ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum")
EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "tuning"


def _resolve(schema: dict, node: dict) -> dict:
    while "$ref" in node:
        node = schema["$defs"][node["$ref"].rsplit("/", 1)[-1]]
    return node


def bounded_keys(schema: dict, node: dict | None = None, path: tuple = ()) -> list[tuple]:
    """Every (path, bounds, integer) of the schema; an array item's path ends in 0."""
    node = _resolve(schema, schema if node is None else node)
    out = []
    for branch in node.get("anyOf", []) + node.get("oneOf", []) + node.get("allOf", []):
        out += bounded_keys(schema, branch, path)
    found = {b: node[b] for b in BOUNDS if b in node}
    if found:
        out.append((path, found, node.get("type") == "integer"))
    for name, sub in node.get("properties", {}).items():
        out += bounded_keys(schema, sub, (*path, name))
    items = node.get("items")
    if isinstance(items, dict):
        out += bounded_keys(schema, items, (*path, 0))
    for items in node.get("prefixItems", []):
        out += bounded_keys(schema, items, (*path, 0))
    add = node.get("additionalProperties")
    if isinstance(add, dict):
        out += bounded_keys(schema, add, (*path, "*"))
    return out


def _get(doc: Any, path: tuple) -> Any:
    for k in path:
        doc = doc[k]
    return doc


def _has(doc: Any, path: tuple) -> bool:
    try:
        _get(doc, path)
    except (KeyError, IndexError, TypeError):
        return False
    return True


def _set(doc: Any, path: tuple, value: Any) -> Any:
    """``doc`` with ``value`` at ``path``, and the companions a bound has in another key:
    an interval's other end follows it (low <= high is a rule of its own)."""
    doc = copy.deepcopy(doc)
    parent = _get(doc, path[:-1])
    parent[path[-1]] = value
    if path[-1] == "high" and parent.get("low", value) > value:
        parent["low"] = value
    if path[-1] == "low" and parent.get("high", value) < value:
        parent["high"] = value
    return doc


#: Keys whose smallest valid value is a whole sample, not the bound plus a rounding step:
#: coincidence times (a multiple of dt) and point knobs (in samples here).
SAMPLED = {"coincidence_times", "sigma_coincidence_times", "first_point", "sigma_first_point"}


def _sample_edge(path: tuple, base: dict, value: float, ok: bool) -> float:
    names = [p for p in path if isinstance(p, str)]
    sampled = SAMPLED & set(names)
    if not ok or not sampled or value >= 1.0:
        return value
    if names[-1] in ("low", "high"):
        return 1  # a point knob's bounds, in samples
    return float(base["plant"]["dt"])


def edges(bounds: dict, integer: bool) -> list[tuple[float, bool]]:
    """(value, valid) at each bound and just across it."""
    out = []
    for kind, b in bounds.items():
        step = 1 if integer else 1e-6 * max(1.0, abs(b))
        if kind == "minimum":
            out += [(b, True), (b - step, False)]
        elif kind == "exclusiveMinimum":
            out += [(b, False), (b + step, True)]
        elif kind == "maximum":
            out += [(b, True), (b + step, False)]
        else:
            out += [(b, False), (b - step, True)]
    return [(int(v) if integer else float(v), ok) for v, ok in out]


DESIGNS = [  # the first that holds a key is its base: dt on the one without [simulation]
    {
        "plant": {"form": "continuous", "A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "dt": 0.1},
        "controller": {"kind": "rpfc", "coincidence_times": [0.5, 1.0], "time_constant": 0.2,
                       "switching_matrix": [[1.0]], "sigma_coincidence_times": [0.3],
                       "sigma_time_constant": 0.5},
    },
    {
        "plant": {"form": "continuous", "A": [[0, 1], [0, 0]], "B": [[0], [1]],
                  "C": [[1, 0]], "dt": 0.01},
        "controller": {"kind": "rpfc", "coincidence_points": [80, 90, 150],
                       "time_constant": 0.2,
                       "switching_matrix": {"method": "place", "poles": [0.95]},
                       "sigma_coincidence_points": [100, 110, 200],
                       "sigma_time_constant": 0.5},
        "simulation": {"duration": 1.0, "command_at": 0.0, "disturbance_at": 0.5},
    },
]  # fmt: skip


def _design_library(doc: dict) -> bool:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UnstableDesignWarning)
            c = controller_from_dict(doc)
            simulation_of(doc, c)
    except RpfcError:
        return False
    return True


@functools.cache
def _validator(kind: str) -> Any:
    """The schema's validator, the schema itself checked once (``jsonschema.validate``
    would check it again on every call: most of this module's time)."""
    schema = json_schema(kind)
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def _valid(kind: str, doc: dict) -> bool:
    return bool(_validator(kind).is_valid(doc))


def _cases(schema: dict, bases: list[dict]) -> list[tuple]:
    out = []
    for path, bounds, integer in bounded_keys(schema):
        if "*" in path or path[:2] == ("space", "max_downward_force"):
            continue
        if path[:3] == ("space", "rotational", "max_downward_force"):
            continue  # only the translational loop has a z force
        base = next((b for b in bases if _has(b, path)), None)
        assert base is not None, f"no base document holds {'.'.join(map(str, path))}"
        for value, ok in edges(bounds, integer):
            out.append((path, _sample_edge(path, base, value, ok), ok, base))
    return out


def test_every_bounded_design_key_is_tried():
    paths = {".".join(map(str, p)) for p, _, _ in bounded_keys(json_schema("design"))}
    assert {"controller.time_constant", "controller.sigma_time_constant", "plant.dt",
            "controller.coincidence_points.0", "controller.switching_matrix.poles.0",
            "controller.coincidence_times.0", "simulation.duration"} <= paths  # fmt: skip


@pytest.mark.parametrize(
    "case",
    _cases(json_schema("design"), DESIGNS),
    ids=lambda c: f"{'.'.join(map(str, c[0]))}={c[1]}",
)
def test_design_schema_bounds_equal_the_library(case):
    path, value, ok, base = case
    doc = _set(base, path, value)
    assert _valid("design", doc) is ok
    assert _design_library(doc) is ok


TUNE = {
    "design": "di.toml",
    "objectives": ["median_ise"],
    "trials": 1,
    "timeout": 10.0,
    "seed": 0,
    "batch": 1,
    "space": {
        "first_point": {"low": 1, "high": 50, "unit": "samples"},
        "point_spread": {"low": 1.0, "high": 3.0},
        "time_constant": {"low": 0.01, "high": 0.5},
        "sliding_time_constant": {"low": 0.1, "high": 1.0},
        "sigma_first_point": {"low": 1, "high": 5},
        "sigma_point_spread": {"low": 1.0, "high": 2.0},
        "sigma_time_constant": {"low": 0.1, "high": 1.0},
    },
    "flights": {"draws": 1, "seed": 0, "validate_draws": 0, "validate_seed": 0},
    "mismatch": {"factors": {"B": {"uniform": [0.8, 1.2]}}, "draws": 1, "seed": 0,
                 "quantile": 0.5, "validate_draws": 0, "validate_seed": 0},
}  # fmt: skip
TUNE_SCENARIO_SPACE = {
    "translational": {
        "first_point": {"low": 1, "high": 5},
        "point_spread": {"low": 1.0, "high": 2.0},
        "time_constant": {"low": 0.1, "high": 1.0},
        "sliding_time_constant": {"low": 0.1, "high": 1.0},
        "sigma_first_point": {"low": 1, "high": 5},
        "sigma_point_spread": {"low": 1.0, "high": 2.0},
        "sigma_time_constant": {"low": 0.1, "high": 1.0},
        "max_downward_force": {"low": 0.1, "high": 0.5},
    },
    "rotational": {
        "first_point": {"low": 1, "high": 5},
        "point_spread": {"low": 1.0, "high": 2.0},
        "time_constant": {"low": 0.1, "high": 1.0},
        "sliding_time_constant": {"low": 0.1, "high": 1.0},
        "sigma_first_point": {"low": 1, "high": 5},
        "sigma_point_spread": {"low": 1.0, "high": 2.0},
        "sigma_time_constant": {"low": 0.1, "high": 1.0},
    },
}


def _tune_library(doc: dict, folder: Path) -> bool:
    """Read the tune file and build its knobs: the design target's problem (a small design
    file), a scenario's loop knobs at the paper's dt (the scenario is not loaded)."""
    from rpfc.tuning.setup import build_problem, knobs_for, read_tune_file
    from rpfc.tuning.space import knobs_of

    try:
        declared, here, _ = read_tune_file(doc, folder)
        if declared.design is not None:
            knobs_for(declared, build_problem(declared, here))
        else:
            for loop in ("translational", "rotational"):
                space = getattr(declared.space, loop)
                if space is not None:
                    knobs_of(space, 0.01, prefix=f"{loop}.")
    except RpfcError:
        return False
    return True


@pytest.fixture(scope="module")
def tune_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tune")
    shutil.copy(EXAMPLES.parent / "double_integrator.toml", folder / "di.toml")
    return folder


def _tune_cases():
    schema = json_schema("tune")
    scen = copy.deepcopy(TUNE)
    scen.pop("design")
    scen.pop("mismatch")
    scen.update(scenario="paper-rpfc-condition2", objectives=["median_ise"],
                space=TUNE_SCENARIO_SPACE)  # fmt: skip
    out = []
    for path, value, ok, base in _cases(schema, [TUNE, scen]):
        if path[:2] == ("space", "max_downward_force"):
            continue  # a design file has no z force: refused whatever its bounds
        out.append((path, value, ok, base))
    return out


@pytest.mark.parametrize("case", _tune_cases(), ids=lambda c: f"{'.'.join(map(str, c[0]))}={c[1]}")
def test_tune_schema_bounds_equal_the_library(case, tune_folder):
    path, value, ok, base = case
    doc = _set(base, path, value)
    assert _valid("tune", doc) is ok
    assert _tune_library(doc, tune_folder) is ok
