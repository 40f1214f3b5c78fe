"""The cascade's limits: the force limit keeps the tilt and the thrust within bounds, the
priority mixer keeps the rotors within their range, roll/pitch before yaw."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpfc.quadrotor.cascade import attitude_command, rotor_forces
from rpfc.quadrotor.limits import gave_up, limit_force_into, priority_mixer_into
from rpfc.quadrotor.params import QuadrotorParams

PAR = QuadrotorParams()
P = PAR.as_vector()
MG = PAR.mass * PAR.gravity
FULL = 4 * PAR.lift_coefficient * 700.0**2  # 9.8 N at 700 rad/s

force = st.tuples(*(st.floats(-50, 50) for _ in range(3)))


@settings(max_examples=200, deadline=None)
@given(f=force, tilt_deg=st.floats(5, 80))
def test_force_limit_bounds_tilt_and_thrust(f, tilt_deg):
    out = np.empty(3)
    tilt = math.radians(tilt_deg)
    limit_force_into(np.array(f), P, tilt, 0.12 * FULL, 0.75 * FULL, out)
    eta, Fz = attitude_command(out, P)
    assert Fz <= 0.75 * FULL * (1 + 1e-12)
    vertical = MG - out[2]  # the upward thrust component, N
    assert vertical >= 0.12 * FULL * (1 - 1e-12)
    assert abs(eta[0]) <= tilt + 1e-12  # (83)
    assert abs(eta[1]) <= tilt + 1e-12  # (84)


def test_force_limit_leaves_a_feasible_force_exactly():
    f = np.array([0.3, -0.2, -0.5])
    out = np.empty(3)
    limit_force_into(f, P, math.radians(45), 0.12 * FULL, 0.75 * FULL, out)
    assert out.tolist() == f.tolist()  # bit for bit, so the loops see no change


def test_force_limit_by_hand():
    # f_x = 10 N at hover: |f_x| <= M g tan 45 deg = M g, thrust sqrt(2) M g < 7.35 N
    out = np.empty(3)
    limit_force_into(np.array([10.0, 0.0, 0.0]), P, math.radians(45), 0.0, 0.75 * FULL, out)
    assert out[0] == pytest.approx(MG, rel=1e-12)
    assert out[1] == 0.0
    assert out[2] == 0.0
    # a downward demand is held at the least thrust (rotors only push up)
    limit_force_into(np.array([0.0, 0.0, 20.0]), P, math.radians(45), 1.0, 0.75 * FULL, out)
    assert MG - out[2] == pytest.approx(1.0, rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(
    thrust=st.floats(0.5, 12.0),
    moment=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
)
def test_priority_mixer_stays_in_range_and_reports_what_the_rotors_give(thrust, moment):
    w, applied = np.empty(4), np.empty(3)
    priority_mixer_into(thrust, np.array(moment), P, 100.0, 700.0, w, applied)
    assert np.all(w >= 100.0 * (1 - 1e-12))
    assert np.all(w <= 700.0 * (1 + 1e-12))
    _, given = rotor_forces(w, P)
    np.testing.assert_allclose(given, applied, rtol=1e-9, atol=1e-12)


def test_priority_mixer_gives_up_yaw_before_roll():
    # at hover, a roll moment of 0.2 N m fits; a yaw moment of 1 N m does not
    w, applied = np.empty(4), np.empty(3)
    moment = np.array([0.2, 0.0, 1.0])
    priority_mixer_into(MG, moment, P, 100.0, 700.0, w, applied)
    assert applied[0] == 0.2  # roll kept exactly
    assert applied[1] == 0.0
    assert 0.0 < applied[2] < 1.0  # yaw partly given up
    assert gave_up(moment, applied)
    # a command that fits is applied exactly
    moment = np.array([0.05, -0.05, 0.01])
    up = priority_mixer_into(MG, moment, P, 100.0, 700.0, w, applied)
    assert applied.tolist() == moment.tolist()
    assert up == 0.0
    assert not gave_up(moment, applied)


def _table(**controller):
    import rpfc

    d = rpfc.paper_scenario("rpfc", 2).to_dict()
    d["controller"].update(controller)
    return d


def test_scenario_keys_are_validated_and_named():
    import rpfc
    from rpfc.errors import ScenarioError

    d = _table(translational={"anti_windup": "clamp"})
    with pytest.raises(ScenarioError, match="anti_windup"):
        rpfc.load_scenario(d)
    d = _table(translational={"input_limits": [[-1.0, -1.0], [1.0, 1.0, 1.0]]})
    with pytest.raises(ScenarioError, match="input_limits"):
        rpfc.load_scenario(d)
    d = _table(kind="pid", translational={"input_limits": [[-1.0] * 3, [1.0] * 3]})
    with pytest.raises(  # a PFC/RPFC key: the pid loop does not read it
        ScenarioError, match=r"controller\.translational\.input_limits = .* kind 'pid'"
    ):
        rpfc.load_scenario(d)


def test_limits_are_off_in_the_paper_presets_and_on_in_the_realistic_one():
    from pathlib import Path

    import rpfc

    paper = rpfc.paper_scenario("rpfc", 2)
    assert not paper.limited
    assert paper.cascade_limits() is None
    assert paper.flight_controller().translational.input_limits is None
    root = Path(__file__).resolve().parents[2]
    s = rpfc.load_scenario(root / "scenarios" / "realistic-limits.toml")
    lim = s.cascade_limits()
    assert s.limited
    assert lim.max_tilt == pytest.approx(math.radians(45.0))
    assert lim.max_thrust == pytest.approx(0.75 * FULL)  # 4 C_L 700^2 = 9.8 N
    assert lim.min_thrust == pytest.approx(0.12 * FULL)
    assert s.flight_controller().rotational.anti_windup == "backcalc"
