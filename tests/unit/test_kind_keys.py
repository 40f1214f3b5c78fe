"""Each command and disturbance kind reads its own keys: a key its kind does not read,
given other than its default, is refused naming the key and the kind, by the library (file,
Python constructor, campaign key) and by the JSON Schema alike."""

from __future__ import annotations

import pytest

from rpfc.campaign.spec import apply_parameters
from rpfc.errors import CampaignError, ScenarioError
from rpfc.schema import json_schema
from rpfc.sim.commands import COMMAND_KEYS
from rpfc.sim.disturbances import DISTURBANCE_KEYS
from rpfc.sim.scenario import load_scenario, paper_scenario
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
    for name in cls.__pydantic_fields__
    if name != "kind"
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
    default = {section: {"kind": kind, name: cls.__pydantic_fields__[name].default}}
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
    defs = json_schema("scenario")["$defs"]
    assert defs["CommandSpec"]["x-keys-by-kind"] == {k: list(v) for k, v in COMMAND_KEYS.items()}
    assert defs["DisturbanceSpec"]["x-keys-by-kind"] == {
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
