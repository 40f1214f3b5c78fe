"""Generated C against the Python step.

Tolerances: double within 1e-12 relative, float within 1e-5 relative, measured per
output channel against the largest magnitude of that channel over the run (u crosses
zero, where a pointwise relative error means nothing).
"""

from __future__ import annotations

import re
import subprocess
import zlib

import numpy as np
import pytest

import rpfc
from codegen_support import paper_file_with_limits, paper_with_limits
from rpfc.codegen import export_c, export_flight_controller
from rpfc.codegen.check import (
    STRICT_FLAGS,
    CController,
    CFlightController,
    build_shared,
    find_compiler,
)
from rpfc.control.law import initial_state, law_step
from rpfc.quadrotor.cascade import flight_control_initial_state, flight_control_step

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc/gcc/clang) found"),
]

TOL = {"double": 1e-12, "float": 1e-5}
# The float RPFC flight controller over a whole 100 s flight: sigma sums the increments
# q = S (A - I) x + S B u0 of 10,000 steps, and single precision rounds each q by about
# 6e-8 |q| with a consistent sign while the trajectory changes slowly, so the float
# controller's sigma drifts from the double design's (measured 2.2e-4 in the rotor
# commands at t = 100 s, 1.0e-5 at 20 s; the PFC flight controller, without an integral
# state, stays at 5e-7). The law itself meets 1e-5 (test above); this bound is the
# single-precision integration, not an implementation difference.
FLOAT_RPFC_FLIGHT_TOL = 1e-3
PAR = rpfc.QuadrotorParams()
S = rpfc.paper_switching_matrix()


def _controllers():
    mt = rpfc.quadrotor.translational_model(PAR, 0.01)
    mr = rpfc.quadrotor.rotational_model(PAR, 0.01)
    return {
        "pfc_t": rpfc.PFC(mt, (80, 90, 150), 0.2),
        "rpfc_t": rpfc.RPFC(mt, (80, 90, 150), 0.2, S, (100, 110, 200), 0.5, "zero"),
        "rpfc_r": rpfc.RPFC(mr, (15, 20, 100), 0.05, S, (15, 20, 100), 0.2, "decay"),
        "rpfc_di": rpfc.RPFC(
            rpfc.DiscreteModel.from_continuous([[0, 1], [0, -0.5]], [[0], [2]], [[1, 0]], 0.02),
            (5, 12, 30),
            0.1,
            [[1.0, 4.0]],
            (6, 15),
            0.3,
            "printed",
        ),
    }


def _close(ours, ref, tol):
    ours, ref = np.asarray(ours), np.asarray(ref)
    scale = np.maximum(np.abs(ref).max(axis=0), 1e-300)
    return float((np.abs(ours - ref).max(axis=0) / scale).max()) <= tol


OPTIONS = {
    "static": {},
    "runtime": {"runtime_gains": True},
    "sparse": {"eliminate_zeros": True},
}


@pytest.mark.parametrize("opts", list(OPTIONS))
@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("key", list(_controllers()))
def test_exported_step_equals_python_step(tmp_path, key, precision, opts):
    ctrl = _controllers()[key]
    d = ctrl.design
    res = export_c(ctrl, tmp_path, name=key, precision=precision, **OPTIONS[opts])
    c = CController(
        build_shared(res), key, d.model.n, d.model.m, precision, runtime_gains=opts == "runtime"
    )
    rng = np.random.default_rng(zlib.crc32(f"{key}/{precision}".encode()))  # stable seed
    x0 = rng.normal(size=d.model.n)
    c.reset(x0)
    state = initial_state(d, x0)
    U_c, U_p, extra_c, extra_p = [], [], [], []
    for _ in range(1000):
        x = rng.normal(size=d.model.n)
        yc = rng.normal(size=d.model.m)
        if precision == "float":  # both sides see the same (float-representable) inputs
            x, yc = x.astype(np.float32).astype(float), yc.astype(np.float32).astype(float)
        U_c.append(c.step(x, yc))
        assert c.status == 0
        u, state = law_step(d, state, x, yc)
        U_p.append(u)
        if isinstance(d, rpfc.RPFCDesign):
            z_c = c.field("sx_prev") - c.field("sigma") + c.field("q")  # z(k+1)
            extra_c.append(np.concatenate([c.field(n) for n in ("u0", "u1", "sigma")] + [z_c]))
            extra_p.append(np.concatenate([state.u0, state.u1, state.sigma, state.z]))
    assert _close(U_c, U_p, TOL[precision])
    if extra_c:
        assert _close(extra_c, extra_p, TOL[precision])


def _code(text):
    """C text without comments and string literals."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    return re.sub(r'"(\\.|[^"\\])*"', '""', text)


def test_generated_files_have_no_dynamic_memory_or_division_in_the_step(tmp_path):
    for key, ctrl in _controllers().items():
        res = export_c(ctrl, tmp_path / key, name=key)
        for path in res.files.values():
            text = path.read_text()
            assert not re.search(r"\b(malloc|calloc|realloc|free)\s*\(", text), path
        src = _code((tmp_path / key / f"{key}.c").read_text())
        assert "/" not in src  # the step uses +, -, * and comparisons only
        assert "#include <math.h>" not in src  # no unbounded input limit: no HUGE_VAL
        header = (tmp_path / key / f"{key}.h").read_text()
        for sym in (
            f"typedef double {key}_real;",
            f"{key.upper()}_NX",
            f"{key.upper()}_NU",
            f"{key.upper()}_NY",
            f"}} {key}_state;",
            f'#define {key.upper()}_DESIGN_HASH "{res.design_hash}"',
            f'#define {key.upper()}_RPFC_VERSION "{rpfc.__version__}"',
        ):
            assert sym in header, sym
        assert f"{key}_Kx" not in header  # the gains live in NAME.c: one copy at -O0 too


@pytest.mark.parametrize("precision", ["double", "float"])
def test_example_builds_with_make_and_runs(tmp_path, precision):
    ctrl = _controllers()["rpfc_t"]
    res = export_c(ctrl, tmp_path, name="ex", precision=precision)
    out = subprocess.run(["make", "-s", "example"], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""
    run = subprocess.run([str(tmp_path / "example")], capture_output=True, text=True)
    assert run.returncode == 0
    lines = run.stdout.strip().splitlines()
    y_final = float(lines[-1].split()[2])
    # independent check: the same closed loop in Python (y after 200 steps)
    m = ctrl.design.model
    c = rpfc.RPFC.from_design(ctrl.design)
    x = np.zeros(m.n)
    c.reset(x)
    for _ in range(201):
        u = c.step(x, np.ones(m.m))
        y0 = (m.C @ x)[0]
        x = m.A @ x + m.B @ u
    assert y_final == pytest.approx(y0, abs=2e-6)
    assert (res.out_dir / "CMakeLists.txt").exists()


class GainFormFlight:
    """The flight controller's step as the compiled engine computes it: both loops in the
    gain form (:func:`~rpfc.control.kernel.gain_law_into`, sigma summed with Kahan
    compensation), the tilt limit and thrust cap, the attitude command and the priority
    mixer, run as plain Python, for a design whose loops have no input limits. The
    generated C mirrors these functions line by line."""

    def __init__(self, design, x0):
        from rpfc.control.kernel import gain_law_reset, gain_pack
        from rpfc.quadrotor.dynamics import controller_states_into

        self.design = design
        self.packs = (gain_pack(design.translational), gain_pack(design.rotational))
        self.p = design.param_vector
        self.xs = (np.empty(6), np.empty(6))
        controller_states_into(np.asarray(x0, dtype=float), *self.xs)
        # per loop: sigma, S x(k-1), q(k-1), compensation, hold
        self.carried = [tuple(np.zeros(3) for _ in range(5)) for _ in range(2)]
        for L, xs, c in zip(self.packs, self.xs, self.carried, strict=True):
            gain_law_reset(L.S, xs, *c[:4])

    def step(self, x, yc):
        from rpfc.control.kernel import gain_law_into
        from rpfc.quadrotor.cascade import attitude_command_into
        from rpfc.quadrotor.dynamics import controller_states_into
        from rpfc.quadrotor.limits import limit_force_into, priority_mixer_into

        lim = self.design.limits
        controller_states_into(x, *self.xs)
        (LT, LR), (xt, xr), (ct, cr) = self.packs, self.xs, self.carried
        ut, ur, eta_c, oc, fa = np.empty(3), np.empty(3), np.empty(3), np.empty(4), np.empty(3)
        gain_law_into(*LT, *ct, xt, yc, np.empty(3), np.empty(3), ut)
        limit_force_into(ut, self.p, lim.max_tilt, lim.min_thrust, lim.max_thrust, fa)
        Fz = attitude_command_into(fa, self.p, eta_c)
        gain_law_into(*LR, *cr, xr, eta_c, np.empty(3), np.empty(3), ur)
        priority_mixer_into(Fz, ur, self.p, lim.omega_min, lim.omega_max, oc, np.empty(3))
        return oc


@pytest.mark.parametrize(
    ("ctrl", "precision"),
    [("rpfc", "double"), ("pfc", "double"), ("pfc", "float"), ("rpfc", "float")],
)
def test_flight_controller_against_python_cascade_on_a_paper_flight(tmp_path, ctrl, precision):
    """The whole paper flight, closed through the Python plant with C's commands; both
    references see the same inputs.

    In double the C is held to the gain form it mirrors (:class:`GainFormFlight`). The
    library's cascade (:func:`flight_control_step`, the paper form: z summed as in eq.
    37, uncompensated) is the reference where no sum runs for 10,000 steps, the PFC
    flight controller; for RPFC its z sum drifts from the compensated sigma of the gain
    form by rounding, measured 1.0e-11 relative in the rotor commands at t = 100 s (1.4e-13
    at 10 s) with this suite's numpy/OpenBLAS on an AMD EPYC, under 1e-12 on another host
    (the gain form against the paper form: tests/unit/test_kernel.py and the engine
    equality tests). In float the library's cascade is the reference.
    """
    from rpfc.quadrotor import hover_state, quadrotor_derivative, rk4_step

    scen = rpfc.paper_scenario(ctrl, 2)
    design = paper_with_limits(ctrl, 2)  # the paper's loops; the wide limits never act
    res = export_flight_controller(design, tmp_path, name="fc", precision=precision)
    c = CFlightController(build_shared(res), "fc", precision)
    t = np.arange(scen.simulation.samples) * scen.simulation.dt
    zc = scen.command.build()(t)
    F, M = scen.disturbance.build()(t)
    p = PAR.as_vector()
    x = hover_state(PAR)
    c.reset(x)
    st = flight_control_initial_state(design, x)
    gain = GainFormFlight(design, x) if precision == "double" else None
    ours, ref, gain_ref = [], [], []
    w = np.zeros(13)
    rnd = (lambda a: a.astype(np.float32).astype(float)) if precision == "float" else (lambda a: a)
    for k in range(t.size):  # the whole flight, closed through the Python plant with C's commands
        xin, zin = rnd(x), rnd(zc[k])  # both controllers see the same inputs
        oc = c.step(xin, zin)
        assert c.status == 0  # the limits never act
        out, st = flight_control_step(design, st, xin, zin)
        ours.append(oc)
        ref.append(out.rotor_command)
        if gain is not None:
            gain_ref.append(gain.step(xin, zin))
        w[0:4], w[4:7], w[7:10] = oc, F[k], M[k]
        x = rk4_step(quadrotor_derivative, x, w, p, 0.01)
    if precision == "double":
        assert _close(ours, gain_ref, TOL["double"])
    if (precision, ctrl) != ("double", "rpfc"):
        tol = FLOAT_RPFC_FLIGHT_TOL if (precision, ctrl) == ("float", "rpfc") else TOL[precision]
        assert _close(ours, ref, tol)
    assert np.all(np.isfinite(x))


def test_strict_flags_are_the_issue_flags():
    assert STRICT_FLAGS == ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")


def test_bad_export_arguments(tmp_path):
    ctrl = _controllers()["pfc_t"]
    with pytest.raises(rpfc.DesignError, match="name must be a C identifier"):
        export_c(ctrl, tmp_path, name="1bad-name")
    with pytest.raises(rpfc.DesignError, match="precision must be 'double' or 'float'"):
        export_c(ctrl, tmp_path, precision="half")
    with pytest.raises(rpfc.DesignError, match="expected a PFC, RPFC"):
        export_c("nope", tmp_path)


def test_cli_export_c(tmp_path, capsys):
    from rpfc.cli import main

    assert (
        main(
            [
                "export-c",
                "examples/double_integrator.toml",
                "--out",
                str(tmp_path / "a"),
                "--name",
                "di",
                "--precision",
                "float",
            ]
        )
        == 0
    )
    header = (tmp_path / "a" / "di.h").read_text()
    assert "typedef float di_real;" in header
    assert "#define DI_NX 2" in header
    assert (
        main(
            [
                "export-c",
                str(paper_file_with_limits(tmp_path)),
                "--flight-controller",
                "--out",
                str(tmp_path / "b"),
            ]
        )
        == 0
    )
    assert (tmp_path / "b" / "rpfc_flight.c").exists()
    flight = ["export-c", "scenarios/paper-rpfc-condition2.toml", "--flight-controller"]
    assert main([*flight, "--out", str(tmp_path / "e")]) == 2  # no rotor limits
    assert "[limits] max_tilt" in capsys.readouterr().err
    assert not (tmp_path / "e").exists()
    assert (
        main(
            [
                "export-c",
                "scenarios/paper-rpfc-condition2.toml",
                "--loop",
                "rotational",
                "--out",
                str(tmp_path / "c"),
            ]
        )
        == 0
    )
    assert "#define RPFC_ROTATIONAL_NX 6" in (tmp_path / "c" / "rpfc_rotational.h").read_text()
    assert (
        main(["export-c", "scenarios/paper-rpfc-condition2.toml", "--out", str(tmp_path / "d")])
        == 2
    )
    assert "needs --flight-controller" in capsys.readouterr().err


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("mode", ["none", "applied", "conditional", "backcalc"])
@pytest.mark.parametrize("rated", [False, True])
def test_exported_step_with_input_limits_equals_python_step(tmp_path, mode, rated, precision):
    """Bounds (one channel unbounded below), optional rate bounds and each anti-windup
    mode: the C step equals the Python step, and the bounds act on most steps."""
    dt = 0.01
    I3, Z3 = np.eye(3), np.zeros((3, 3))
    model = rpfc.DiscreteModel.from_continuous(
        np.block([[Z3, I3], [Z3, Z3]]), np.vstack([Z3, I3 / 0.5]), np.hstack([I3, Z3]), dt
    )
    lim = rpfc.InputLimits.of(3, [-2.0, -np.inf, -1.0], [2.0, 1.5, 1.0], 40.0 if rated else None)
    d = rpfc.design_rpfc(
        model, (80, 90, 150), 0.2, np.hstack([I3, 10 * I3]), (100, 110, 200), 0.5, "zero",
        input_limits=lim, anti_windup=mode,
    )  # fmt: skip
    res = export_c(d, tmp_path, name="lim", precision=precision)
    c = CController(build_shared(res), "lim", 6, 3, precision, limited=True)
    rng = np.random.default_rng(zlib.crc32(f"{mode}/{rated}/{precision}".encode()))
    x0 = rng.normal(size=6)
    c.reset(x0)
    state = initial_state(d, x0)
    U_c, U_p, S_c, S_p, active = [], [], [], [], []
    for _ in range(400):
        x, yc = rng.normal(scale=3.0, size=6), rng.normal(scale=3.0, size=3)
        if precision == "float":
            x, yc = x.astype(np.float32).astype(float), yc.astype(np.float32).astype(float)
        U_c.append(c.step(x, yc))
        u, state = law_step(d, state, x, yc)
        U_p.append(u)
        S_c.append(c.field("sigma"))
        S_p.append(state.sigma)
        active.append(state.active.any())
        assert c.status == (1 if active[-1] else 0)  # NAME_STATUS_SATURATED when a bound acted
    assert _close(U_c, U_p, TOL[precision])
    assert _close(S_c, S_p, TOL[precision])
    assert np.mean(active) > 0.3  # the limits act on most steps
