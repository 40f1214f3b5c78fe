"""A Crazyflie preset in the scenario and in the flight engines' sample: the declaration
(typed errors naming the key), the packed inputs, the "x"-frame mixer against the plant's
own moment equations, and the Crazyflie's integrator stages against the package's RK4 and
Euler steps, a short flight of the Python engine (compiled flights:
tests/integration/test_crazyflie_sample_flight.py; both engines:
tests/integration/test_crazyflie_python_engine.py)."""

from __future__ import annotations

import numpy as np
import pytest

import rpfc
from rpfc.errors import ScenarioError
from rpfc.quadrotor.cascade import attitude_command, mixer
from rpfc.quadrotor.cf_plant import (
    PARAMETER_SIZE,
    V_KAPPA,
    crazyflie_derivative,
    crazyflie_hover_state,
    crazyflie_lanes,
    crazyflie_parameters,
    xframe_mixer_into,
)
from rpfc.quadrotor.cf_vehicles import RPM, VEHICLES, scaled_vehicle
from rpfc.quadrotor.integrators import euler_step, rk4_step
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.sim import lockstep
from rpfc.sim.packing import PLANT_CODES, pack_runs

CF = {"vehicle": {"preset": "cf21B_500"}, "simulation": {"duration": 1.0, "dt": 0.002}}


def scenario(**sections):
    d = {k: dict(v) for k, v in CF.items()}
    for k, v in sections.items():
        d[k] = {**d.get(k, {}), **v}
    return rpfc.load_scenario(d)


@pytest.mark.parametrize(
    ("sections", "named"),
    [
        ({"vehicle": {"preset": "cf3"}}, "vehicle.preset"),
        ({"vehicle": {"preset": 21}}, "vehicle.preset"),
        ({"vehicle": {"mass": 0.05}}, "vehicle.mass"),
        ({"vehicle": {"inertia": [1e-5, 1e-5, 2e-5]}}, "vehicle.inertia"),
        ({"vehicle": {"preset_name": "cf21B_500"}}, "vehicle.preset_name"),
        ({"controller": {"kind": "mpc"}}, "controller.kind"),
        ({"controller": {"translational": {"time_constant": 0.3}}}, "controller.translational"),
        # a key at the scenario's default is refused too: the preset's design differs
        # from those defaults (its RPFC loops use anti_windup "applied")
        ({"controller": {"translational": {"anti_windup": "none"}}}, "controller.translational"),
        ({"controller": {"rotational": {}}}, "controller.rotational"),
        ({"limits": {"max_tilt": 30.0}}, "limits.max_tilt"),
    ],
)
def test_bad_crazyflie_scenario_names_the_key(sections, named):
    with pytest.raises(ScenarioError, match=named.replace(".", r"\.")):
        scenario(**sections)


def test_preset_fills_the_vehicle_and_round_trips():
    v = VEHICLES["cf21B_500"]
    p = QuadrotorParams(preset="cf21B_500")
    assert (p.mass, p.inertia, p.gravity, p.arm_length) == (
        v.mass,
        v.inertia,
        v.gravity,
        v.moment_arm,
    )
    # four rotors at the hover speed carry the weight: 4 f(O_h) = M g (closed form)
    assert 4.0 * v.rotor_thrust(p.hover_speed) == pytest.approx(v.mass * v.gravity, rel=1e-12)
    sc = scenario()
    assert rpfc.load_scenario(sc.to_dict()) == sc  # the filled keys equal the preset's
    assert sc.to_dict()["controller"] == {"kind": sc.controller.kind}  # no loop written
    assert "preset" not in rpfc.paper_scenario("rpfc", 1).to_dict()["vehicle"]


def test_pack_runs_marks_the_crazyflie_runs():
    paper, cf = rpfc.paper_scenario("rpfc", 1), scenario(mismatch={"mass": 1.2})
    ins, errors = pack_runs([paper, cf])
    assert errors == [None, None]
    assert ins.plant.tolist() == [PLANT_CODES["paper"], PLANT_CODES["xframe"]]
    assert ins.xf.shape == (2, 2 * PARAMETER_SIZE)
    v = VEHICLES["cf21B_500"]
    plant = scaled_vehicle(v, mass=1.2)
    np.testing.assert_array_equal(ins.xf[1, :PARAMETER_SIZE], crazyflie_parameters(plant))
    np.testing.assert_array_equal(ins.xf[1, PARAMETER_SIZE:], crazyflie_parameters(v))
    np.testing.assert_array_equal(ins.x0[1], crazyflie_hover_state(plant))
    only_paper, _ = pack_runs([paper])
    assert only_paper.xf.shape == (1, 0)
    assert only_paper.plant.tolist() == [0]


@pytest.mark.parametrize("name", list(VEHICLES))
def test_mixer_inverts_the_plants_moments(name):
    """Rotor speeds from the mixer, put into the plant's derivative (level, at rest, no
    propeller inertia, rotors at those speeds): the body accelerations give back the
    thrust and the roll/pitch moment asked (the derivative's own equations), and the yaw
    moment where the torque polynomial's ratio to the thrust is kappa (at hover)."""
    v = VEHICLES[name]
    p = crazyflie_parameters(v, prop_inertia=False)
    weight = v.mass * v.gravity
    moment = np.array([2e-4, -1.5e-4, 0.0])
    o = np.zeros(4)
    assert not xframe_mixer_into(weight, moment, p, o)
    x = crazyflie_hover_state(v)
    x[12:16] = o
    dx = crazyflie_derivative(x, np.concatenate([o, np.zeros(9)]), p)
    assert dx[5] == pytest.approx(0.0, abs=1e-9)  # thrust = weight: no vertical acceleration
    assert dx[9] * v.inertia[0] == pytest.approx(moment[0], rel=1e-9)
    assert dx[10] * v.inertia[1] == pytest.approx(moment[1], rel=1e-9)
    assert np.all(dx[12:16] == 0.0)  # the rotors are at their commands
    # yaw at hover: all rotors at O_h but yaw asked -> the drag torque difference
    yaw = np.array([0.0, 0.0, 1e-5])
    assert not xframe_mixer_into(weight, yaw, p, o)
    f = np.array([v.rotor_thrust(s) for s in o])
    assert f.sum() == pytest.approx(weight, rel=1e-12)
    m2 = np.asarray(v.mixing_matrix[2])
    assert -p[V_KAPPA] * (m2 @ f) == pytest.approx(yaw[2], rel=1e-9)  # FRD z = -FLU z


def test_mixer_clips_to_the_speed_range():
    v = VEHICLES["cf2x_L250"]
    p = crazyflie_parameters(v)
    o = np.zeros(4)
    assert xframe_mixer_into(100.0, np.zeros(3), p, o)  # far above 4 thrust_max
    np.testing.assert_array_equal(o, np.full(4, v.speed_max))
    assert xframe_mixer_into(0.0, np.zeros(3), p, o)  # no thrust: idle
    np.testing.assert_array_equal(o, np.full(4, v.speed_min))
    xframe_mixer_into(float("nan"), np.zeros(3), p, o)
    assert np.isnan(o).all()  # not hidden at a limit: the flight stops as non-finite
    assert v.rotor_thrust(v.speed_max) == pytest.approx(v.thrust_max, rel=1e-12)
    assert v.speed_max / RPM > v.hover_speed / RPM > v.speed_min / RPM


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_lanes_equal_the_package_steps(integrator):
    """The engines' Crazyflie stages across a block of flights equal the package's RK4 /
    Euler step of the same derivative, flight by flight, bit for bit."""
    rng = np.random.default_rng(7)
    names = list(VEHICLES)
    N = 6
    x = np.empty((16, N))
    w = np.zeros((13, N))
    p = np.empty((PARAMETER_SIZE, N))
    for f in range(N):
        v = VEHICLES[names[f % len(names)]]
        x[:, f] = crazyflie_hover_state(v)
        x[3:12, f] += rng.uniform(-0.5, 0.5, 9)
        x[12:16, f] *= rng.uniform(0.8, 1.2, 4)
        w[0:4, f] = v.hover_speed * rng.uniform(0.8, 1.2, 4)
        p[:, f] = crazyflie_parameters(v)
    dt = rng.uniform(1e-3, 1e-2, N)
    step = rk4_step if integrator == "rk4" else euler_step
    expected = [step(crazyflie_derivative, x[:, f], w[:, f], p[:, f], dt[f]) for f in range(N)]
    rk4 = np.full(N, integrator == "rk4")
    crazyflie_lanes(
        x, w, p, dt, rk4, np.zeros((4, 16, N)), np.zeros((16, N)), np.zeros((6, N)), N, False
    )
    for f in range(N):
        np.testing.assert_array_equal(x[:, f], expected[f])


def test_python_engine_flies_the_crazyflie():
    """The Python engine flies a Crazyflie scenario: the lanes hold the flown plant's
    parameters (the mismatch applied), the controller commands the preset's hover speed
    through the "x" frame's mixer (four thrusts f(O_h) carry the preset's weight, a
    closed form), and the heavier plant sinks (NED: z down)."""
    sc = scenario(
        simulation={"engine": "python", "duration": 0.05},
        command={"kind": "hover"},
        mismatch={"mass": 1.2},
    )
    v = VEHICLES["cf21B_500"]
    ins, _ = pack_runs([sc], controls=False)
    lanes = lockstep.work_arrays(0, 1, ins)[-1]
    np.testing.assert_array_equal(lanes.p[:, 0], crazyflie_parameters(scaled_vehicle(v, mass=1.2)))
    r = rpfc.simulate(sc)
    assert (r.engine, r.status.value) == ("python", "ok")
    np.testing.assert_array_equal(r.state[0], crazyflie_hover_state(scaled_vehicle(v, mass=1.2)))
    for o in r.rotor_command[0]:
        assert 4.0 * v.rotor_thrust(float(o)) == pytest.approx(v.mass * v.gravity, rel=1e-9)
    assert r.state[-1, 2] > 0.0


def test_python_engine_mixes_with_the_x_frame():
    """Each of the Python engine's rotor commands is the "x" frame's mixer of the sample's
    thrust (from the recorded force, eqs. 86-89's attitude command) and moment on the
    preset, not the paper's "+" frame's mixer of the same."""
    sc = scenario(
        simulation={"engine": "python", "duration": 0.05},
        command={"kind": "step", "amplitude": [0.3, -0.2, 0.0], "start": 0.0},
    )
    r = rpfc.simulate(sc)
    p, pv = crazyflie_parameters(VEHICLES["cf21B_500"]), sc.vehicle.as_vector()
    o = np.empty(4)
    plus = 0
    for k in range(r.t.size):
        Fz = attitude_command(r.force[k], pv)[1]
        xframe_mixer_into(Fz, r.moment[k], p, o)
        np.testing.assert_array_equal(r.rotor_command[k], o)
        plus += not np.allclose(mixer(Fz, r.moment[k], pv)[0], o, rtol=1e-9, atol=0.0)
    assert plus > r.t.size // 2  # the moments are large enough to tell the frames apart
