"""rpfc's Crazyflie derivative against drone-models' first-principles model (same vehicle,
same state, same aerodynamics) to 1e-12 relative at random states; against closed forms
(hover, a pure roll moment, the quaternion kinematics); and against the conservation of
angular momentum.

drone-models 0.1.0's gyroscopic moment of the propellers has the opposite sign of
``-Om x h`` in its x component (the conservation test below holds for ours): the propeller
inertia is compared in states without roll and pitch rate, where that moment vanishes, and
with it set to zero elsewhere.

drone-models needs SCIPY_ARRAY_API=1 before scipy is imported, which rpfc has done by
then: its side runs in a child Python. Skipped without drone-models (pip install
'rpfc[crazyflie]'), except under CI=true, where the test extra installs it.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rpfc.crazyflie.conventions import euler_to_quaternion
from rpfc.crazyflie.dynamics import (
    crazyflie_derivative,
    crazyflie_hover_state,
    crazyflie_parameters,
)
from rpfc.crazyflie.vehicles import RPM, VEHICLES, vehicle

D = np.array([1.0, -1.0, -1.0])  # rpfc's NED/FRD to the z-up/FLU frames of drone-models
N_STATES = 40
REL = 1e-12

CHILD = textwrap.dedent(
    """
    import sys
    import numpy as np
    from drone_models.core import parametrize
    from drone_models.first_principles import dynamics

    data = dict(np.load(sys.argv[1]))
    out = {}
    for key in sorted({k.split("/")[0] for k in data}):
        name, jp = key.rsplit(":", 1)
        fn = parametrize(dynamics, name)
        if jp == "0":
            fn.keywords["prop_inertia"] = 0.0
        g = lambda s: data[f"{key}/{s}"]
        res = [fn(pos=g("pos")[i], quat=g("quat")[i], vel=g("vel")[i], ang_vel=g("ang_vel")[i],
                  cmd=g("cmd")[i], rotor_vel=g("rotor_vel")[i], dist_f=g("dist_f")[i],
                  dist_t=g("dist_t")[i]) for i in range(len(g("pos")))]
        for j, part in enumerate(("pos_dot", "quat_dot", "vel_dot", "ang_vel_dot", "rotor_dot")):
            out[f"{key}/{part}"] = np.array([r[j] for r in res])
    np.savez(sys.argv[2], **out)
    """
)


def random_case(v, rng, gyro_free):
    """A random state and input of ``v`` (rpfc's convention) with both rotor branches."""
    x = np.empty(16)
    x[0:3] = rng.uniform(-2.0, 2.0, 3)
    x[3:6] = rng.uniform(-3.0, 3.0, 3)
    x[6:8] = rng.uniform(-1.2, 1.2, 2)
    x[8] = rng.uniform(-3.0, 3.0)
    x[9:12] = rng.uniform(-5.0, 5.0, 3)
    if gyro_free:
        x[9:11] = 0.0  # no roll or pitch rate: the propellers' gyroscopic moment vanishes
    x[12:16] = v.hover_speed * rng.uniform(0.4, 1.4, 4)
    w = np.empty(13)
    w[0:4] = v.hover_speed * rng.uniform(0.4, 1.4, 4)
    w[4:7] = rng.uniform(-0.05, 0.05, 3)  # body force, N
    w[7:10] = rng.uniform(-1e-4, 1e-4, 3)  # body moment, N m
    w[10:13] = rng.uniform(-0.05, 0.05, 3)  # inertial force, N
    return x, w


def rotation(phi, theta, psi):
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()  # R_t = Rz Ry Rx


def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])  # fmt: skip


def quaternion_rate(eta, eta_dot):
    """d/dt of q(eta) = qz(psi) qy(theta) qx(phi) (w, x, y, z), by the product rule."""
    phi, theta, psi = eta

    def axis(a, k, rate=False):
        c, s = (
            (-math.sin(a / 2) / 2, math.cos(a / 2) / 2)
            if rate
            else (math.cos(a / 2), math.sin(a / 2))
        )
        q = np.zeros(4)
        q[0], q[k] = c, s
        return q

    qx, qy, qz = axis(phi, 1), axis(theta, 2), axis(psi, 3)
    return (qmul(qmul(axis(psi, 3, True), qy), qx) * eta_dot[2]
            + qmul(qmul(qz, axis(theta, 2, True)), qx) * eta_dot[1]
            + qmul(qmul(qz, qy), axis(phi, 1, True)) * eta_dot[0])  # fmt: skip


@pytest.fixture(scope="module")
def drone_models_results(tmp_path_factory):
    """For each vehicle, with and without propeller inertia: our cases, our derivatives and
    drone-models' (computed in a child Python)."""
    if importlib.util.find_spec("drone_models") is None:
        text = "drone-models is not installed: pip install 'rpfc[crazyflie]'"
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must run this test; {text}")
        pytest.skip(text)
    rng = np.random.default_rng(20260823)
    ours, data = {}, {}
    for name, v in VEHICLES.items():
        for jp in (0, 1):
            key = f"{name}:{jp}"
            p = crazyflie_parameters(v, prop_inertia=bool(jp))
            cases = [random_case(v, rng, gyro_free=bool(jp)) for _ in range(N_STATES)]
            ours[key] = [(x, w, crazyflie_derivative(x, w, p)) for x, w in cases]
            cols = {k: [] for k in ("pos", "quat", "vel", "ang_vel", "cmd", "rotor_vel",
                                    "dist_f", "dist_t")}  # fmt: skip
            for x, w in cases:
                R = rotation(*x[6:9])
                qw, qx, qy, qz = euler_to_quaternion(*x[6:9])
                cols["pos"].append(D * x[0:3])
                cols["quat"].append([qx, -qy, -qz, qw])  # of D R D, scalar last
                cols["vel"].append(D * x[3:6])
                cols["ang_vel"].append(D * x[9:12])
                cols["cmd"].append(w[0:4] / RPM)
                cols["rotor_vel"].append(x[12:16] / RPM)
                cols["dist_f"].append(D * (R @ w[4:7] + w[10:13]))  # world force
                cols["dist_t"].append(D * (R @ w[7:10]))  # world torque: R_fw B M = D R M
            data.update({f"{key}/{k}": np.array(c) for k, c in cols.items()})
    tmp = tmp_path_factory.mktemp("drone-models")
    np.savez(tmp / "in.npz", **data)
    env = dict(os.environ, SCIPY_ARRAY_API="1")
    proc = subprocess.run([sys.executable, "-c", CHILD, str(tmp / "in.npz"), str(tmp / "out.npz")],
                          env=env, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return ours, dict(np.load(tmp / "out.npz"))


def close(a, b):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) <= REL * np.linalg.norm(b)


@pytest.mark.parametrize("name", list(VEHICLES))
@pytest.mark.parametrize("jp", [0, 1], ids=["no-prop-inertia", "prop-inertia-no-roll-pitch-rate"])
def test_derivative_equals_drone_models_first_principles(drone_models_results, name, jp):
    ours, theirs = drone_models_results
    key = f"{name}:{jp}"
    for i, (x, _, dx) in enumerate(ours[key]):
        t = {k.split("/")[1]: v[i] for k, v in theirs.items() if k.startswith(f"{key}/")}
        assert close(D * dx[0:3], t["pos_dot"]), i
        assert close(D * dx[3:6], t["vel_dot"]), (i, D * dx[3:6], t["vel_dot"])
        assert close(D * dx[9:12], t["ang_vel_dot"]), (i, D * dx[9:12], t["ang_vel_dot"])
        assert close(dx[12:16] / RPM, t["rotor_dot"]), i
        # drone-models 0.1.0's quat_dot applies the scalar-first formula to its scalar-last
        # quaternion (its docstring says not to integrate it): our attitude kinematics are
        # checked against q_dot = q (0, Om) / 2 instead, the body-rate quaternion kinematics.
        q = np.array(euler_to_quaternion(*x[6:9]))
        assert close(quaternion_rate(x[6:9], dx[6:9]), qmul(q, [0.0, *x[9:12]]) / 2), i


def test_presets_equal_drone_models_parameter_file():
    spec = importlib.util.find_spec("drone_models")
    if spec is None or spec.origin is None:
        pytest.skip("drone-models is not installed: pip install 'rpfc[crazyflie]'")
    import tomllib
    from pathlib import Path

    table = tomllib.loads((Path(spec.origin).parent / "data" / "params.toml").read_text())
    for name, v in VEHICLES.items():
        t = table[name]
        assert v.mass == t["mass"]
        assert v.moment_arm == t["L"]
        assert_allclose(np.diag(v.inertia), t["J"], rtol=0, atol=0)
        assert v.gravity == -t["gravity_vec"][2]
        assert v.rpm_to_thrust == tuple(t["rpm2thrust"])
        assert v.rpm_to_torque == tuple(t["rpm2torque"])
        assert v.thrust_to_torque == t["thrust2torque"]
        assert v.rotor_dynamics == tuple(t["rotor_dyn_coef"])
        assert v.rotor_time_constant == 1.0 / t["rotor_dyn_coef_simple"]
        assert_allclose(np.diag(v.drag), t["drag_matrix"], rtol=0, atol=0)
        assert np.array_equal(v.mixing_matrix, t["mixing_matrix"])
        assert (v.pwm_min, v.pwm_max) == (t["pwm_min"], t["pwm_max"])
        assert (v.thrust_min, v.thrust_max) == (t["thrust_min"], t["thrust_max"])
        assert v.vmotor_to_thrust == tuple(t["vmotor2thrust"])
        assert v.vmotor_to_rpm == tuple(t["vmotor2rpm"])
        assert (v.prop_radius, v.prop_inertia) == (t["prop_radius"], t["prop_inertia"])


@pytest.mark.parametrize("name", list(VEHICLES))
def test_hover_is_an_equilibrium_and_a_pure_roll_moment(name):
    v = vehicle(name)
    p = crazyflie_parameters(v)
    x = crazyflie_hover_state(v, position=np.array([1.0, -2.0, -3.0]))
    w = np.concatenate([x[12:], np.zeros(9)])
    assert_allclose(crazyflie_derivative(x, w, p), 0.0, atol=1e-12)
    # Right motors (M1, M2) at f + d, left at f - d: -4 l d about x (left side down), no
    # thrust change, no pitch or yaw moment (the drag torques cancel pairwise: M2 . = 0).
    f, d = v.mass * v.gravity / 4, 0.01 * v.mass * v.gravity / 4
    speeds = [v.speed_for_thrust(f + d)] * 2 + [v.speed_for_thrust(f - d)] * 2
    x[12:16] = speeds
    dx = crazyflie_derivative(x, np.concatenate([speeds, np.zeros(9)]), p)
    assert dx[9] == pytest.approx(-4 * v.moment_arm * d / v.inertia[0], rel=1e-10)
    assert dx[10] == pytest.approx(0.0, abs=1e-9)
    assert dx[11] == pytest.approx(0.0, abs=1e-9)
    assert dx[5] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("name", list(VEHICLES))
def test_angular_momentum_is_conserved_without_thrust_and_drag_torque(name):
    """Body plus spinning rotors, no external moment (thrust and torque curves zeroed):
    d/dt (J Om + h) + Om x (J Om + h) = 0 in the body frame, with h the rotors' angular
    momentum along z_FRD, J_p M2 . O (each rotor spins against its drag torque)."""
    real = vehicle(name)
    v = dataclasses.replace(real, rpm_to_thrust=(0.0, 0.0, 0.0), rpm_to_torque=(0.0, 0.0, 0.0))
    p = crazyflie_parameters(v)
    rng = np.random.default_rng(5)
    J = np.diag(v.inertia)
    mz = np.array(v.mixing_matrix[2])
    for _ in range(50):
        x, w = random_case(real, rng, gyro_free=False)
        w[4:13] = 0.0
        dx = crazyflie_derivative(x, w, p)
        om, om_dot = x[9:12], dx[9:12]
        h = np.array([0.0, 0.0, v.prop_inertia * mz @ x[12:16]])
        h_dot = np.array([0.0, 0.0, v.prop_inertia * mz @ dx[12:16]])
        L = J @ om + h
        residual = J @ om_dot + h_dot + np.cross(om, L)
        scale = np.linalg.norm(J @ om_dot) + np.linalg.norm(h_dot) + np.linalg.norm(np.cross(om, L))
        assert np.linalg.norm(residual) <= 1e-13 * scale


@pytest.mark.parametrize("name", list(VEHICLES))
def test_engine_stages_derivative_equals_drone_models(drone_models_results, name):
    """The derivative the flight engines' Crazyflie plant evaluates (the first stage of
    crazyflie_lanes, all cases of a vehicle as the columns of one block) against
    drone-models, as above (no propeller inertia: the engines' default keeps it; the
    gyroscopic cases are covered by the test above on the same function)."""
    from rpfc.quadrotor.cf_plant import PARAMETER_SIZE, crazyflie_lanes

    ours, theirs = drone_models_results
    key = f"{name}:0"
    cases = ours[key]
    N = len(cases)
    x = np.array([c[0] for c in cases]).T.copy()
    w = np.array([c[1] for c in cases]).T.copy()
    p = np.repeat(crazyflie_parameters(VEHICLES[name], prop_inertia=False)[:, None], N, axis=1)
    assert p.shape == (PARAMETER_SIZE, N)
    k = np.zeros((4, 16, N))
    x_before = x.copy()
    crazyflie_lanes(
        x,
        w,
        p,
        np.full(N, 1e-3),
        np.ones(N, bool),
        k,
        np.zeros((16, N)),
        np.zeros((6, N)),
        N,
        False,
    )
    for i in range(N):
        dx = k[0][:, i]
        np.testing.assert_array_equal(dx, cases[i][2])  # one definition: the same numbers
        t = {kk.split("/")[1]: v[i] for kk, v in theirs.items() if kk.startswith(f"{key}/")}
        assert close(D * dx[3:6], t["vel_dot"]), i
        assert close(D * dx[9:12], t["ang_vel_dot"]), i
        assert close(dx[12:16] / RPM, t["rotor_dot"]), i
    assert not np.array_equal(x, x_before)  # and the step was taken
