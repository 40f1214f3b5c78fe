"""rpfc's Crazyflie app (``rpfc export-c --target crazyflie``) proven two ways:

(b) it compiles warning-free for the Crazyflie's STM32F405 against the firmware's headers,
    its undefined symbols are single-precision maths and memcpy/memset only (no software
    double helpers), and its size is small;
(a) software in the loop: the same app compiled into the firmware extension and flown in
    the Crazyflie flight loop equals rpfc's own RPFC flight (Python, double) within a float
    tolerance, and its fail-safe holds the last command, then the hover thrust.

Needs arm-none-eabi-gcc (Debian gcc-arm-none-eabi, libnewlib-arm-none-eabi) for (b) and the
tools and checkout of test_crazyflie_firmware for both: skipped without them, except under
CI=true.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from integration.test_crazyflie_firmware import ROOT, firmware_checkout
from rpfc.codegen.crazyflie import export_crazyflie_app
from rpfc.crazyflie import firmware as fw
from rpfc.crazyflie.vehicles import vehicle

pytestmark = pytest.mark.integration

ARM_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-O2",
             "-Wall", "-Wextra", "-Wdouble-promotion", "-Werror")  # fmt: skip
#: What the app may leave to the C library: newlib's single-precision maths, memcpy/memset.
ALLOWED = {"asinf", "atan2f", "atanf", "ceilf", "cosf", "sinf", "sqrtf", "tanf", "copysignf",
           "memcpy", "memset"}  # fmt: skip


def arm_tools():
    tools = ("arm-none-eabi-gcc", "arm-none-eabi-nm", "arm-none-eabi-size")
    if not all(shutil.which(t) for t in tools):
        text = "needs arm-none-eabi-gcc: install gcc-arm-none-eabi libnewlib-arm-none-eabi"
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must run this test; {text}")
        pytest.skip(text)


@pytest.mark.parametrize(("name", "kind"), [("cf21B_500", "rpfc"), ("cf2x_P250", "pfc")])
def test_app_compiles_for_the_stm32f405_without_double_helpers(tmp_path, name, kind):
    arm_tools()
    root = firmware_checkout()
    v = vehicle(name)
    build = fw.build_extension(root, tmp_path / "cache", defconfig=v.firmware_defconfig,
                               options=v.firmware_options)  # fmt: skip
    app = export_crazyflie_app(v, tmp_path / "app", kind=kind)
    includes = [f"-I{root / d}" for d in fw.INCLUDE_DIRS]
    includes.append(f"-I{build.directory / 'include' / 'generated'}")
    obj = tmp_path / "app.o"
    cc = subprocess.run(["arm-none-eabi-gcc", *ARM_FLAGS, *includes, "-c", str(app.sources[0]),
                         "-o", str(obj)], capture_output=True, text=True)  # fmt: skip
    assert cc.returncode == 0, cc.stderr
    assert cc.stderr == ""  # warning-free
    nm = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True)
    undefined = {line.split()[-1] for line in nm.stdout.splitlines() if line.strip()}
    assert undefined <= ALLOWED, undefined - ALLOWED
    assert not any(s.startswith("__aeabi_d") for s in undefined)
    defined = subprocess.run(["arm-none-eabi-nm", "-g", "--defined-only", str(obj)],
                             capture_output=True, text=True).stdout  # fmt: skip
    for sym in ("controllerOutOfTreeInit", "controllerOutOfTreeTest", "controllerOutOfTree"):
        assert f" T {sym}\n" in defined
    size = subprocess.run(["arm-none-eabi-size", str(obj)], capture_output=True, text=True)
    text, data, bss = (int(c) for c in size.stdout.splitlines()[1].split()[:3])
    # two 3x6 loops: gains in flash, the state in RAM (docs: about 4 kB and 264 B)
    assert text < 8192
    assert data == 0
    assert bss < 512


SIL = r"""
import json, math, sys
import numpy as np
from rpfc.codegen.crazyflie import export_crazyflie_app
from rpfc.crazyflie.adapters import OutOfTreeController
from rpfc.crazyflie.firmware import load_extension
from rpfc.crazyflie.flight import fly
from rpfc.crazyflie.library import RpfcController
from rpfc.crazyflie.vehicles import vehicle

firmware, work, kind = sys.argv[1:4]
v = vehicle("cf21B_500")
app = export_crazyflie_app(v, work + "/app", kind=kind)
cf = load_extension(firmware, work + "/cache", defconfig=v.firmware_defconfig,
                    options=v.firmware_options, app=app.sources)
out = {}
for s in ("step", "gust", "figure8", "yaw"):
    a = fly(OutOfTreeController(cf, v), v, s, record=True)
    b = fly(RpfcController(cf, v, kind), v, s, record=True)
    d = np.abs(a.states - b.states).max(axis=0)
    out[s] = {"status": [a.status, b.status], "ise": [a.ise, b.ise],
              "pos": float(d[0:3].max()), "angle": float(d[6:9].max()),
              "yaw_end": [float(a.states[-1, 8]), float(b.states[-1, 8])]}
# the fail-safe: a state with a NaN is refused; the last command is held, then hover
cf.controllerOutOfTreeInit()
ctl, sp, se, st = cf.control_t(), cf.setpoint_t(), cf.sensorData_t(), cf.state_t()
st.attitudeQuaternion.w = 1.0
st.position.z = 1.0
sp.position.z = 1.2  # 0.2 m below the setpoint: a thrust other than hover
for tick in range(1, 41):
    cf.controllerOutOfTree(ctl, sp, se, st, tick)
valid = (ctl.thrustSi, ctl.torqueX, ctl.torqueY, ctl.torqueZ)
st.position.x = math.nan
held = []
for tick in range(41, 41 + 2 * 260):
    cf.controllerOutOfTree(ctl, sp, se, st, tick)
    held.append(ctl.thrustSi)
out["failsafe"] = {"valid": valid, "first": held[1], "last": held[-1],
                   "switch": next(i for i, t in enumerate(held) if t != held[1]) // 2}
# the yaw error the short way across +-180 deg: yawed 170 deg right, asked -170 deg
from rpfc.crazyflie.conventions import firmware_setpoint, firmware_state
from rpfc.crazyflie.dynamics import crazyflie_hover_state
x = crazyflie_hover_state(v, np.array([0.0, 0.0, -1.0]))
x[8] = math.radians(170.0)
fs, fsp = firmware_state(x), firmware_setpoint([0.0, 0.0, -1.0], yaw=math.radians(-170.0))
cf.controllerOutOfTreeInit()
st.position.x, st.position.y, st.position.z = fs.position
st.attitudeQuaternion.x, st.attitudeQuaternion.y, st.attitudeQuaternion.z, \
    st.attitudeQuaternion.w = fs.quaternion
sp.position.x, sp.position.y, sp.position.z = fsp.position
sp.attitude.yaw, sp.mode.yaw = fsp.yaw, cf.modeAbs
cf.controllerOutOfTree(ctl, sp, se, st, 10)
out["wrap"] = {"torque_z": ctl.torqueZ}
print(json.dumps(out))
"""


@pytest.mark.parametrize("kind", ["rpfc", "pfc"])
def test_sil_app_flies_as_rpfc_own_flight(tmp_path, kind):
    root = firmware_checkout()
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    run = subprocess.run([sys.executable, "-c", SIL, str(root), str(tmp_path), kind],
                         env=env, capture_output=True, text=True, timeout=900)  # fmt: skip
    assert run.returncode == 0, run.stderr
    res = json.loads(run.stdout.splitlines()[-1])
    v = vehicle("cf21B_500")
    for s in ("step", "gust", "figure8", "yaw"):
        r = res[s]
        assert r["status"] == ["ok", "ok"]
        # float32 app vs float64 Python: the state differs by the rounding of the float
        # law, amplified by one count of the integer PWM now and then
        assert r["pos"] < 1e-5, (s, r)
        assert r["angle"] < 1e-4, (s, r)
        if s != "yaw":
            assert r["ise"][0] == pytest.approx(r["ise"][1], rel=1e-5)
    # The yaw flight holds the hover point to 2 mm: its ISE (3.5e-6 m^2 s) is the square of
    # errors of 1e-3 m, so a relative check on it magnifies the position difference (held
    # to the same 1e-5 m above) by 1e3; the positions and angles are its check.
    # The app read the firmware's yaw setpoint (-90 deg, z up) as rpfc's Psi_c = pi / 2
    assert res["yaw"]["yaw_end"][0] == pytest.approx(math.pi / 2, abs=math.radians(1.0))
    # +20 deg the short way (Psi up, nose right): a positive rpfc M_z, torqueZ (FLU) < 0
    assert res["wrap"]["torque_z"] < 0.0
    fs = res["failsafe"]
    assert fs["first"] == fs["valid"][0]  # the last valid thrust is held ...
    hover = float(np.float32(v.mass) * np.float32(v.gravity))  # M g in float
    assert fs["last"] == hover  # ... then the hover thrust
    assert fs["switch"] == 250  # after HOLD_UPDATES = 0.5 s x 500 Hz refused updates


@pytest.mark.parametrize(
    ("name", "platform", "option"),
    [("cf21B_500", "CONFIG_PLATFORM_CF21BL=y", None),
     ("cf2x_L250", "CONFIG_PLATFORM_CF2=y", "CONFIG_CRAZYFLIE_LEGACY_PROPELLERS=y")],
)  # fmt: skip
def test_app_makefile_configures_its_vehicle_under_make_dash_c(tmp_path, name, platform, option):
    """``make -C APP`` (the documented command, run from another folder) builds in APP and
    configures the vehicle's platform and options with the app's own layer: the firmware's
    kbuild writes ``APP/build/.config`` from the preset's defconfig with ``app-config``
    merged in. Only the configuration is checked: the compile needs the firmware's CMSIS
    submodule, which a checkout without submodules lacks."""
    root = firmware_checkout()
    for tool in ("make", "gcc", "flex", "bison"):
        if shutil.which(tool) is None:
            text = f"needs {tool} (Debian make gcc flex bison)"
            if os.environ.get("CI") == "true":
                pytest.fail(f"CI must run this test; {text}")
            pytest.skip(text)
    app = tmp_path / "app"
    export_crazyflie_app(vehicle(name), app)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    run = subprocess.run(["make", "-C", str(app), f"CRAZYFLIE_BASE={root}"], cwd=elsewhere,
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert f"Merging {app}/app-config" in run.stdout, run.stdout[-2000:] + run.stderr[-2000:]
    config = (app / "build" / ".config").read_text().splitlines()
    assert platform in config
    assert "CONFIG_CONTROLLER_OOT=y" in config
    assert "CONFIG_APP_ENABLE=y" in config
    if option is not None:
        assert option in config
    assert not (elsewhere / "build").exists()  # $(PWD) would have built here
