"""Each command and disturbance kind reads its own keys: a key its kind does not read,
given other than its default, is refused naming the key and the kind, by the library (file,
Python constructor, campaign key) and by the JSON Schema alike."""

from __future__ import annotations

import pytest

from rpfc.campaign.spec import apply_parameters
from rpfc.errors import CampaignError, ScenarioError
from rpfc.schema import json_schema
from rpfc.sim.commands import COMMAND_COMPONENTS, COMMAND_KEYS
from rpfc.sim.disturbances import DISTURBANCE_COMPONENTS, DISTURBANCE_KEYS
from rpfc.sim.scenario import load_scenario, paper_scenario
from rpfc.sim.sections import COMMAND_SPECS, DISTURBANCE_SPECS, KEY_DEFAULTS
from rpfc.sim.specs import CommandSpec, DisturbanceSpec

jsonschema = pytest.importorskip("jsonschema")
SCHEMA = jsonschema.Draft202012Validator(json_schema("scenario"))

# a value other than the default of every key (the defaults: docs/files.md)
OTHER = {
    "amplitude": [1.0, -1.0, 0.5],
    "angular_frequency": 0.3,
    "start": 2.0,
    "force": [0.2, 0.0, 0.0],
    "moment": [0.0, 0.01, 0.0],
    "frame": "inertial",
}
SECTIONS = {
    "command": (CommandSpec, COMMAND_KEYS),
    "disturbance": (DisturbanceSpec, DISTURBANCE_KEYS),
}
CASES = [
    (section, kind, name)
    for section, (cls, reads) in SECTIONS.items()
    for kind in reads
    for name in KEY_DEFAULTS[section]
]


@pytest.mark.parametrize(("section", "kind", "name"), CASES)
def test_a_key_is_accepted_exactly_by_the_kinds_that_read_it(section, kind, name):
    cls, reads = SECTIONS[section]
    table = {section: {"kind": kind, name: OTHER[name]}}
    if name in reads[kind]:
        assert getattr(getattr(load_scenario(table), section), name) == (
            tuple(OTHER[name]) if isinstance(OTHER[name], list) else OTHER[name]
        )
        assert SCHEMA.is_valid(table)
        return
    with pytest.raises(
        ScenarioError, match=rf"^{section}\.{name} = .* not read by {section} kind {kind!r}"
    ):
        load_scenario(table)
    with pytest.raises(ScenarioError, match=rf"{section}\.{name} = .* kind {kind!r}"):
        cls(kind=kind, **{name: OTHER[name]})
    assert not SCHEMA.is_valid(table)
    # at its default the key is the same flight as the key left out: accepted by both
    default = {section: {"kind": kind, name: KEY_DEFAULTS[section][name]}}
    assert load_scenario(default) == load_scenario({section: {"kind": kind}})
    assert SCHEMA.is_valid(jsonschema_ready(default))


def jsonschema_ready(table):
    return {
        s: {k: list(v) if isinstance(v, tuple) else v for k, v in t.items()}
        for s, t in table.items()
    }


def test_a_table_without_kind_is_the_default_kind_in_the_schema_too():
    assert SCHEMA.is_valid({"command": {"angular_frequency": 0.3}})  # paper reads it
    assert not SCHEMA.is_valid({"command": {"start": 2.0}})  # paper does not
    with pytest.raises(
        ScenarioError, match=r"command\.start = 2\.0 is not read by command kind 'paper'"
    ):
        load_scenario({"command": {"start": 2.0}})


def test_the_schema_lists_the_keys_each_kind_reads():
    props = json_schema("scenario")["properties"]
    assert props["command"]["x-keys-by-kind"] == {k: list(v) for k, v in COMMAND_KEYS.items()}
    assert props["disturbance"]["x-keys-by-kind"] == {
        k: list(v) for k, v in DISTURBANCE_KEYS.items()
    }
    assert COMMAND_KEYS["step"] == ("amplitude", "start")
    assert DISTURBANCE_KEYS["constant"] == ("force", "moment", "frame")


def test_campaign_keys_follow_the_kind_of_the_run():
    base = paper_scenario("rpfc", 3)  # periodic disturbance, paper command
    s = apply_parameters(base, {"command.kind": "step", "command.start": 1.5})
    assert (s.command.kind, s.command.start) == ("step", 1.5)
    # the periodic base switched to a constant disturbance keeps its force and moment
    c = apply_parameters(base, {"disturbance.kind": "constant"})
    assert (c.disturbance.force, c.disturbance.moment) == (
        base.disturbance.force,
        base.disturbance.moment,
    )
    with pytest.raises(
        CampaignError, match=r"command\.start = 1\.5 is not read by command kind 'paper'"
    ):
        apply_parameters(base, {"command.start": 1.5})
    with pytest.raises(
        CampaignError, match=r"angular_frequency = 0\.5 is not read by .* 'constant'"
    ):
        apply_parameters(
            base, {"disturbance.kind": "constant", "disturbance.angular_frequency": 0.5}
        )


SPECS = {"command": COMMAND_SPECS, "disturbance": DISTURBANCE_SPECS}
COMPONENTS = {"command": COMMAND_COMPONENTS, "disturbance": DISTURBANCE_COMPONENTS}


@pytest.mark.parametrize("section", SPECS)
def test_one_class_per_kind_with_exactly_its_keys_and_the_components_defaults(section):
    reads = SECTIONS[section][1]
    for kind, cls in SPECS[section].items():
        fields = cls.__pydantic_fields__
        assert tuple(f for f in fields if f != "kind") == reads[kind]
        # one set of defaults: the kind's declaration and its component agree key by key
        component = COMPONENTS[section][kind]()
        for name in reads[kind]:
            assert fields[name].default == getattr(component, name), (kind, name)
        # the section validates a table of that kind into that class, built by the base too
        table = load_scenario({section: {"kind": kind}})
        assert type(getattr(table, section)) is cls
        assert type(SECTIONS[section][0](kind=kind)) is cls
        assert isinstance(cls(), SECTIONS[section][0])


def test_the_schema_is_a_oneof_with_a_discriminator_per_kind():
    props = json_schema("scenario")["properties"]
    for section, specs in SPECS.items():
        node = props[section]
        refs = [o["$ref"].rsplit("/", 1)[-1] for o in node["oneOf"]]
        assert refs == [c.__name__ for c in specs.values()]
        assert node["discriminator"]["propertyName"] == "kind"
        assert list(node["discriminator"]["mapping"]) == list(specs)
    # exactly one branch accepts each table: a wrong kind and a mixed table are refused
    assert SCHEMA.is_valid({"command": {"kind": "step", "start": 1.0}})
    assert not SCHEMA.is_valid({"command": {"kind": "circle"}})
    assert not SCHEMA.is_valid({"disturbance": {"kind": "none", "force": [1.0, 0.0, 0.0]}})
    assert SCHEMA.is_valid({"disturbance": {"force": [0.0, 0.0, 0.0]}})  # at its default


def test_every_shipped_scenario_is_valid_by_the_schema_and_reads_the_same():
    import tomllib
    from pathlib import Path

    root = Path(__file__).parents[2]
    files = sorted((root / "scenarios").glob("*.toml"))
    files += sorted((root / "examples").rglob("*.toml"))
    checked = 0
    for path in files:
        table = tomllib.loads(path.read_text())
        if not {"command", "disturbance", "controller", "simulation"} & set(table):
            continue  # a design, campaign or tune file
        if "plant" in table or "base" in table:
            continue
        errors = [e.message for e in SCHEMA.iter_errors(table)]
        assert not errors, (path.name, errors[:2])
        s = load_scenario(path)
        assert load_scenario(s.to_dict()) == s
        checked += 1
    assert checked >= 14


def test_a_campaign_sweeps_a_key_of_the_base_kind_and_a_new_kind_rebuilds_the_section():
    base = paper_scenario("pfc", 1)
    for amplitude in ([1.0, 1.0, 1.0], [3.0, 0.0, 2.0]):
        s = apply_parameters(base, {"command.amplitude": amplitude})
        assert s.command == CommandSpec(kind="paper", amplitude=tuple(amplitude))
        assert s.command.angular_frequency == base.command.angular_frequency
    # paper -> step keeps the amplitude (step reads it), leaves angular_frequency behind
    moved = apply_parameters(base, {"command.amplitude": [1.0, 0.0, -1.0]})
    step = apply_parameters(moved, {"command.kind": "step"})
    assert step.command == CommandSpec(kind="step", amplitude=(1.0, 0.0, -1.0))
    assert not hasattr(step.command, "angular_frequency")
    hover = apply_parameters(step, {"command.kind": "hover"})
    assert hover.command == CommandSpec(kind="hover")
    assert hover.command.keys == ()
    # a periodic disturbance switched to none, and a condition over another kind's base
    d = apply_parameters(paper_scenario("pfc", 3), {"disturbance.kind": "none"})
    assert d.disturbance == DisturbanceSpec()
    c2 = apply_parameters(paper_scenario("pfc", 3), {"condition": 2})
    assert c2.disturbance == paper_scenario("pfc", 2).disturbance


def test_the_python_constructor_takes_the_kind_then_its_own_keys_in_order():
    d = DisturbanceSpec("periodic", (1.0, 0.0, 0.0), (0.0, 0.0, 0.1), 0.5)
    assert (d.force, d.moment, d.angular_frequency, d.frame) == (
        (1.0, 0.0, 0.0),
        (0.0, 0.0, 0.1),
        0.5,
        "body",
    )
    with pytest.raises(ScenarioError, match=r"kind 'none' takes at most 0 values"):
        DisturbanceSpec("none", (1.0, 0.0, 0.0))
    with pytest.raises(ScenarioError, match=r"^command\.amplitude\[2\] must be a number"):
        CommandSpec(kind="hover", amplitude=[1.0, 2.0, "x"])  # the value first, then the kind
