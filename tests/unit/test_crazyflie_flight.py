"""The Crazyflie flight loop without the firmware: the setpoints' closed forms, the RK4
plant against closed-form flights (a gust on a vehicle holding hover thrust, a free fall),
the statuses, the Monte Carlo draws, the library's designs against closed-loop properties,
and the typed errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rpfc.control.pfc import design_pfc
from rpfc.crazyflie import flight
from rpfc.crazyflie.adapters import TICK, FirmwareOutput
from rpfc.crazyflie.compare import check_crazyflie_controllers, perturbed_vehicles
from rpfc.crazyflie.flight import SETPOINTS, fly
from rpfc.crazyflie.library import crazyflie_design
from rpfc.crazyflie.vehicles import vehicle
from rpfc.errors import ScenarioError
from rpfc.quadrotor.models import rotational_model, translational_model
from rpfc.quadrotor.params import QuadrotorParams

V = vehicle("cf21B_500")


class Constant:
    """A controller that commands the same rotor speeds every tick."""

    name = "constant"

    def __init__(self, speed, finite=True):
        self.speed, self.finite, self.resets = speed, finite, 0

    def reset(self):
        self.resets += 1

    def step(self, x, position_command, **kw):
        s = (self.speed,) * 4
        return FirmwareOutput("force_torque", 1.0, (0.0, 0.0, 0.0), (0,) * 4, (1,) * 4,
                              False, (0.0,) * 4, s, self.finite)  # fmt: skip


def test_figure8_feedforward_is_the_derivative_of_its_path():
    ref = SETPOINTS["figure8"].reference
    h = 1e-5
    for t in (0.0, 0.7, 2.9, 4.4):
        _p0, v, a = ref(t)
        pp, vp, _ = ref(t + h)
        pm, vm, _ = ref(t - h)
        assert_allclose(v, (pp - pm) / (2 * h), atol=1e-8)
        assert_allclose(a, (vp - vm) / (2 * h), atol=1e-7)
    # a lemniscate 1 m long and 0.5 m wide that closes after one lap
    ts = np.linspace(0.0, flight.EIGHT_PERIOD, 2001)
    path = np.array([ref(t)[0] for t in ts])
    assert path[:, 0].max() - path[:, 0].min() == pytest.approx(1.0, abs=1e-6)
    assert path[:, 1].max() - path[:, 1].min() == pytest.approx(0.5, abs=1e-6)
    assert_allclose(path[-1], path[0], atol=1e-12)


def test_hover_thrust_holds_the_hover_point_exactly():
    res = fly(Constant(V.hover_speed), V, "hover", record=True)
    assert res.status == "ok"
    assert res.ticks == 2000
    assert res.ise < 1e-20
    assert res.max_tilt == 0.0
    assert res.saturation == 0.0
    assert_allclose(res.states[-1, 0:3], [0.0, 0.0, -flight.HOVER_ALTITUDE], atol=1e-12)


def test_gust_on_a_vehicle_at_hover_thrust_follows_the_linear_drag_closed_form():
    # level, yaw 0, thrust = weight: only the east velocity moves, m v' = m a - |d| v
    res = fly(Constant(V.hover_speed), V, "gust", record=True)
    tau = V.mass / -V.drag[1]
    a = flight.GUST_ACCELERATION
    t_end = flight.GUST_TIME + flight.GUST_LENGTH
    k = round(t_end / TICK) - 1  # the state after the last gust tick
    assert res.time[k] == pytest.approx(t_end)
    want = a * tau * (1.0 - math.exp(-flight.GUST_LENGTH / tau))
    assert res.states[k, 4] == pytest.approx(want, rel=1e-9)
    assert_allclose(res.states[:, [3, 5]], 0.0, atol=1e-12)


def test_free_fall_diverges_when_the_error_passes_five_metres():
    res = fly(Constant(0.0), V, "hover")
    assert res.status == "diverged"
    # rotors spin down over their time constant, so the fall is a bit later than free fall
    t_free = math.sqrt(2.0 * flight.DIVERGED_ERROR / V.gravity)
    assert t_free < res.ticks * TICK < t_free + 0.5


def test_a_nonfinite_controller_output_is_a_status():
    ctrl = Constant(V.hover_speed, finite=False)
    res = fly(ctrl, V, "step")
    assert (res.status, res.ticks, ctrl.resets) == ("nonfinite_output", 0, 1)
    assert "not finite" in res.reason


def test_flight_input_errors_name_the_parameter():
    with pytest.raises(ScenarioError, match="unknown Crazyflie setpoint 'loop'"):
        fly(Constant(1.0), V, "loop")
    bad = flight.Setpoint("bad", -1.0, flight._still, flight._no_gust, "")
    with pytest.raises(ScenarioError, match="duration must be positive"):
        fly(Constant(1.0), V, bad)
    with pytest.raises(ScenarioError, match="controllers: unknown Crazyflie controller 'x'"):
        check_crazyflie_controllers(["rpfc", "x"])
    with pytest.raises(ScenarioError, match="controllers: rpfc given twice"):
        check_crazyflie_controllers(["rpfc", "rpfc"])
    with pytest.raises(ScenarioError, match="monte_carlo must be a whole number"):
        perturbed_vehicles(V, -1)
    with pytest.raises(ScenarioError, match="kind must be 'rpfc' or 'pfc'"):
        crazyflie_design(V, "mpc")


def test_monte_carlo_draws_are_seeded_and_within_twenty_percent():
    a, b = perturbed_vehicles(V, 200, seed=3), perturbed_vehicles(V, 200, seed=3)
    assert [v.mass for v in a] == [v.mass for v in b]
    r = np.array([[v.mass / V.mass, *np.divide(v.inertia, V.inertia)] for v in a])
    assert r.min() >= 0.8
    assert r.max() <= 1.2
    assert r.min() < 0.82
    assert r.max() > 1.18
    assert all(v.rpm_to_thrust == V.rpm_to_thrust for v in a)


@pytest.mark.parametrize("name", ["cf21B_500", "cf2x_L250"])
def test_library_design_closed_loops_are_stable_with_unit_dc_gain(name):
    v = vehicle(name)
    d = crazyflie_design(v, "pfc")
    par = QuadrotorParams(mass=v.mass, inertia=v.inertia, gravity=v.gravity)
    for (g, _), model in zip(
        (d.translational, d.rotational),
        (translational_model(par, 0.01), rotational_model(par, 0.002)),
        strict=True,
    ):
        acl = model.A + model.B @ g.Kx
        assert np.abs(np.linalg.eigvals(acl)).max() < 1.0
        dc = model.C @ np.linalg.solve(np.eye(6) - acl, model.B @ g.Kc)
        assert_allclose(dc, np.eye(3), atol=1e-9)
    # the coincidence times (the paper's, slowed by 2) in samples of each loop's period
    want = design_pfc(rotational_model(par, 0.002), (150, 200, 1000), 0.1)
    assert_allclose(d.rotational[0].Kx, want.Kx, rtol=1e-12)


def test_library_design_limits_are_the_documented_fractions():
    d = crazyflie_design(V, "rpfc")
    (gt, lt), (gr, lr) = d.translational, d.rotational
    w, top = V.mass * V.gravity, 4 * V.thrust_max
    assert_allclose(lt.upper, [0.5 * w, 0.5 * w, 0.7 * w])
    assert_allclose(lt.lower, [-0.5 * w, -0.5 * w, w - 0.8 * top])
    roll = 0.5 * V.moment_arm * V.thrust_max
    assert_allclose(lr.upper, [roll, roll, 0.1 * top * V.thrust_to_torque])
    assert gt.is_rpfc
    assert gr.is_rpfc
    assert lt.limited
    assert lr.limited
