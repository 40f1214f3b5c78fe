"""The yaw flight (a quarter turn to the right at 0.5 s, hover point held): rpfc's RPFC
and PFC through the x-frame mixer (no firmware) and through the firmware's power
distribution, and the firmware's controllers, which take the yaw setpoint natively.

The firmware flights need the tools and the checkout of test_crazyflie_firmware (skipped
without them, except under CI=true).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from integration.test_crazyflie_firmware import firmware_checkout
from rpfc.crazyflie.adapters import ADAPTERS, firmware_for
from rpfc.crazyflie.flight import HOVER_ALTITUDE, YAW_STEP, YAW_STEP_TIME, fly
from rpfc.crazyflie.library import MixerController, RpfcController
from rpfc.crazyflie.vehicles import vehicle

pytestmark = pytest.mark.integration

# the firmware's default configuration, as the other modules of the test run (one build
# per process)
V = vehicle("cf2x_P250")
HOME = np.array([0.0, 0.0, -HOVER_ALTITUDE])


@pytest.fixture(scope="module")
def cf(tmp_path_factory):
    return firmware_for(V, firmware_checkout(), tmp_path_factory.getbasetemp() / "cf-cache")


def _yaw_error_after(flight, delay):
    late = flight.time >= YAW_STEP_TIME + delay
    return float(np.abs(flight.states[late, 8] - YAW_STEP).max())


def _position_error(flight):
    return float(np.abs(flight.states[:, 0:3] - HOME).max())


@pytest.mark.parametrize("kind", ["rpfc", "pfc"])
@pytest.mark.parametrize("name", ["cf21B_500", "cf2x_P250"])
def test_rpfc_cascade_turns_a_quarter_and_holds_the_point_without_the_firmware(name, kind):
    """Within 1 degree of the command 2 s after the step, within 1 cm throughout."""
    v = vehicle(name)
    f = fly(MixerController(v, kind), v, "yaw", record=True)
    assert f.status == "ok", f.reason
    assert _yaw_error_after(f, 2.0) < math.radians(1.0)
    assert _position_error(f) < 0.01
    assert f.states[0, 8] == 0.0
    assert f.states[:, 8].max() < YAW_STEP + math.radians(10.0)  # no large overshoot


@pytest.mark.parametrize("kind", ["rpfc", "pfc"])
def test_rpfc_cascade_through_the_firmware_turns_a_quarter(cf, kind):
    """The same bounds at the firmware's loop rates and through its power distribution."""
    f = fly(RpfcController(cf, V, kind), V, "yaw", record=True)
    assert f.status == "ok", f.reason
    assert _yaw_error_after(f, 2.0) < math.radians(1.0)
    assert _position_error(f) < 0.01
    assert f.states[:, 8].max() < YAW_STEP + math.radians(10.0)


@pytest.mark.parametrize("name", ["cf-pid", "cf-mellinger", "cf-lee"])
def test_firmware_controllers_turn_to_the_same_setpoint(cf, name):
    """The firmware's controllers read the same setpoint_t yaw (conventions.py): within
    3 degrees at the end (PID is still 2.3 degrees past it at 4 s), within 0.2 m."""
    f = fly(ADAPTERS[name](cf, V), V, "yaw", record=True)
    assert f.status == "ok", f.reason
    assert abs(f.states[-1, 8] - YAW_STEP) < math.radians(3.0)
    assert _position_error(f) < 0.2


def test_brescianini_stops_as_in_its_hover(cf):
    """Its known NaN of a vertical correction (docs/guide/crazyflie.md) comes first."""
    f = fly(ADAPTERS["cf-brescianini"](cf, V), V, "yaw")
    assert f.status == "nonfinite_output"
    assert f.ticks < 100
