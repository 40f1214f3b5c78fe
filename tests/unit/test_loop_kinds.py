"""Each controller kind's loop reads its own keys: ``[controller.<loop>]`` is validated as
the class of the loop's kind (its own ``kind``, else the ``[controller] kind``); a key that
kind does not read, given other than the loop's preset, is refused naming the key and the
kind, by the library (file, Python constructor, campaign key) and the JSON Schema alike."""

from __future__ import annotations

import dataclasses

import pytest

from rpfc.campaign.spec import apply_parameters
from rpfc.errors import CampaignError, ScenarioError
from rpfc.quadrotor.models import translational_model
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.schema import json_schema
from rpfc.sim.kinds import CONTROLLER_KINDS
from rpfc.sim.loops import (
    LOOP_KEYS_BY_KIND,
    LOOP_PRESETS,
    LOOP_SPECS,
    ControllerSpec,
    LoopSettings,
    MPCLoop,
    PFCLoop,
    RPFCLoop,
)
from rpfc.sim.scenario import load_scenario, paper_scenario

jsonschema = pytest.importorskip("jsonschema")
SCHEMA = jsonschema.Draft202012Validator(json_schema("scenario"))
LOOPS = ("translational", "rotational")

# a value other than both loops' preset of every key (the presets: docs/files.md)
OTHER = {
    "coincidence_points": [30, 40, 60],
    "time_constant": 0.3,
    "switching_matrix": [[2.0, 0, 0, 5.0, 0, 0], [0, 2.0, 0, 0, 5.0, 0], [0, 0, 2.0, 0, 0, 5.0]],
    "sigma_coincidence_points": [40, 50, 70],
    "sigma_time_constant": 0.7,
    "sigma_reference": "decay",
    "input_limits": [[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]],
    "anti_windup": "backcalc",
    "horizon": 7,
    "input_weight": 0.5,
    "input_bound": 3.0,
    "input_weight_fraction": 0.25,
    "reaching_rate": 4.0,
    "switching_gain": 7.0,
    "boundary_layer": 0.3,
}
ALL_KEYS = sorted({k for keys in LOOP_KEYS_BY_KIND.values() for k in keys})


def _tupled(v):
    return tuple(map(_tupled, v)) if isinstance(v, list) else v


def _listed(v):
    return list(map(_listed, v)) if isinstance(v, tuple) else v


def test_other_covers_every_loop_key_and_differs_from_both_presets():
    assert set(OTHER) == set(ALL_KEYS)
    for loop in LOOPS:
        for name, value in OTHER.items():
            assert _tupled(value) != LOOP_PRESETS[loop][name], (loop, name)


@pytest.mark.parametrize("kind", CONTROLLER_KINDS)
@pytest.mark.parametrize("name", ALL_KEYS)
def test_a_loop_key_is_accepted_exactly_by_the_kinds_that_read_it(kind, name):
    loop = "translational"
    table = {"controller": {"kind": kind, loop: {name: OTHER[name]}}}
    if name in LOOP_KEYS_BY_KIND[kind]:
        settings = getattr(load_scenario(table).controller, loop)
        assert type(settings) is LOOP_SPECS[kind]
        assert getattr(settings, name) == _tupled(OTHER[name])
        assert SCHEMA.is_valid(table)
        return
    with pytest.raises(
        ScenarioError,
        match=rf"^controller\.{loop}\.{name} = .* is not read by controller kind {kind!r}",
    ):
        load_scenario(table)
    assert not SCHEMA.is_valid(table)
    # the loop's own kind wins over the controller's: a kind that reads the key takes it
    taker = next(k for k, keys in LOOP_KEYS_BY_KIND.items() if name in keys)
    own = {"controller": {"kind": kind, loop: {"kind": taker, name: OTHER[name]}}}
    assert getattr(getattr(load_scenario(own).controller, loop), name) == _tupled(OTHER[name])
    assert SCHEMA.is_valid(own)
    # at the loop's preset the key is the same flight as the key left out: accepted by both
    preset = LOOP_PRESETS[loop][name]
    if preset is not None:
        at = {"controller": {"kind": kind, loop: {name: preset}}}
        assert load_scenario(at) == load_scenario({"controller": {"kind": kind}})
        assert SCHEMA.is_valid({"controller": {"kind": kind, loop: {name: _listed(preset)}}})


def test_one_class_per_kind_with_exactly_its_keys_and_one_default_per_key():
    assert tuple(LOOP_SPECS) == CONTROLLER_KINDS
    defaults: dict[str, object] = {}
    for kind, cls in LOOP_SPECS.items():
        fields = cls.__pydantic_fields__
        assert tuple(f for f in fields if f != "kind") == LOOP_KEYS_BY_KIND[kind]
        for name in LOOP_KEYS_BY_KIND[kind]:
            info = fields[name]
            value = info.default_factory() if info.default_factory else info.default
            assert defaults.setdefault(name, value) == value, (kind, name)
        for loop in LOOPS:
            c = ControllerSpec(kind=kind)
            assert type(getattr(c, loop)) is cls
            assert isinstance(getattr(c, loop), LoopSettings)
        assert c.translational == LoopSettings.paper_translational(kind)
        assert c.rotational == LoopSettings.paper_rotational(kind)
        assert type(LoopSettings((80, 90, 150), 0.2, kind=kind)) is cls


def test_the_paper_tables_are_the_presets():
    t, r = ControllerSpec().translational, ControllerSpec().rotational
    assert (t.coincidence_points, t.time_constant) == ((80, 90, 150), 0.2)  # Table 2
    assert (t.sigma_coincidence_points, t.sigma_time_constant) == ((100, 110, 200), 0.5)
    assert (r.coincidence_points, r.time_constant) == ((15, 20, 100), 0.05)  # Table 3
    assert (r.sigma_coincidence_points, r.sigma_time_constant) == ((15, 20, 100), 0.2)
    assert ControllerSpec(kind="pid").translational.input_bound is None  # 0.5 M g
    assert ControllerSpec(kind="ismc").rotational.switching_gain == 100.0


def test_switching_the_controller_kind_keeps_the_keys_both_kinds_read():
    c = ControllerSpec(kind="rpfc", translational={"time_constant": 0.3, "anti_windup": "applied"})
    pfc = dataclasses.replace(c, kind="pfc")
    assert type(pfc.translational) is PFCLoop
    assert pfc.translational.time_constant == 0.3
    assert not hasattr(pfc.translational, "anti_windup")
    mpc = dataclasses.replace(pfc, kind="mpc")
    assert type(mpc.translational) is MPCLoop
    assert (mpc.translational.time_constant, mpc.translational.horizon) == (0.3, 20)
    assert mpc.translational.input_bound is None  # the translational preset, not inf
    back = dataclasses.replace(mpc, kind="rpfc")
    assert back.translational == RPFCLoop((80, 90, 150), 0.3)  # anti_windup left behind
    # a loop with its own kind keeps it when the controller's kind changes
    own = ControllerSpec(kind="rpfc", rotational={"kind": "pfc"})
    assert type(dataclasses.replace(own, kind="mpc").rotational) is PFCLoop


def test_the_python_constructor_refuses_a_key_of_another_kind():
    with pytest.raises(ScenarioError, match=r"^loop\.horizon = 5 is not read by .* 'pfc'"):
        LoopSettings((80, 90, 150), 0.2, kind="pfc", horizon=5)
    with pytest.raises(ScenarioError, match=r"unknown key loop\.horizon"):
        PFCLoop((80, 90, 150), 0.2, horizon=5)
    with pytest.raises(ScenarioError, match=r"controller\.translational\.kind must be one of"):
        ControllerSpec(translational={"kind": "lqr"})
    model = translational_model(QuadrotorParams(), 0.01)
    with pytest.raises(ScenarioError, match=r"design a pfc loop, not 'rpfc'"):
        PFCLoop((80, 90, 150), 0.2).design(model, "rpfc", "translational")


def test_campaign_keys_follow_the_kind_of_the_run():
    base = paper_scenario("rpfc", 1)
    s = apply_parameters(
        base, {"controller.kind": "pfc", "controller.translational.time_constant": 0.3}
    )
    assert type(s.controller.translational) is PFCLoop
    assert s.controller.translational.time_constant == 0.3
    m = apply_parameters(base, {"controller.rotational.kind": "mpc"})
    assert type(m.controller.rotational) is MPCLoop
    assert m.controller.rotational.time_constant == base.controller.rotational.time_constant
    with pytest.raises(CampaignError, match=r"controller\.translational\.horizon"):
        apply_parameters(base, {"controller.translational.horizon": 5})


def test_the_schema_lists_each_loops_kinds_and_rules():
    ctl = json_schema("scenario")["$defs"]["ControllerSpec"]
    for loop in LOOPS:
        node = ctl["properties"][loop]
        assert node["x-keys-by-kind"] == {k: list(v) for k, v in LOOP_KEYS_BY_KIND.items()}
        assert len(node["anyOf"]) == len(CONTROLLER_KINDS)
    assert len(ctl["allOf"]) == len(CONTROLLER_KINDS)
    # the default controller kind (rpfc) reads the sigma keys; a loop of kind pfc does not
    assert SCHEMA.is_valid({"controller": {"translational": {"sigma_time_constant": 0.7}}})
    assert not SCHEMA.is_valid(
        {"controller": {"translational": {"kind": "pfc", "sigma_time_constant": 0.7}}}
    )
