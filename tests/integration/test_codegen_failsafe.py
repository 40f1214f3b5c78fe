"""The exported step's fail-safe and the flight export with cascade limits, against
Python: the rotor commands (double within 1e-12 relative), the per-step status of
rpfc.codegen.reference, the hover fallback, the pitch refusal, the compile-time guard."""

from __future__ import annotations

import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest

import rpfc
from codegen_support import paper_with_limits
from rpfc.codegen import export_c, export_flight_controller
from rpfc.codegen.check import (
    STATUS,
    STRICT_FLAGS,
    CController,
    CFlightController,
    build_shared,
    find_compiler,
)
from rpfc.codegen.reference import (
    flight_reset_status,
    flight_step_status,
    hover_command,
    loop_reset_status,
    loop_step_status,
)
from rpfc.control.law import initial_state
from rpfc.quadrotor import hover_state, quadrotor_derivative, rk4_step
from rpfc.quadrotor.cascade import flight_control_initial_state

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc/gcc/clang) found"),
]

ROOT = Path(__file__).resolve().parents[2]
PAR = rpfc.QuadrotorParams()


def _limits_scenario():
    return rpfc.load_scenario(ROOT / "scenarios" / "realistic-limits.toml")


@pytest.fixture(scope="module")
def limited_fc(tmp_path_factory):
    """The realistic-limits flight controller, built once per option set."""
    scen = _limits_scenario()
    out = {}
    for key, opts in {
        "static": {},
        "runtime_sparse": {"runtime_gains": True, "eliminate_zeros": True},
    }.items():
        res = export_flight_controller(
            scen, tmp_path_factory.mktemp(key), name="lfc", **opts
        )  # fmt: skip
        out[key] = (build_shared(res), opts.get("runtime_gains", False))
    return scen, out


def _fly(c, design, scen, steps, command_scale, disturbance_scale):
    """Close the loop through the Python plant with the C commands; return the C and
    reference commands and statuses."""
    t = np.arange(steps) * scen.simulation.dt
    zc = scen.command.build()(t) * command_scale
    F, M = scen.disturbance.build()(t)
    p = design.params.as_vector()
    x = hover_state(design.params)
    c.reset(x)
    st = flight_control_initial_state(design, x)
    last = hover_command(design)
    ours, ref, s_c, s_p = [], [], [], []
    w = np.zeros(13)
    for k in range(steps):
        oc = c.step(x, zc[k])
        om, status, st, last = flight_step_status(design, st, last, x, zc[k])
        ours.append(oc)
        ref.append(om)
        s_c.append(c.status)
        s_p.append(STATUS[status])
        w[0:4], w[4:7], w[7:10] = oc, F[k] * disturbance_scale, M[k] * disturbance_scale
        x = rk4_step(quadrotor_derivative, x, w, p, scen.simulation.dt)
    return np.array(ours), np.array(ref), np.array(s_c), np.array(s_p)


@pytest.mark.parametrize("key", ["static", "runtime_sparse"])
@pytest.mark.parametrize(("command_scale", "disturbance_scale"), [(1.0, 1.0), (4.0, 3.0)])
def test_flight_export_with_cascade_limits_equals_python(
    limited_fc, key, command_scale, disturbance_scale
):
    """The realistic limits (tilt 45 deg, thrust cap, rotors 100..700 rad/s, "applied"
    anti-windup in both loops), on the paper's flight and on a 4x command with 3x the
    disturbance, where the limits act: C equals the Python cascade and its statuses."""
    scen, libs = limited_fc
    lib, runtime = libs[key]
    design = scen.flight_controller()
    c = CFlightController(lib, "lfc", "double", runtime_gains=runtime)
    ours, ref, s_c, s_p = _fly(c, design, scen, 2000, command_scale, disturbance_scale)
    scale = np.abs(ref).max(axis=0)
    assert float((np.abs(ours - ref).max(axis=0) / scale).max()) <= 1e-12
    np.testing.assert_array_equal(s_c, s_p)
    lim = design.limits
    assert np.all(ours >= lim.omega_min)
    assert np.all(ours <= lim.omega_max * (1 + 1e-12))
    if command_scale > 1.0:
        assert np.mean(s_c == STATUS["saturated"]) > 0.2  # the limits act


@pytest.mark.parametrize("mode", ["none", "applied", "conditional", "backcalc"])
def test_flight_export_loop_limits_and_anti_windup_on_random_steps(tmp_path, mode):
    """Box limits on both loops (each anti-windup mode) plus the cascade limits, random
    states and commands: C equals Python step for step, statuses too."""
    base = _limits_scenario().flight_controller()
    t_lim = rpfc.InputLimits.of(3, [-3.0, -3.0, -4.0], [3.0, 3.0, 2.0])
    r_lim = rpfc.InputLimits.of(3, -0.05, 0.05, rate=2.0)

    def redesign(d, lim):
        p = d.pfc
        return rpfc.design_rpfc(
            p.model, p.coincidence_points, p.time_constant, d.switching_matrix,
            d.sigma_coincidence_points, d.sigma_time_constant, d.sigma_reference,
            input_limits=lim, anti_windup=mode,
        )  # fmt: skip

    from rpfc.quadrotor.cascade import FlightControllerDesign

    design = FlightControllerDesign(
        redesign(base.translational, t_lim), redesign(base.rotational, r_lim),
        base.params, base.limits,
    )  # fmt: skip
    res = export_flight_controller(design, tmp_path, name="rfc")
    c = CFlightController(build_shared(res), "rfc", "double")
    rng = np.random.default_rng(zlib.crc32(mode.encode()))
    x = hover_state(PAR)
    c.reset(x)
    st = flight_control_initial_state(design, x)
    last = hover_command(design)
    ours, ref, s_c, s_p = [], [], [], []
    for _ in range(600):
        x = hover_state(PAR)
        x[:6] += rng.normal(scale=2.0, size=6)
        x[6:9] += rng.normal(scale=0.3, size=3)
        x[9:12] += rng.normal(scale=1.0, size=3)
        zc = rng.normal(scale=5.0, size=3)
        ours.append(c.step(x, zc))
        om, status, st, last = flight_step_status(design, st, last, x, zc)
        ref.append(om)
        s_c.append(c.status)
        s_p.append(STATUS[status])
        sig = st.translational.sigma
        atol = 1e-12 * (1 + np.abs(sig).max())
        np.testing.assert_allclose(c.state.translational.sigma[:], sig, rtol=1e-12, atol=atol)
    ours, ref = np.array(ours), np.array(ref)
    assert float((np.abs(ours - ref).max(axis=0) / np.abs(ref).max(axis=0)).max()) <= 1e-12
    assert s_c == s_p
    assert np.mean(np.array(s_c) == STATUS["saturated"]) > 0.5


@pytest.fixture(scope="module")
def paper_fc(tmp_path_factory):
    design = paper_with_limits("rpfc", 2)
    res = export_flight_controller(design, tmp_path_factory.mktemp("pfc"), name="pfc_fc")
    return design, build_shared(res)


def test_flight_refuses_bad_inputs_with_the_last_valid_command_and_keeps_its_state(paper_fc):
    design, lib = paper_fc
    c = CFlightController(lib, "pfc_fc", "double")
    x = hover_state(PAR)
    c.reset(x)
    good = c.step(x, np.array([1.0, 0.0, -1.0]))
    assert c.status == STATUS["ok"]
    sigma = c.state.translational.sigma[:]
    cases = {
        "input_rejected": (np.where(np.arange(16) == 2, np.nan, x), np.zeros(3)),
        "input_rejected ": (x, np.array([0.0, np.inf, 0.0])),
        "output_nonfinite": (np.where(np.arange(16) == 0, 1e308, x), np.zeros(3)),
    }
    for status, (xb, zb) in cases.items():
        out = c.step(xb, zb)
        assert c.status == STATUS[status.strip()], status
        np.testing.assert_array_equal(out, good)  # held: fewer refusals than HOLD_STEPS
        assert c.state.translational.sigma[:] == sigma  # the refused step changed nothing
        _, ref_status, _, _ = flight_step_status(
            design, flight_control_initial_state(design, x), good, xb, zb
        )
        assert ref_status == status.strip()
    # the rotor speeds x[12..15] are not read: a NaN there is no reason to stop
    xr = x.copy()
    xr[12:16] = np.nan
    c.step(xr, np.zeros(3))
    assert c.status == STATUS["ok"]


@pytest.mark.parametrize("pitch_deg", [85.5, 90.0, -89.0, 120.0])
def test_flight_refuses_pitch_near_90_degrees(paper_fc, pitch_deg):
    _design, lib = paper_fc
    c = CFlightController(lib, "pfc_fc", "double")
    x = hover_state(PAR)
    c.reset(x)
    x[7] = np.radians(pitch_deg)
    out = c.step(x, np.zeros(3))
    assert c.status == STATUS["pitch_rejected"]
    np.testing.assert_array_equal(out, np.full(4, PAR.hover_speed))
    x[7] = np.radians(84.0)  # below the margin: a command (whatever it is), not refused
    c.step(x, np.zeros(3))
    assert c.status in (STATUS["ok"], STATUS["saturated"])


def test_controller_keeps_the_last_valid_command_and_checks_only_read_inputs(tmp_path):
    """A PFC whose state gain has zero columns: with structural zeros eliminated a NaN
    in an unread state is accepted; a NaN in a read one is refused, the output stays
    at the last valid command, and the reference agrees."""
    m = rpfc.DiscreteModel.from_continuous(
        [[0, 1, 0], [0, 0, 0], [0, 0, -1]], [[0], [1], [0]], [[1, 0, 0]], 0.01
    )
    d = rpfc.PFC(m, (80, 90, 150), 0.2).design
    res = export_c(d, tmp_path, name="zc", eliminate_zeros=True)
    c = CController(build_shared(res), "zc", 3, 1, "double")
    c.reset(np.zeros(3))
    st = initial_state(d, np.zeros(3))
    u_good = c.step([0.1, 0.0, 0.0], [1.0])
    assert c.status == STATUS["ok"]
    used = [j for j in range(3) if d.Kx[0, j] != 0.0]
    assert used == [0, 1]  # the decoupled third state has a zero gain
    for j in range(3):
        x = np.array([0.1, 0.0, 0.0])
        x[j] = np.nan
        out = c.step(x, [1.0])
        u_ref, status, _ = loop_step_status(d, st, u_good, x, [1.0], x_used=used)
        assert c.status == STATUS[status]
        if j in used:
            assert status == "input_rejected"
            np.testing.assert_array_equal(out, u_good)
        else:
            np.testing.assert_allclose(out, u_ref, rtol=1e-12)
    big = c.step([1e308, 1e308, 0.0], [1e308])
    assert c.status == STATUS["output_nonfinite"]
    np.testing.assert_array_equal(big, c.field("u_last"))


@pytest.mark.parametrize(
    "flags",
    [
        ("-ffast-math",),
        ("-funsafe-math-optimizations",),
        ("-fassociative-math", "-fno-signed-zeros", "-fno-trapping-math"),  # __ASSOCIATIVE_MATH__
        ("-ffinite-math-only",),  # __FINITE_MATH_ONLY__ 1
        ("-fno-signed-zeros",),  # __NO_SIGNED_ZEROS__
    ],
    ids=["fast-math", "unsafe-math", "associative-math", "finite-math-only", "no-signed-zeros"],
)
@pytest.mark.parametrize("kind", ["flight", "controller"])
def test_fast_math_flags_are_refused_unless_opted_in(tmp_path, flags, kind):
    """Each flag that defines __FAST_MATH__, __ASSOCIATIVE_MATH__, __FINITE_MATH_ONLY__ or
    __NO_SIGNED_ZEROS__ (gcc -dM -E) stops the build with the #error naming the opt-in."""
    if kind == "flight":
        export_flight_controller(paper_with_limits(), tmp_path, name="fm")
    else:
        export_c(paper_with_limits().translational, tmp_path, name="fm", precision="float")
    cc = find_compiler()
    src = str(tmp_path / "fm.c")
    base = [cc, *STRICT_FLAGS, "-O2", "-c", "-o", str(tmp_path / "fm.o"), src]
    macros = subprocess.run(
        [cc, *flags, "-dM", "-E", "-"], input="", capture_output=True, text=True
    ).stdout
    assert any(
        m in macros
        for m in ("__FAST_MATH__", "__ASSOCIATIVE_MATH__", "__NO_SIGNED_ZEROS__",
                  "__FINITE_MATH_ONLY__ 1")
    )  # fmt: skip
    refused = subprocess.run([*base, *flags], capture_output=True, text=True)
    assert refused.returncode != 0
    assert "#error" in refused.stderr
    assert "FM_ALLOW_FAST_MATH" in refused.stderr
    allowed = subprocess.run(
        [*base, *flags, "-DFM_ALLOW_FAST_MATH"], capture_output=True, text=True
    )
    assert allowed.returncode == 0, allowed.stderr
    assert subprocess.run(base, capture_output=True).returncode == 0  # and without the flags


def test_flight_reset_refuses_a_bad_initial_state_and_changes_nothing(paper_fc):
    _design, lib = paper_fc
    c = CFlightController(lib, "pfc_fc", "double")
    x = hover_state(PAR)
    x[0] = 0.3
    assert c.reset(x) == STATUS["ok"] == c.status
    sx_prev = c.state.translational.sx_prev[:]
    assert sx_prev[0] != 0.0  # S x0 of the translational loop reads x0[0]
    bad = {
        "input_rejected": np.where(np.arange(16) == 4, np.nan, x),
        "input_rejected ": np.where(np.arange(16) == 11, np.inf, x),
        "pitch_rejected": np.where(np.arange(16) == 7, np.radians(89.0), x),
    }
    for status, xb in bad.items():
        assert c.reset(xb) == STATUS[status.strip()], status
        assert flight_reset_status(xb) == status.strip()
        assert c.state.translational.sx_prev[:] == sx_prev  # the refused reset changed nothing
    xr = hover_state(PAR)  # the rotor speeds x0[12..15] are not read
    xr[12:16] = np.nan
    assert c.reset(xr) == STATUS["ok"] == STATUS[flight_reset_status(xr)]
    assert c.state.translational.sx_prev[:] == [0.0, 0.0, 0.0]


def test_controller_reset_checks_only_the_states_s_reads(tmp_path):
    """An RPFC whose switching matrix reads states 0 and 1 of three: a NaN in x0[2] is
    accepted, one in x0[0] or x0[1] refused (the state unchanged), as the reference
    says; a PFC reset reads no state."""
    m = rpfc.DiscreteModel.from_continuous(
        [[0, 1, 0], [0, 0, 0], [0, 0, -1]], [[0], [1], [0]], [[1, 0, 0]], 0.01
    )
    d = rpfc.RPFC(m, (80, 90, 150), 0.2, [[1.0, 10.0, 0.0]], (100, 110, 200), 0.5).design
    res = export_c(d, tmp_path, name="rz", eliminate_zeros=True)
    c = CController(build_shared(res), "rz", 3, 1, "double")
    assert c.reset([0.2, 0.1, 0.0]) == STATUS["ok"]
    sx_prev = c.field("sx_prev")
    np.testing.assert_allclose(sx_prev, [0.2 + 10.0 * 0.1], rtol=1e-15)
    for j in range(3):
        x0 = np.array([0.2, 0.1, 0.0])
        x0[j] = np.nan
        status = loop_reset_status(d, x0, s_used=[0, 1])
        assert c.reset(x0) == STATUS[status]
        if j < 2:
            assert status == "input_rejected"
            np.testing.assert_array_equal(c.field("sx_prev"), sx_prev)
        else:
            assert status == "ok"
    pfc = rpfc.PFC(m, (80, 90, 150), 0.2).design
    cp = CController(build_shared(export_c(pfc, tmp_path / "p", name="pz")), "pz", 3, 1, "double")
    assert cp.reset([np.nan] * 3) == STATUS["ok"] == STATUS[loop_reset_status(pfc, [np.nan] * 3)]


def test_state_nonfinite_alone_refuses_the_step_with_a_finite_clipped_command(tmp_path):
    """An RPFC with input limits at x = 1e308: u0 = Kx x overflows to -inf while S x and
    u1 stay finite, so the clipped command is finite (-1) but the carried u0 is not: the
    step is refused as state non-finite, the output stays at the last valid command and
    the state is unchanged."""
    m = rpfc.DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    d = rpfc.design_rpfc(
        m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5, "zero",
        input_limits=(-1.0, 1.0), anti_windup="applied",
    )  # fmt: skip
    big = np.finfo(float).max
    assert abs(d.pfc.Kx[0, 0]) > big / 1e308  # u0 = Kx x overflows
    assert abs(d.switching_matrix[0, 0]) < big / 1e308  # S x does not
    c = CController(build_shared(export_c(d, tmp_path, name="sn")), "sn", 2, 1, "double")
    assert c.reset([0.0, 0.0]) == STATUS["ok"]
    good = c.step([0.1, 0.0], [1.0])
    sigma = c.field("sigma")
    out = c.step([1e308, 0.0], [1.0])
    assert c.status == STATUS["state_nonfinite"]
    np.testing.assert_array_equal(out, good)
    np.testing.assert_array_equal(c.field("sigma"), sigma)
    c.step([0.1, 0.0], [1.0])  # and the next good sample is a normal step
    assert c.status in (STATUS["ok"], STATUS["saturated"])
