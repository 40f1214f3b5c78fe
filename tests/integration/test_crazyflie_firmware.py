"""The Crazyflie firmware's controllers built into a Python extension by
rpfc.crazyflie.firmware: the firmware's own test_python controller and power-distribution
tests pass against it, a second build is a cache hit, the checkout is left untouched.

Needs swig, gcc, make, flex, bison and the Python headers, and a firmware checkout
($RPFC_CRAZYFLIE_FIRMWARE, else ../shared/crazyflie-firmware beside the repository):
skipped without them, except under CI=true, where a missing tool or checkout fails.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rpfc.crazyflie import firmware as cf
from rpfc.crazyflie.vehicles import vehicle
from rpfc.errors import ScenarioError

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
#: The firmware's own tests of what rpfc builds (the controllers and the power distribution).
FIRMWARE_TESTS = (
    "test_controller_pid.py",
    "test_controller_mellinger.py",
    "test_controller_brescianini.py",
    "test_controller_lee.py",
    "test_power_distribution.py",
)


def firmware_checkout() -> Path:
    """The checkout the tests build from; skips (fails under CI=true) without the tools."""
    env = os.environ.get(cf.FIRMWARE_ENV)
    path = Path(env) if env else ROOT.parent / "shared" / "crazyflie-firmware"
    problems = [f"the tools {', '.join(cf.missing_tools())}"] if cf.missing_tools() else []
    if not (path / "src").is_dir():
        problems.append(f"a firmware checkout at {path} (or {cf.FIRMWARE_ENV})")
    if problems:
        text = (f"missing {' and '.join(problems)}: install the Debian packages "
                f"{' '.join(cf.DEBIAN_PACKAGES)} (swig, flex, bison)")  # fmt: skip
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must run this test; {text}")
        pytest.skip(text)
    return path


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    return cf.build_extension(firmware_checkout(), tmp_path_factory.getbasetemp() / "cf-cache")


def _tree_listing(root: Path) -> list[tuple[str, int, int]]:
    out = []
    for dirpath, _, files in os.walk(root):
        for f in files:
            path = os.path.join(dirpath, f)
            st = os.stat(path)
            out.append((os.path.relpath(path, root), st.st_size, st.st_mtime_ns))
    return sorted(out)


def test_firmware_own_tests_pass_against_the_extension(build, tmp_path):
    src = build.firmware / "test_python"
    for name in FIRMWARE_TESTS:
        shutil.copy(src / name, tmp_path / name)
    (tmp_path / "pytest.ini").write_text("[pytest]\n")  # the copy is its own project
    env = dict(os.environ, PYTHONPATH=str(build.directory), PYTHONDONTWRITEBYTECODE="1")
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:randomly",
         *FIRMWARE_TESTS],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    # 4 controller tests and 10 power-distribution tests in this snapshot; at least one each.
    summary = proc.stdout.strip().splitlines()[-1]
    assert "passed" in summary, summary
    assert "failed" not in summary, summary
    assert int(summary.split()[0]) >= len(FIRMWARE_TESTS)


def test_second_build_is_cached_and_checkout_untouched(build, tmp_path_factory):
    before = _tree_listing(build.firmware)
    again = cf.build_extension(build.firmware, build.directory.parent)
    assert again.cached
    assert again.directory == build.directory
    assert again.digest == build.digest
    assert _tree_listing(build.firmware) == before  # no build/ folder, no changed file
    names = {p.name for p in build.directory.iterdir()}
    assert "cffirmware.py" in names
    assert any(n.startswith("_cffirmware") for n in names)
    assert (build.directory / "include" / "generated" / "autoconf.h").is_file()


def test_changed_source_is_rebuilt_elsewhere(build, tmp_path):
    """A copy of the checkout with one changed source has another digest: a new build."""
    copy = tmp_path / "fw"
    shutil.copytree(build.firmware, copy, ignore=shutil.ignore_patterns(".git", "build", "docs"))
    num = copy / "src" / "utils" / "src" / "num.c"
    num.chmod(0o644)
    num.write_text(num.read_text() + "\n/* changed */\n")
    assert cf.source_digest(copy) != build.digest


def test_loaded_module_steps_a_controller(build):
    module = cf.load_extension(build.firmware, build.directory.parent)
    assert Path(module.__file__).parent == build.directory
    ctrl = module.controllerMellinger_t()
    module.controllerMellingerInit(ctrl)
    control, setpoint = module.control_t(), module.setpoint_t()
    state, sensors = module.state_t(), module.sensorData_t()
    state.attitudeQuaternion.w = 1.0
    setpoint.mode.z = module.modeAbs
    module.controllerMellinger(ctrl, control, setpoint, sensors, state, 100)
    assert control.controlMode == module.controlModeLegacy
    assert control.thrust > 0.0  # at the height setpoint: the hover feedforward alone


def test_a_vehicles_propeller_setup_reaches_the_build(build):
    """The L250 preset's firmware option (legacy propellers) replaces the default setup in
    autoconf.h; an option the firmware's Kconfig does not know is refused by name."""
    legacy = vehicle("cf2x_L250")
    options = legacy.firmware_options
    b = cf.build_extension(build.firmware, build.directory.parent, options=options)
    assert b.digest != build.digest
    header = (b.directory / "include" / "generated" / "autoconf.h").read_text()
    assert "#define CONFIG_CRAZYFLIE_LEGACY_PROPELLERS 1" in header
    assert "CONFIG_CRAZYFLIE_21_PLUS" not in header
    default = (build.directory / "include" / "generated" / "autoconf.h").read_text()
    assert "#define CONFIG_CRAZYFLIE_21_PLUS 1" in default
    with pytest.raises(ScenarioError, match="did not accept 'CONFIG_NO_SUCH_SYMBOL=y'"):
        cf.build_extension(build.firmware, build.directory.parent,
                           options=["CONFIG_NO_SUCH_SYMBOL=y"])  # fmt: skip
