"""The declared schemas: JSON Schema of each file kind checked by the independent
``jsonschema`` package against every shipped file and hostile inputs, agreement between the
library validator and the JSON Schema, the generated key reference, strict Python
construction and the input bound that follows the vehicle's mass."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import tomllib
from pathlib import Path

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rpfc import DesignError, ScenarioError
from rpfc.campaign import apply_parameters
from rpfc.cli import main
from rpfc.designfile import validate_design
from rpfc.quadrotor.models import translational_model
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.schema import KINDS, markdown_reference
from rpfc.schema.campaign import validate_campaign
from rpfc.sim.scenario import (
    LoopSettings,
    SimulationSettings,
    load_scenario,
    paper_scenario,
    parse_preset_name,
)

ROOT = Path(__file__).resolve().parents[2]


def printed_schema(kind: str, capsys: pytest.CaptureFixture[str]) -> dict:
    assert main(["schema", kind]) == 0
    return json.loads(capsys.readouterr().out)


_VALIDATORS: dict[str, jsonschema.Draft202012Validator] = {}


def validator(kind: str, capsys) -> jsonschema.Draft202012Validator:
    """The validator of what ``rpfc schema KIND`` prints (printed once per kind)."""
    if kind not in _VALIDATORS:
        schema = printed_schema(kind, capsys)
        jsonschema.Draft202012Validator.check_schema(schema)
        _VALIDATORS[kind] = jsonschema.Draft202012Validator(schema)
    return _VALIDATORS[kind]


def toml(path: Path) -> dict:
    return tomllib.loads(path.read_text())


EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))
SCENARIO_FILES = sorted((ROOT / "scenarios").glob("*.toml")) + [
    p for p in EXAMPLES if "plant" not in toml(p)
]
DESIGN_FILES = [p for p in EXAMPLES if "plant" in toml(p)]
CAMPAIGN_FILES = sorted((ROOT / "campaigns").glob("*.toml"))


def test_every_shipped_file_is_valid_under_its_schema(capsys):
    assert len(SCENARIO_FILES) >= 13
    assert DESIGN_FILES
    assert len(CAMPAIGN_FILES) == 7
    for kind, files in (
        ("scenario", SCENARIO_FILES),
        ("design", DESIGN_FILES),
        ("campaign", CAMPAIGN_FILES),
    ):
        v = validator(kind, capsys)
        for path in files:
            errors = [e.message for e in v.iter_errors(toml(path))]
            assert errors == [], (path.name, errors)


GOOD_SCENARIO = {
    "simulation": {"duration": 1.0, "dt": 0.01},
    "vehicle": {"mass": 0.6, "inertia": [0.01, 0.01, 0.02]},
    "controller": {"kind": "pfc", "translational": {"time_constant": 0.3}},
    "wind": {"gusts": [{"start": 1.0, "length": 2.0, "amplitude": [1, 0, 0]}]},
}
GOOD_DESIGN = toml(ROOT / "examples" / "double_integrator.toml")
GOOD_CAMPAIGN = {
    "base": "paper-rpfc-condition1",
    "grid": {"controller.kind": ["pfc"]},
    "random": {"draws": 2, "mismatch.mass": {"uniform": [0.9, 1.1]}},
}


def changed(data: dict, dotted: str | tuple[str, ...], value) -> dict:
    out = copy.deepcopy(data)
    *parents, last = dotted.split(".") if isinstance(dotted, str) else dotted
    node = out
    for part in parents:
        node = node[int(part)] if part.isdigit() else node[part]
    node[last] = value
    return out


def misspelt(data: dict, dotted: str) -> dict:
    out = copy.deepcopy(data)
    *parents, last = dotted.split(".")
    node = out
    for part in parents:
        node = node[part]
    node[last + "x"] = node.pop(last)
    return out


# (kind, hostile input) — each must be refused by the JSON Schema AND the library.
HOSTILE = [
    ("scenario", misspelt(GOOD_SCENARIO, "vehicle.mass")),
    ("scenario", changed(GOOD_SCENARIO, "simulation.dt", True)),
    ("scenario", changed(GOOD_SCENARIO, "simulation.dt", "0.01")),
    ("scenario", changed(GOOD_SCENARIO, "vehicle.inertia", [0.01, 0.01])),
    ("scenario", changed(GOOD_SCENARIO, "vehicle.mass", -1.0)),
    ("scenario", changed(GOOD_SCENARIO, "controller.kind", "lqr")),
    ("scenario", changed(GOOD_SCENARIO, "controller.translational.coincidence_points", [1.5])),
    ("scenario", changed(GOOD_SCENARIO, "controller.rotational", {"switching_matrix": [[1.0]]})),
    ("scenario", changed(GOOD_SCENARIO, "limits", {"attitude_singular": 90})),
    ("scenario", changed(GOOD_SCENARIO, "wind.gusts", [{"start": 1.0, "amplitude": [1, 0, 0]}])),
    # (JSON Schema's "integer" admits 2.0, which the library, as TOML, keeps a float)
    ("scenario", changed(GOOD_SCENARIO, "condition", 2.5)),
    ("design", misspelt(GOOD_DESIGN, "plant.dt")),
    ("design", changed(GOOD_DESIGN, "controller.time_constant", False)),
    ("design", changed(GOOD_DESIGN, "controller.kind", "mpc")),
    ("design", changed(GOOD_DESIGN, "controller.switching_matrix", {"method": "magic"})),
    ("design", changed(GOOD_DESIGN, "plant.dt", 0.0)),
    ("campaign", misspelt(GOOD_CAMPAIGN, "grid")),
    ("campaign", changed(GOOD_CAMPAIGN, "seed", True)),
    ("campaign", changed(GOOD_CAMPAIGN, "grid", {"vehicle.mas": [1.0]})),
    ("campaign", changed(GOOD_CAMPAIGN, ("random", "mismatch.mass"), {"uniform": [0.9]})),
    ("campaign", changed(GOOD_CAMPAIGN, ("random", "mismatch.mass"), {"gauss": [1, 2]})),
    ("campaign", changed(GOOD_CAMPAIGN, "random.draws", 0)),
]
GOOD = [
    ("scenario", GOOD_SCENARIO),
    ("scenario", {}),
    ("design", GOOD_DESIGN),
    ("campaign", GOOD_CAMPAIGN),
    ("scenario", changed(GOOD_SCENARIO, "vehicle.mass", 1)),
    ("scenario", {"actuators": {"omega_max": math.inf}}),
]


def library_accepts(kind: str, data: dict) -> bool:
    check = {"scenario": load_scenario, "design": validate_design, "campaign": validate_campaign}[
        kind
    ]
    try:
        check(data)
    except (ScenarioError, DesignError):
        return False
    except Exception as exc:  # a raw pydantic error must never escape
        pytest.fail(f"{kind}: {type(exc).__name__} escaped: {exc}")
    return True


@pytest.mark.parametrize(("kind", "data"), HOSTILE + GOOD)
def test_library_and_json_schema_agree(kind, data, capsys):
    schema_ok = validator(kind, capsys).is_valid(data)
    assert schema_ok == library_accepts(kind, data)
    assert schema_ok == ((kind, data) in GOOD)


def test_schema_command_refuses_an_unknown_kind(capsys):
    assert main(["schema", "scenery"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "scenario, design, campaign" in err
    assert "'scenery'" in err
    assert set(KINDS) == {"scenario", "design", "campaign", "tune"}


def test_committed_key_reference_is_the_generated_one(capsys):
    text = (ROOT / "docs" / "files.md").read_text()
    assert text == markdown_reference()
    assert main(["schema", "--markdown"]) == 0
    assert capsys.readouterr().out == text
    for key in (
        "`time_constant`",
        "`omega_max`",
        "`input_weight_fraction`",
        "`draws`",
        "`sigma_reference`",
        "`[[wind.gusts]]`",
    ):
        assert key in text


@pytest.mark.parametrize("kind", KINDS)
def test_markdown_of_one_kind_is_that_kind_only(kind, capsys):
    assert main(["schema", kind, "--markdown"]) == 0
    out = capsys.readouterr().out
    sections = [ln for ln in out.splitlines() if ln.startswith("## ")]
    assert sections == [f"## {kind.capitalize()} files"]
    assert out.splitlines()[0] == f"# File keys: {kind} files"
    whole = markdown_reference()
    start = whole.index(sections[0])
    end = whole.find("\n## ", start + 1)
    assert whole[start : None if end < 0 else end].strip() in out


def test_schema_help_lists_every_registered_kind(capsys):
    with pytest.raises(SystemExit):
        main(["schema", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "the file kind: " + ", ".join(KINDS) in out
    assert "tune" in KINDS


def test_schema_without_kind_or_markdown_says_what_to_give(capsys):
    assert main(["schema"]) == 2
    err = capsys.readouterr().err
    assert "give a file kind (scenario, design, campaign, tune) or --markdown" in err


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: SimulationSettings(dt=True), r"simulation\.dt must be a number \(s\), got True"),
        (lambda: SimulationSettings(integrator="rk45"), "simulation.integrator must be one of"),
        (lambda: QuadrotorParams(mass="0.5"), r"vehicle\.mass must be a number \(kg\)"),
        (lambda: LoopSettings((80, 90, 150), True), r"loop\.time_constant must be a number"),
        (
            lambda: LoopSettings((80, 90.0, 150), 0.2),
            r"loop\.coincidence_points\[1\] must be an "
            "integer",
        ),
        (
            lambda: dataclasses.replace(SimulationSettings(), duration=False),
            "simulation.duration must be a number",
        ),
        (lambda: paper_scenario("pfc", 1).replace(condition="1"), "condition must be an integer"),
    ],
)
def test_python_construction_is_as_strict_as_the_file(make, match):
    with pytest.raises(ScenarioError, match=match):
        make()


def test_declared_sections_stay_frozen_and_hashable():
    loop = LoopSettings.paper_translational()
    assert hash(loop) == hash(LoopSettings.paper_translational())
    assert {QuadrotorParams(): 1}[QuadrotorParams(mass=0.5)] == 1
    with pytest.raises(dataclasses.FrozenInstanceError):
        loop.time_constant = 1.0  # type: ignore[misc]
    assert dataclasses.replace(loop, time_constant=1).time_constant == 1.0


def test_preset_names():
    assert parse_preset_name("paper-rpfc-condition2-as-printed") == ("rpfc", 2, "as-printed")
    assert parse_preset_name("paper-pfc-condition3") == ("pfc", 3, "paper")
    for bad in ("paper-rpfc", "paper-rpfc-cond2", "paper-rpfc-condition2-printed", "x-a-b"):
        with pytest.raises(ScenarioError, match="preset"):
            parse_preset_name(bad)


def test_translational_bound_is_half_the_weight_of_the_vehicle():
    g = 9.80665
    loop = LoopSettings.paper_translational("pid")
    assert loop.input_bound is None
    assert loop.bound(0.5 * g) == 0.5 * 0.5 * g  # the former constant, bit for bit
    assert LoopSettings.paper_rotational("mpc").bound(None) == math.inf
    model = translational_model(QuadrotorParams(), 0.01)
    with pytest.raises(ScenarioError, match="weight"):
        LoopSettings.paper_translational().as_kind("pid", "translational").design(
            model, "pid", "translational"
        )


def test_varying_the_mass_scales_the_bound():
    base = paper_scenario("pid", 1)
    bounds = []
    for m in (0.5, 1.0, 2.0):
        fc = apply_parameters(base, {"vehicle.mass": m}).flight_controller()
        bounds.append(fc.translational.u_max.tolist())
        assert fc.translational.u_min.tolist() == [-b for b in bounds[-1]]
    g = 9.80665
    assert bounds == [[0.5 * m * g] * 3 for m in (0.5, 1.0, 2.0)]
    # an explicit bound in the scenario wins over the weight fraction
    s = apply_parameters(base, {"vehicle.mass": 2.0, "controller.translational.input_bound": 3.0})
    assert s.flight_controller().translational.u_max.tolist() == [3.0] * 3


# Keys whose checks involve another key (made by rpfc, not expressible in JSON Schema).
CROSS_KEY = {
    "simulation.duration",
    "simulation.dt",
    "actuators.omega_min",
    "actuators.omega_max",
    "wind.turbulence",
    "wind.airspeed",
    "wind.w20",
}
# Values: JSON has no inf/nan and JSON Schema's "integer" admits 2.0, so those are left out.
HOSTILE_VALUES = [
    True,
    False,
    "x",
    "",
    -1.5,
    0,
    0.5,
    3,
    [1.5, 2.5],
    [1, 2, 3],
    [[1.0] * 6] * 3,
    {},
    {"a": 1},
]


def leaves(data: dict, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out = []
    for k, v in data.items():
        if isinstance(v, dict) and v:
            out += leaves(v, (*prefix, k))
        else:
            out.append((*prefix, k))
    return out


SCENARIO_LEAVES = [
    p for p in leaves(paper_scenario("rpfc", 2).to_dict()) if ".".join(p) not in CROSS_KEY
]


@settings(
    max_examples=400, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(path=st.sampled_from(SCENARIO_LEAVES), value=st.sampled_from(HOSTILE_VALUES))
def test_library_and_json_schema_agree_on_any_one_key_change(path, value, capsys):
    data = changed(paper_scenario("rpfc", 2).to_dict(), path, value)
    assert validator("scenario", capsys).is_valid(data) == library_accepts("scenario", data)
