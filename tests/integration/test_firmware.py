"""The float exports cross-compiled for a Cortex-M4F and run bare-metal on QEMU's MPS2
AN386 board: over 500 steps of a paper flight's recorded inputs against Python (float
within 1e-5 relative, per channel against its largest magnitude), and flying the
nonlinear plant in the firmware for the whole 100 s (the position within a bound derived
from float's epsilon of the Python closed loop); the build files cross-compile and two
exports live in one CMake project.

Needs gcc-arm-none-eabi, libnewlib-arm-none-eabi and qemu-system-arm (and cmake for the
CMake tests): skipped without them, except under CI=true, where a missing tool fails.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import rpfc
from codegen_support import limits_scenario, paper_with_limits
from rpfc.codegen import export_c, export_flight_controller
from rpfc.codegen import firmware as fw
from rpfc.codegen.check import STATUS
from rpfc.codegen.firmware_loop import build_closed_loop_firmware, run_closed_loop
from rpfc.codegen.reference import (
    FlightReference,
    flight_step_status,
    hover_command,
    loop_step_status,
)
from rpfc.control.law import initial_state
from rpfc.quadrotor import hover_state, quadrotor_derivative, rk4_step
from rpfc.quadrotor.cascade import flight_control_initial_state, flight_control_step

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
STEPS = 500
FLOAT_TOL = 1e-5


def _require(missing: list[str], packages: str) -> None:
    if not missing:
        return
    text = f"missing {', '.join(missing)}: install the Debian packages {packages}"
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI must run this test; {text}")
    pytest.skip(text)


@pytest.fixture(scope="module")
def arm_tools():
    _require(fw.missing_tools(), " ".join(fw.DEBIAN_PACKAGES))


def _f32(a):
    return np.asarray(a, dtype=np.float32).astype(float)


@pytest.fixture(scope="module")
def recorded_flight():
    """500 steps of the paper's RPFC Condition-2 flight (Python controller, Python
    plant): the inputs the controller saw, rounded to float (what the firmware reads)."""
    scen = rpfc.paper_scenario("rpfc", 2)
    design = scen.flight_controller()
    par = design.params
    t = np.arange(STEPS) * scen.simulation.dt
    zc = scen.command.build()(t)
    F, M = scen.disturbance.build()(t)
    x = hover_state(par)
    st = flight_control_initial_state(design, x)
    X, ZC = [], []
    w = np.zeros(13)
    for k in range(STEPS):
        X.append(_f32(x))
        ZC.append(_f32(zc[k]))
        out, st = flight_control_step(design, st, X[-1], ZC[-1])
        w[0:4], w[4:7], w[7:10] = out.rotor_command, F[k], M[k]
        x = rk4_step(quadrotor_derivative, x, w, par.as_vector(), scen.simulation.dt)
    return np.array(X), np.array(ZC)


def _flight_reference(design, X, ZC):
    st = flight_control_initial_state(design, X[0])
    last = hover_command(design)
    outs, stats = [], []
    for x, zc in zip(X, ZC, strict=True):
        om, status, st, last = flight_step_status(design, st, last, x, zc)
        outs.append(om)
        stats.append(STATUS[status])
    return np.array(outs), np.array(stats)


def _rel(ours, ref):
    scale = np.maximum(np.abs(ref).max(axis=0), 1e-300)
    return float((np.abs(ours - ref).max(axis=0) / scale).max())


def _exports(tmp: Path):
    paper = paper_with_limits("rpfc", 2)  # the paper's loops, wide rotor limits
    limits = limits_scenario()
    return {
        "flight_paper": (paper, {}, paper),
        "flight_limits": (limits.flight_controller(), {}, limits),
        "flight_runtime_sparse": (
            paper,
            {"runtime_gains": True, "eliminate_zeros": True},
            paper,
        ),
        "rpfc_translational": (paper.translational, {}, None),
    }


@pytest.mark.parametrize("key", list(_exports(Path("."))))
def test_float_export_on_an_emulated_cortex_m4f_equals_python(
    arm_tools, recorded_flight, tmp_path, key
):
    design, opts, scen = _exports(tmp_path)[key]
    X, ZC = recorded_flight
    if scen is not None:
        res = export_flight_controller(scen, tmp_path / "x", name="fw", precision="float", **opts)
        states = X
        ref, ref_status = _flight_reference(design, X, ZC)
    else:
        res = export_c(design, tmp_path / "x", name="fw", precision="float", **opts)
        states = X[:, :6]
        st = initial_state(design, states[0])
        ref, ref_status, last = [], [], np.zeros(3)
        for x, zc in zip(states, ZC, strict=True):
            last, status, st = loop_step_status(design, st, last, x, zc)
            ref.append(last)
            ref_status.append(STATUS[status])
        ref, ref_status = np.array(ref), np.array(ref_status)
    obj = fw.cross_object(res)  # -Wdouble-promotion -Werror for the Cortex-M4F
    needs = fw.undefined_symbols(obj)
    assert not [s for s in needs if s.startswith("__aeabi_d")], needs
    assert "sqrtf" not in needs  # -fno-math-errno: one vsqrt.f32, no library call
    if scen is not None:  # the worst-case stack in NAME.c, and measured with libm
        assert fw.worst_stack(obj, "fw_step") >= fw.stack_usage(obj)["fw_step"]
    elf = fw.build_replay_firmware(res, states, ZC, out_dir=tmp_path)
    status, out = fw.run_firmware(elf, "float", timeout=60.0)
    assert out.shape == ref.shape
    assert not np.any(status >= STATUS["input_rejected"])
    np.testing.assert_array_equal(status, ref_status)
    assert _rel(out, ref) <= FLOAT_TOL


@pytest.fixture(scope="module")
def cmake_tool():
    _require([] if shutil.which("cmake") else ["cmake"], "cmake")


def _two_exports(root: Path):
    paper = paper_with_limits("rpfc", 2)
    export_flight_controller(paper, root / "fc", name="fc_a", precision="float")
    export_c(paper.translational, root / "tr", name="tr_b")
    (root / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.15)\nproject(two C)\n"
        "add_subdirectory(fc)\nadd_subdirectory(tr)\n"
    )


def _cmake(src: Path, build: Path, *args: str) -> None:
    for cmd in (
        ["cmake", "-S", str(src), "-B", str(build), *args],
        ["cmake", "--build", str(build)],
    ):
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]


def test_two_exports_build_in_one_cmake_project_on_the_host(cmake_tool, tmp_path):
    _two_exports(tmp_path)
    _cmake(tmp_path, tmp_path / "build")
    for exe in ("fc/fc_a_example", "tr/tr_b_example"):
        run = subprocess.run([str(tmp_path / "build" / exe)], capture_output=True, timeout=30)
        assert run.returncode == 0, exe
    assert (tmp_path / "build" / "fc" / "libfc_a.a").exists()


def test_two_exports_cross_compile_with_the_toolchain_file(cmake_tool, arm_tools, tmp_path):
    _two_exports(tmp_path)
    _cmake(
        tmp_path,
        tmp_path / "build",
        f"-DCMAKE_TOOLCHAIN_FILE={tmp_path / 'fc' / 'arm-none-eabi.cmake'}",
    )
    elf = tmp_path / "build" / "fc" / "fc_a_firmware.elf"
    assert elf.exists()
    assert not (tmp_path / "build" / "fc" / "fc_a_example").exists()
    out = fw.run_semihosted(elf, (), 30.0)
    assert "fc_a " + rpfc.__version__ in out
    assert out.count("status") == 5


def test_make_cross_compiles_the_library_and_the_firmware(arm_tools, tmp_path):
    res = export_c(rpfc.paper_scenario("rpfc", 2).flight_controller().rotational, tmp_path,
                   name="rot", precision="float")  # fmt: skip
    for target, cc in (("all", "arm-none-eabi-gcc"), ("firmware", "cc")):
        mcu = " ".join(fw.M4F_FLAGS)
        proc = subprocess.run(["make", "-s", target, f"CC={cc}", f"MCU={mcu}" if target == "all"
                               else "MCU=", "AR=arm-none-eabi-ar"], cwd=res.out_dir,
                              capture_output=True, text=True, timeout=120)  # fmt: skip
        assert proc.returncode == 0, proc.stderr
    out = fw.run_semihosted(tmp_path / "rot_firmware.elf", (), 30.0)
    assert out.count("status 0") == 5


@pytest.mark.parametrize(
    "cpu",
    [
        ("-mcpu=cortex-m7", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv5-d16"),
        ("-mcpu=cortex-m0", "-mthumb"),
    ],
    ids=["m7", "m0"],
)
def test_float_flight_export_cross_compiles_for_m7_and_m0(arm_tools, tmp_path, cpu):
    """No warning with -Wdouble-promotion -Wconversion, and no double helper, on an
    M7 (double FPU) and an M0 (no FPU: float in software, still no double)."""
    scen = rpfc.load_scenario(ROOT / "scenarios" / "realistic-limits.toml")
    res = export_flight_controller(scen, tmp_path, name="fw", precision="float")
    obj = fw.cross_object(res, cpu_flags=cpu, extra=("-Wdouble-promotion", "-Wconversion"))
    needs = fw.undefined_symbols(obj)
    assert not [s for s in needs if s.startswith("__aeabi_d")], needs
    assert "sqrtf" not in needs or "cortex-m0" in cpu[0]  # vsqrt.f32 inline on an FPU


#: Float's epsilon: the controller reads the true state rounded to float, a relative error
#: of eps/2 on the position alone (3e-7 m at 5 m); the closed loop carries an error of that
#: order. The bound: 4 eps times the largest position of the flight.
EPS_F = float(np.finfo(np.float32).eps)
LOOP_EPS_FACTOR = 4.0


def _python_closed_loop(design, scen, zc, F, M):
    """The Python reference flying the Python plant; the controller reads float inputs."""
    par = scen.plant_vehicle.as_vector()
    x = hover_state(design.params)
    ref = FlightReference(design)
    assert ref.reset(_f32(x)) == "ok"
    pos, status, w = [], [], np.zeros(13)
    for k in range(zc.shape[0]):
        pos.append(x[:3].copy())
        om, st = ref.step(_f32(x), _f32(zc[k]))
        status.append(STATUS[st])
        w[0:4], w[4:7], w[7:10] = om, F[k], M[k]
        x = rk4_step(quadrotor_derivative, x, w, par, scen.simulation.dt)
    return np.array(pos), np.array(status)


@pytest.mark.parametrize("key", ["realistic_limits", "paper_wide_limits"])
def test_float_flight_controller_flies_100_s_closed_loop_on_the_emulated_m4f(
    arm_tools, tmp_path, key
):
    """The whole 100 s flight with the plant in the firmware (double, RK4): the status of
    every printed step and the true position within 4 eps_f max|zeta| of Python."""
    if key == "realistic_limits":
        scen = limits_scenario()
        design = scen.flight_controller()
    else:
        scen, design = rpfc.paper_scenario("rpfc", 2), paper_with_limits("rpfc", 2)
    dt = scen.simulation.dt
    t = np.arange(scen.simulation.samples) * dt
    assert t[-1] >= 99.98  # the whole flight
    zc = scen.command.build()(t)
    F, M = scen.disturbance.build()(t)
    res = export_flight_controller(design, tmp_path / "x", name="fw", precision="float")
    elf = build_closed_loop_firmware(
        res, scen.plant_vehicle.as_vector(), hover_state(design.params), _f32(zc),
        np.hstack([F, M]), dt, out_dir=tmp_path,
    )  # fmt: skip
    ks, status, pos, refused = run_closed_loop(elf, timeout=600.0)
    ref_pos, ref_status = _python_closed_loop(design, scen, zc, F, M)
    assert ks[-1] * dt >= 99.9
    assert refused == 0
    np.testing.assert_array_equal(status, ref_status[ks])
    tol = LOOP_EPS_FACTOR * EPS_F * float(np.abs(ref_pos).max())
    assert float(np.abs(pos - ref_pos[ks]).max()) <= tol
