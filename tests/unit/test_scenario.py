"""Scenario files, presets, commands, disturbances."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import rpfc
from rpfc import ScenarioError, load_scenario, paper_scenario
from rpfc.sim import (
    AsPrintedCommand,
    ConstantDisturbance,
    PaperCommand,
    PeriodicDisturbance,
    scenario_to_toml,
)
from rpfc.sim.scenario import parse_preset_name

ROOT = Path(__file__).resolve().parents[2]


def test_paper_command_closed_form():
    t = np.array([0.0, 25.0, 50.0])
    zc = PaperCommand()(t)
    assert_allclose(zc[:, 0], [0.0, 2.5, 0.0], atol=1e-12)
    assert_allclose(zc[:, 1], [0.0, 2.5, 5.0], atol=1e-12)
    assert_allclose(zc[:, 2], -2.0)


def test_as_printed_command_starts_with_a_step():
    zc = AsPrintedCommand()(np.array([0.0]))
    assert_allclose(zc, [[0.0, 2.5, 2.0]])


def test_disturbance_conditions_table4_fitted_signs():
    d2 = paper_scenario("pfc", 2).disturbance.build()
    f, m = d2(np.array([0.0, 7.0]))
    assert_allclose(f, [[0.5, -0.5, 0.5]] * 2)
    assert_allclose(m, [[0.07, 0.07, -0.07]] * 2)
    d3 = paper_scenario("rpfc", 3).disturbance.build()
    assert isinstance(d3, PeriodicDisturbance)
    t = np.array([2.5])  # a quarter period of w_d = 2 pi / 10
    f, m = d3(t)
    assert_allclose(f, 0.0, atol=1e-12)
    assert_allclose(m, [[0.07, 0.07, -0.07]])
    assert d3.angular_frequency == pytest.approx(2 * math.pi / 10)


def test_condition1_has_no_disturbance():
    f, m = paper_scenario("rpfc", 1).disturbance.build()(np.linspace(0, 100, 11))
    assert not f.any()
    assert not m.any()


def test_as_printed_disturbance_variant():
    s = paper_scenario("pfc", 3, "as-printed-disturbance")
    assert s.disturbance.force == (0.5, 0.5, 0.5)
    assert s.disturbance.moment == (0.07, 0.07, 0.07)
    assert s.disturbance.angular_frequency == pytest.approx(2 * math.pi / 3)


def test_defaults_are_tables_1_to_3():
    s = paper_scenario("rpfc", 1)
    assert s.simulation.samples == 10001
    assert s.vehicle == rpfc.QuadrotorParams(0.5, 0.2, (0.008, 0.009, 0.015), 5e-6, 5e-7, 0.02)
    tr, ro = s.controller.translational, s.controller.rotational
    assert (tr.coincidence_points, tr.sigma_coincidence_points) == ((80, 90, 150), (100, 110, 200))
    assert (tr.time_constant, tr.sigma_time_constant) == (0.2, 0.5)
    assert (ro.coincidence_points, ro.sigma_coincidence_points) == ((15, 20, 100), (15, 20, 100))
    assert (ro.time_constant, ro.sigma_time_constant) == (0.05, 0.2)
    S = np.hstack([np.eye(3), 10 * np.eye(3)])
    assert_allclose(tr.switching_matrix, S)
    assert tr.sigma_reference == ro.sigma_reference == "zero"


@pytest.mark.parametrize(
    "path", sorted((ROOT / "scenarios").glob("paper-*.toml")), ids=lambda p: p.stem
)
def test_shipped_scenario_files_equal_presets(path):
    ctrl, cond, variant = parse_preset_name(path.stem)  # paper-<ctrl>-condition<k>[-variant]
    assert load_scenario(path) == paper_scenario(ctrl, cond, variant)
    assert load_scenario(path.stem) == load_scenario(path)


def test_toml_round_trip():
    s = paper_scenario("rpfc", 3, "as-printed")
    assert load_scenario(tomllib.loads(scenario_to_toml(s))) == s


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"simulaton": {}}, "unknown key simulaton"),
        ({"vehicle": {"mas": 1.0}}, "unknown key vehicle.mas; allowed keys in \\[vehicle\\]"),
        ({"vehicle": {"inertia": [1, 2]}}, "vehicle.inertia must have 3 entries"),
        ({"vehicle": {"mass": "heavy"}}, "vehicle.mass must be a number"),
        ({"command": {"kind": "circle"}}, "command.kind must be one of 'paper', 'as-printed'"),
        ({"command": {"amplitude": 2.0}}, "command.amplitude must be a list of 3"),
        ({"disturbance": {"kind": "gust"}}, "disturbance.kind must be one of 'none'"),
        ({"disturbance": {"force": [1, 2, "x"]}}, "disturbance.force\\[2\\] must be a number"),
        ({"simulation": {"integrator": "rk45"}}, "simulation.integrator must be one of"),
        ({"simulation": {"dt": 0.0}}, r"simulation.dt must be positive \(s\), got 0.0"),
        ({"simulation": {"dt": True}}, r"simulation.dt must be a number \(s\), got True"),
        ({"mismatch": {"mass": "1.1"}}, "mismatch.mass must be a number, got .1.1."),
        ({"simulation": {"duration": 1.005, "dt": 0.01}}, "whole number of dt"),
        ({"controller": {"kind": "lqr"}}, "controller.kind must be one of 'pfc', 'rpfc', 'mpc'"),
        (
            {"controller": {"translational": {"coincidence_points": [1.5, 2]}}},
            "controller.translational.coincidence_points\\[0\\] must be an integer",
        ),
        (
            {"controller": {"rotational": {"switching_matrix": [[1, 0]]}}},
            "controller.rotational.switching_matrix must be a 3 x 6 matrix",
        ),
        (
            {"controller": {"rotational": {"sigma_reference": "half"}}},
            "controller.rotational.sigma_reference must be one of 'decay', 'printed', 'zero'",
        ),
        (
            {"controller": {"translational": {"timeconstant": 1}}},
            "unknown key controller.translational.timeconstant",
        ),
        ({"condition": "two"}, "condition must be an integer"),
    ],
)
def test_scenario_errors_name_the_key(data, match):
    with pytest.raises(ScenarioError, match=match):
        load_scenario(data)


def test_design_errors_are_reported_with_the_loop():
    s = load_scenario({"controller": {"translational": {"coincidence_points": [90, 80, 150]}}})
    with pytest.raises(
        ScenarioError,
        match=r"controller\.translational: coincidence_points "
        "must be strictly increasing",
    ):
        s.flight_controller()


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(ScenarioError, match="scenario file not found"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[simulation\n")
    with pytest.raises(ScenarioError, match="is not valid TOML"):
        load_scenario(bad)


def test_paper_scenario_arguments_checked():
    with pytest.raises(ScenarioError, match="condition must be 1, 2 or 3"):
        paper_scenario("pfc", 4)
    with pytest.raises(ScenarioError, match="controller must be 'pfc' or 'rpfc'"):
        paper_scenario("lqr", 1)
    with pytest.raises(ScenarioError, match="variant must be one of"):
        paper_scenario("pfc", 1, "printed")


def test_constant_disturbance_is_user_component():
    f, m = ConstantDisturbance((1.0, 2.0, 3.0))(np.zeros(4))
    assert f.shape == (4, 3)
    assert not m.any()
