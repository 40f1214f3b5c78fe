"""The Crazyflie presets: names, immutability, their source, curves that make physical
sense, and (from the firmware checkout's own platform headers, no build needed) that each
preset's firmware configuration describes the same motors: the thrust range and PWM curve
of the firmware's thrust compensation equal the preset's."""

from __future__ import annotations

import dataclasses
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from rpfc.crazyflie.firmware import FIRMWARE_ENV
from rpfc.crazyflie.vehicles import DRONE_MODELS_VERSION, VEHICLES, vehicle
from rpfc.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[2]
#: The platform header and the #if branch of each preset's propeller setup.
PLATFORM = {
    "cf2x_L250": ("cf2", "CONFIG_CRAZYFLIE_LEGACY_PROPELLERS"),
    "cf2x_P250": ("cf2", "CONFIG_CRAZYFLIE_21_PLUS"),
    "cf2x_T350": ("cf2", "CONFIG_CRAZYFLIE_THRUST_UPGRADE_KIT"),
    "cf21B_500": ("cf21bl", None),
}


def test_names_errors_and_source():
    assert set(VEHICLES) == {"cf2x_L250", "cf2x_P250", "cf2x_T350", "cf21B_500"}
    with pytest.raises(ScenarioError, match="unknown Crazyflie vehicle 'cf3'"):
        vehicle("cf3")
    v = vehicle("cf2x_T350")
    with pytest.raises(dataclasses.FrozenInstanceError):
        v.mass = 1.0  # type: ignore[misc]
    assert (
        v.source
        == f"drone-models {DRONE_MODELS_VERSION}, drone_models/data/params.toml [cf2x_T350] (MIT)"
    )
    with pytest.raises(ScenarioError, match="no positive quadratic term"):
        dataclasses.replace(v, rpm_to_thrust=(0.0, 1e-6, 0.0)).hover_speed


@pytest.mark.parametrize("name", list(VEHICLES))
def test_curves_are_physical(name):
    v = vehicle(name)
    pwm = np.linspace(v.pwm_min, v.pwm_max, 200)
    for vbat in (3.0, 3.7, 4.2):
        thrust = np.array([v.motor_thrust(p, vbat) for p in pwm])
        assert np.all(np.diff(thrust) >= 0.0)  # more PWM, more thrust (0 below the curve)
        assert np.all(np.diff(thrust[thrust > v.thrust_min]) > 0.0)
    assert v.motor_thrust(0, 4.2) == 0.0
    # thrust_max is reachable at a full battery, and the hover takes 25-75 % of it
    assert v.motor_thrust(v.pwm_max, 4.2) >= v.thrust_max
    assert 0.25 < v.mass * v.gravity / 4 / v.thrust_max < 0.75
    # hover rotor speed: a few hundred to a few thousand rad/s (15k-30k RPM)
    assert 15_000 < v.hover_speed / (2 * math.pi / 60) < 30_000
    assert v.rotor_time_constant > 0.0
    assert all(d < 0.0 for d in v.drag)


def _checkout() -> Path:
    env = os.environ.get(FIRMWARE_ENV)
    path = Path(env) if env else ROOT.parent / "shared" / "crazyflie-firmware"
    if not (path / "src" / "platform").is_dir():
        text = f"no firmware checkout at {path} (set {FIRMWARE_ENV})"
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must run this test; {text}")
        pytest.skip(text)
    return path


def _defines(header: str, branch: str | None) -> dict[str, float]:
    """The numeric #defines of ``header``, those of the ``#if/#elif defined(branch)`` block
    overriding the others."""
    if branch is not None:  # the branch of the thrust curve (CF_MASS has one too)
        blocks = re.findall(rf"defined\({branch}\)(.*?)#(?:elif|endif)", header, re.S)
        header = next(b for b in blocks if "VMOTOR2THRUST0" in b)
    found = re.findall(r"#define\s+(\w+)\s+(-?[0-9.]+(?:e-?\d+)?)f?\b", header)
    return {k: float(v) for k, v in found}


@pytest.mark.parametrize("name", list(VEHICLES))
def test_firmware_configuration_describes_the_same_motors(name):
    v = vehicle(name)
    platform, branch = PLATFORM[name]
    assert v.firmware_defconfig == f"{platform}_defconfig"
    if branch is not None and branch != "CONFIG_CRAZYFLIE_21_PLUS":  # 2.1+ is the default
        assert v.firmware_options == (f"{branch}=y",)
    text = (_checkout() / f"src/platform/interface/platform_defaults_{platform}.h").read_text()
    d = _defines(text, branch)
    assert (d["THRUST_MIN"], d["THRUST_MAX"]) == (v.thrust_min, v.thrust_max)
    assert tuple(d[f"VMOTOR2THRUST{i}"] for i in range(4)) == v.vmotor_to_thrust
    arm = _defines(text, None)["ARM_LENGTH"]
    assert arm / math.sqrt(2) == pytest.approx(v.moment_arm, rel=2e-4)  # rounded in params
