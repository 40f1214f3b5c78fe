"""Crazyflie flights with the firmware's controllers and rpfc's: every controller behind
one interface and one actuator path (the firmware's power distribution), rpfc's loops at
the firmware's rates, the standard flights, and ``rpfc compare --vehicle`` (a failing
controller is a status, not a traceback).

Needs the tools and the checkout of test_crazyflie_firmware (skipped without them, except
under CI=true).
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys

import numpy as np
import pytest

from integration.test_crazyflie_firmware import ROOT, firmware_checkout
from rpfc.crazyflie.adapters import ADAPTERS, firmware_for
from rpfc.crazyflie.dynamics import crazyflie_hover_state
from rpfc.crazyflie.flight import HOVER_ALTITUDE, STEP_SIZE, fly
from rpfc.crazyflie.library import RpfcController
from rpfc.crazyflie.vehicles import vehicle

pytestmark = pytest.mark.integration

# The vehicle of the firmware's default configuration, as in test_crazyflie_adapters: a
# process holds one firmware build (its C state is global), and the test run's modules
# share the one of that configuration; cf21B_500 flies in a process of its own below.
V = vehicle("cf2x_P250")
HOME = [0.0, 0.0, -HOVER_ALTITUDE]


@pytest.fixture(scope="module")
def cf(tmp_path_factory):
    return firmware_for(V, firmware_checkout(), tmp_path_factory.getbasetemp() / "cf-cache")


@pytest.mark.parametrize("kind", ["rpfc", "pfc"])
def test_rpfc_at_hover_asks_the_weight_through_the_firmware_power_distribution(cf, kind):
    ctrl = RpfcController(cf, V, kind)
    ctrl.reset()
    x = crazyflie_hover_state(V, np.array(HOME))
    for _ in range(10):  # tick 10: the first position update
        out = ctrl.step(x, HOME)
    assert out.mode == "force_torque"
    assert out.thrust == float(np.float32(V.mass * V.gravity))  # control_t holds floats
    assert out.moments == (0.0, 0.0, 0.0)
    # the four motors by the preset's PWM curve give the weight, to the PWM's resolution
    assert sum(out.motor_thrust) == pytest.approx(V.mass * V.gravity, rel=2e-3)
    assert len(set(out.pwm)) == 1


def test_rpfc_runs_position_at_100_hz_and_attitude_at_500_hz(cf):
    ctrl = RpfcController(cf, V, "rpfc")
    ctrl.reset()
    rng = np.random.default_rng(1)
    x = crazyflie_hover_state(V, np.array(HOME))
    thrust, torque = [], []
    for _ in range(40):
        x[0:12] += rng.normal(0.0, 1e-3, 12)  # a new state every tick
        out = ctrl.step(x, HOME)
        thrust.append(out.thrust)
        torque.append(out.moments)
    ticks = np.arange(1, 41)
    t_changes = ticks[1:][np.diff(thrust) != 0.0]
    m_changes = ticks[1:][np.any(np.diff(np.array(torque), axis=0) != 0.0, axis=1)]
    # tick 1 runs no loop (control_t still zero, as for the firmware's Lee); tick 2, the
    # first attitude tick, sends the hover thrust; the position law then at 10, 20, ...
    assert thrust[0] == 0.0
    assert thrust[1] == float(np.float32(V.mass * V.gravity))
    assert set(t_changes[1:]) <= set(range(10, 41, 10))
    assert len(t_changes) >= 4
    assert set(m_changes) == set(range(2, 41, 2))


@pytest.mark.parametrize("kind", ["rpfc", "pfc"])
def test_rpfc_step_approaches_the_target_without_overshoot(cf, kind):
    res = fly(RpfcController(cf, V, kind), V, "step", record=True)
    assert res.status == "ok"
    x = res.states[:, 0]
    # the slowed paper tuning (T = 0.4 s, coincidence at 1.6-3.0 s): 90 % of the step in
    # the 2.5 s after it, no overshoot, the altitude held
    assert x[-1] > 0.9 * STEP_SIZE
    assert x.max() < 1.02 * STEP_SIZE
    assert np.abs(res.states[:, 2] + HOVER_ALTITUDE).max() < 0.01
    # a 0.5 m step costs more than the ideal jump and less than a 2.5 s hold of the error
    assert 0.25 * 0.5 * 0.1 < res.ise < 0.25 * 2.5


def test_every_controller_flies_hover_or_reports_a_status(cf):
    for name, cls in ADAPTERS.items():
        res = fly(cls(cf, V), V, "hover")
        if name == "cf-brescianini":  # the firmware's NaN on a purely vertical correction
            assert res.status == "nonfinite_output"
        else:
            assert res.status == "ok", (name, res.reason)
            assert res.max_tilt < 1.0


def test_compare_cli_writes_the_table_and_a_monte_carlo_count(cf, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"),
               RPFC_CRAZYFLIE_CACHE=str(tmp_path / "cache"))  # fmt: skip
    out = tmp_path / "cmp"
    cmd = [sys.executable, "-m", "rpfc.cli", "compare", "--vehicle", "cf21B_500",
           "--controllers", "rpfc,cf-brescianini", "--firmware", str(firmware_checkout()),
           "--monte-carlo", "2", "--out", str(out)]  # fmt: skip
    run = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr
    with (out / "crazyflie.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["controller"], r["setpoint"]) for r in rows][:2] == [
        ("rpfc", "hover"),
        ("rpfc", "step"),
    ]
    assert len(rows) == 8
    bres = {r["setpoint"]: r for r in rows if r["controller"] == "cf-brescianini"}
    assert bres["hover"]["status"] == "nonfinite_output"
    assert bres["hover"]["mc_failures"] == "2"
    assert rows[0]["mc_failures"] == "0"
    assert "| rpfc | step | ok |" in (out / "crazyflie.md").read_text()
