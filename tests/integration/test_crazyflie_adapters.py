"""The firmware's four controllers stepped from rpfc's state through the adapters: hover
thrust at a hover state (the controllers' own feedforward, closed forms from the firmware's
constants), restoring moments of the right sign on the right motors for a roll, pitch and
yaw error, their loop rates through stabilizerStep, and the firmware's force/torque power
distribution against the preset's mixing matrix.

Needs the tools and the checkout of test_crazyflie_firmware (skipped without them, except
under CI=true).
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from integration.test_crazyflie_firmware import ROOT, firmware_checkout
from rpfc.crazyflie.adapters import (
    ADAPTERS,
    DEFAULT_BATTERY_VOLTAGE,
    TICK,
    LeeController,
    firmware_for,
)
from rpfc.crazyflie.dynamics import crazyflie_hover_state
from rpfc.crazyflie.vehicles import vehicle
from rpfc.errors import ControllerStateError

pytestmark = pytest.mark.integration

VEHICLE = vehicle("cf2x_P250")  # the vehicle of the firmware's default configuration
HOVER = np.zeros(16)
HOVER[2] = -1.0  # 1 m up
HOVER[12:16] = VEHICLE.hover_speed
SETPOINT = [0.0, 0.0, -1.0]


@pytest.fixture(scope="module")
def cf(tmp_path_factory):
    return firmware_for(VEHICLE, firmware_checkout(), tmp_path_factory.getbasetemp() / "cf-cache")


def fly(ctrl, x, ticks=20, command=SETPOINT):
    ctrl.reset()
    for _ in range(ticks):
        out = ctrl.step(x, command)
    return out


def platform_define(checkout, platform, name):
    """A numeric #define of a firmware platform header (the checkout's own text)."""
    text = (checkout / f"src/platform/interface/platform_defaults_{platform}.h").read_text()
    return float(re.search(rf"#define\s+{name}\s+([-0-9.eE]+)f?", text).group(1))


def check_hover(cf, vehicle, checkout, platform, cf_mass_expected):
    """At rest at the setpoint each controller drives four equal motors to its own hover
    feedforward: Lee and Brescianini CF_MASS g (N), Mellinger massThrust CF_MASS g and PID
    PID_VEL_THRUST_BASE (thrust-ratio units of thrust_max / 65535), within the truncations
    of one thrust-ratio count and one PWM count per motor."""
    hover = crazyflie_hover_state(vehicle, np.array([0.0, 0.0, -1.0]))
    lee_self = cf.controllerLee_t()
    cf.controllerLeeInit(lee_self)
    mel_self = cf.controllerMellinger_t()
    cf.controllerMellingerInit(mel_self)
    cf_mass, g = lee_self.mass, 9.81  # CF_MASS (both controllers take it), GRAVITY_MAGNITUDE
    assert mel_self.mass == cf_mass
    assert cf_mass == pytest.approx(cf_mass_expected)
    tmax = vehicle.thrust_max
    expected = {  # total thrust, N, of each controller at rest at its setpoint
        "cf-pid": 4 * platform_define(checkout, platform, "PID_VEL_THRUST_BASE") / 65535 * tmax,
        "cf-mellinger": 4 * mel_self.massThrust * mel_self.mass * g / 65535 * tmax,
        "cf-brescianini": cf_mass * g,
        "cf-lee": cf_mass * g,
    }
    vbat = DEFAULT_BATTERY_VOLTAGE
    totals = {}
    for name, cls in ADAPTERS.items():
        out = fly(cls(cf, vehicle), hover)
        assert len(set(out.pwm)) == 1, (name, out.pwm)  # no moment: four equal motors
        assert out.moments == (0.0, 0.0, 0.0), name
        assert not out.capped
        assert out.pwm[0] >= cf.powerDistributionGetIdleThrust()
        count = vehicle.motor_thrust(out.pwm[0] + 1, vbat) - vehicle.motor_thrust(out.pwm[0], vbat)
        tol = 4 * (tmax / 65535 + count)
        assert abs(sum(out.motor_thrust) - expected[name]) <= tol, (name, out)
        assert out.rotor_command[0] == pytest.approx(
            vehicle.speed_for_thrust(out.motor_thrust[0]), rel=1e-12
        )
        totals[name] = sum(out.motor_thrust)
    return totals


def test_hover_thrust_is_the_controllers_feedforward(cf):
    """On the default configuration (cf2, 2.1+ propellers: the cf2x_P250 preset)."""
    totals = check_hover(cf, VEHICLE, firmware_checkout(), "cf2", 0.029)
    # The firmware's hover guess is for its own CF_MASS (29 g), not the preset's 31.8 g:
    # stated, not hidden (the firmware's integrators make up the difference in flight).
    ratio = totals["cf-lee"] / (VEHICLE.mass * VEHICLE.gravity)
    assert ratio == pytest.approx(0.029 / 0.0318, rel=1e-4)  # 1e-4: the PWM resolution


def test_hover_thrust_on_the_brushless_configuration(tmp_path_factory):
    """cf21B_500 on cf21bl_defconfig (its own arm, mass, thrust range, idle thrust), in a
    child Python: one build is imported per process."""
    checkout = firmware_checkout()
    cache = tmp_path_factory.getbasetemp() / "cf-cache"
    code = (
        "import sys, json\n"
        "from pathlib import Path\n"
        "from integration.test_crazyflie_adapters import check_hover\n"
        "from rpfc.crazyflie import firmware_for, vehicle\n"
        "v = vehicle('cf21B_500')\n"
        "cf = firmware_for(v, sys.argv[1], sys.argv[2])\n"
        "print(json.dumps(check_hover(cf, v, Path(sys.argv[1]), 'cf21bl', 0.0393)))\n"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), str(ROOT / "tests")]))
    proc = subprocess.run([sys.executable, "-c", code, str(checkout), str(cache)],
                          env=env, capture_output=True, text=True, timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    totals = json.loads(proc.stdout.strip().splitlines()[-1])
    # Mellinger's massThrust is one constant for every platform: on the brushless
    # configuration its hover feedforward is 1.46 times the weight of the preset.
    weight = vehicle("cf21B_500").mass * 9.81
    assert totals["cf-mellinger"] / weight == pytest.approx(1.46, abs=0.01)


@pytest.mark.parametrize("name", list(ADAPTERS))
def test_restoring_moments_on_the_right_motors(cf, name):
    """rpfc's signs: +roll = right side down, +pitch = nose up, +yaw = nose right (FRD).
    Motors M1 front right, M2 rear right, M3 rear left, M4 front left; M2 and M4 push
    the nose left (their drag torque is +z of FLU)."""
    ctrl = ADAPTERS[name](cf, VEHICLE)
    e = math.radians(5.0)
    for axis, (more, less) in {
        6: ((0, 1), (2, 3)),
        7: ((1, 2), (0, 3)),
        8: ((1, 3), (0, 2)),
    }.items():
        x = HOVER.copy()
        x[axis] = e
        f = fly(ctrl, x).motor_thrust
        assert min(f[i] for i in more) > max(f[i] for i in less), (name, axis, f)


@pytest.mark.parametrize(
    ("name", "period"),
    [("cf-pid", 10), ("cf-mellinger", 2), ("cf-brescianini", 10), ("cf-lee", 2)],
)
def test_loops_run_at_their_rates_through_the_tick(cf, name, period):
    """A position step at tick 13: the first change of the moments is at the first tick
    after it of the loop that sees the position (PID's position loop at 100 Hz, Mellinger
    and Lee at 500 Hz, Brescianini's update at 100 Hz); the moments then change only on
    multiples of the attitude period."""
    ctrl = ADAPTERS[name](cf, VEHICLE)
    ctrl.reset()
    changes, prev = [], None
    for tick in range(1, 60):
        assert ctrl.tick == tick
        cmd = SETPOINT if tick < 13 else [0.2, 0.3, -1.0]
        m = ctrl.step(HOVER, cmd).moments
        if prev is not None and m != prev:
            changes.append(tick)
        prev = m
    assert changes[0] == 20 if period == 10 else changes[0] == 14
    assert all(t % 2 == 0 for t in changes)
    assert TICK == 1e-3


def test_force_torque_distribution_matches_the_preset_mixing(cf):
    """The firmware's force/torque power distribution (Lee's output) inverted by the preset's
    mixing matrix and moment arm gives back the controller's thrust and moments."""
    x = HOVER.copy()
    x[6:9] = np.radians([3.0, -2.0, 4.0])
    out = fly(LeeController(cf, VEHICLE), x)
    f = np.array(out.thrust_ratio) / 65535 * VEHICLE.thrust_max  # before the PWM stage
    M = np.array(VEHICLE.mixing_matrix)
    arm = VEHICLE.moment_arm
    got = [f.sum(), arm * M[0] @ f, arm * M[1] @ f, VEHICLE.thrust_to_torque * M[2] @ f]
    want = [out.thrust, *out.moments]
    count = VEHICLE.thrust_max / 65535  # one thrust-ratio count per motor
    tols = [4 * count, 4 * arm * count, 4 * arm * count, 4 * VEHICLE.thrust_to_torque * count]
    for g_, w_, t in zip(got, want, tols, strict=True):
        assert abs(g_ - w_) <= t + 1e-6 * abs(w_), (got, want)


def test_step_before_reset(cf):
    with pytest.raises(ControllerStateError, match=r"LeeController\.step called before reset"):
        LeeController(cf, VEHICLE).step(HOVER, SETPOINT)


@pytest.mark.parametrize("name", list(ADAPTERS))
def test_reset_makes_flights_independent_of_what_flew_before(cf, name):
    """Three flights of one controller (with a changing state and a setpoint step) after
    reset() give the same outputs, tick for tick: no C state leaks from one to the next."""
    moving = HOVER.copy()
    moving[6], moving[9] = 0.05, 0.3
    flights = []
    for _ in range(3):
        ctrl = ADAPTERS[name](cf, VEHICLE)
        ctrl.reset()
        flights.append([
            ctrl.step(moving if t % 3 else HOVER, SETPOINT if t < 13 else [0.2, 0.3, -1.0])
            for t in range(1, 60)
        ])  # fmt: skip
    assert flights[1] == flights[0]
    assert flights[2] == flights[0]


@pytest.mark.parametrize("name", list(ADAPTERS))
def test_setpoints_pull_the_right_way(cf, name):
    """From hover, a setpoint 0.3 m north makes every controller pitch nose down (rear
    motors M2, M3 stronger), 0.3 m east roll right (left motors M3, M4 stronger), 10 degrees
    of yaw to the right turn the nose right (M1, M3 stronger), 0.1 m up raise the thrust."""
    ctrl = ADAPTERS[name](cf, VEHICLE)
    hover_total = sum(fly(ctrl, HOVER).motor_thrust)
    cases = {
        "north": ([0.3, 0.0, -1.0], 0.0, (1, 2), (0, 3)),
        "east": ([0.0, 0.3, -1.0], 0.0, (2, 3), (0, 1)),
        "yaw right": (SETPOINT, math.radians(10.0), (0, 2), (1, 3)),
    }
    for what, (command, yaw, more, less) in cases.items():
        ctrl.reset()
        for _ in range(20):
            f = ctrl.step(HOVER, command, yaw=yaw).motor_thrust
        assert min(f[i] for i in more) > max(f[i] for i in less), (name, what, f)
    up = fly(ctrl, HOVER, command=[0.0, 0.0, -1.1]).motor_thrust
    assert sum(up) > hover_total, (name, up)


def test_brescianini_nan_on_a_vertical_step_is_reported(cf):
    """The firmware's Brescianini controller returns NaN moments for a purely vertical 0.3 m
    step from a level hover (in this snapshot: the normalised vertical thrust direction
    rounds below 1, its angle exceeds the 1-arcminute guard, and the rotation axis is the
    normalised zero vector); the adapter says so (``finite`` False) and the motors get 0."""
    out = fly(ADAPTERS["cf-brescianini"](cf, VEHICLE), HOVER, command=[0.0, 0.0, -1.3])
    if all(math.isfinite(m) for m in out.moments):  # a fixed firmware: nothing to report
        assert out.finite
        return
    assert not out.finite
    assert out.pwm == (0, 0, 0, 0)
