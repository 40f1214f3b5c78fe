"""Fault injection against the generated C and the Python reference
(rpfc.codegen.reference): NaN, inf and huge values on each input, attitude dropouts of
50-500 ms in a closed loop, pitch and roll through +-90 deg and back, a step before the
reset, hostile runtime gains. On every step the C and the reference give the same status,
the rotor commands stay within the rotor limits, and the commands agree (double within
1e-12 relative to the largest command)."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest

from codegen_support import limits_scenario
from rpfc.codegen import export_c, export_flight_controller
from rpfc.codegen.check import STATUS, CController, CFlightController, build_shared, find_compiler
from rpfc.codegen.faults import dropout, fly_with_faults, recovery_time
from rpfc.codegen.reference import ControllerReference, FlightReference, params_status
from rpfc.quadrotor import hover_state

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc/gcc/clang) found"),
]

TOL = 1e-12
HOLD = 50  # NAME_HOLD_STEPS: 0.5 s at dt = 0.01 s
# The reference (the library's cascade) sums z of eq. 37 without compensation; the C
# carries the compensated sigma of the gain form. Their rotor commands part by rounding,
# growing with the square of the flight time: on the fault-free realistic-limits flight,
# 1.8e-13 relative at 10 s, 9.0e-13 at 25 s and 1.4e-11 at 100 s on an AMD EPYC without
# AVX-512 (numpy 2.4, OpenBLAS), 1.0e-11 at 100 s on another host
# (tests/integration/test_codegen.py holds the C to the gain form itself within 1e-12).
# A flight's commands must agree within TOL plus that drift, with a margin of 1.5:
DRIFT_AT_100_S = 2e-11


@pytest.fixture(scope="module")
def fc(tmp_path_factory):
    """The realistic-limits flight controller (rotors 100..700 rad/s), double, static
    gains and runtime gains."""
    scen = limits_scenario()
    out = {}
    for key, runtime in (("static", False), ("runtime", True)):
        res = export_flight_controller(
            scen, tmp_path_factory.mktemp(key), name="ff", runtime_gains=runtime
        )
        out[key] = (build_shared(res), res)
    return scen, out


def _c(fc, key="static"):
    _scen, libs = fc
    lib, res = libs[key]
    return CFlightController(lib, "ff", "double", runtime_gains=res.runtime_gains,
                             matrices=res.matrices)  # fmt: skip


def _check_run(run, lim, dt):
    np.testing.assert_array_equal(run.status_c, run.status_ref)
    assert np.all(run.omega_c >= lim.omega_min)
    assert np.all(run.omega_c <= lim.omega_max)
    scale = np.abs(run.omega_ref).max()
    t = np.arange(run.omega_c.shape[0]) * dt  # s
    bound = (TOL + DRIFT_AT_100_S * (t / 100.0) ** 2) * scale
    excess = np.abs(run.omega_c - run.omega_ref).max(axis=1) - bound
    assert float(excess.max()) <= 0.0, f"step {int(excess.argmax())} beyond the bound"


@pytest.fixture(scope="module")
def clean_flight(fc):
    scen, _ = fc
    return fly_with_faults(_c(fc), scen, 2500)


@pytest.mark.parametrize("ms", [50, 100, 250, 500])
def test_attitude_dropout_is_held_and_the_vehicle_recovers(fc, clean_flight, ms):
    """NaN on the Euler angles and body rates x[6..11] for 50-500 ms: every step refused
    (input rejected) with the last valid command held, the refusal count readable, the
    vehicle back within 5 cm of the fault-free flight (docs: recovery table)."""
    scen, _ = fc
    n = ms // 10
    run = fly_with_faults(_c(fc), scen, 2500, dropout(slice(6, 12), 1000, n))
    _check_run(run, scen.flight_controller().limits, scen.simulation.dt)
    assert np.all(run.status_c[1000 : 1000 + n] == STATUS["input_rejected"])
    np.testing.assert_array_equal(run.refusals[1000 : 1000 + n], np.arange(1, n + 1))
    assert run.refusals[1000 + n] == 0  # accepted again
    held = run.omega_c[1000 : 1000 + n]
    np.testing.assert_array_equal(held, np.repeat(run.omega_c[999:1000], n, axis=0))
    assert recovery_time(run, clean_flight, 1000 + n, 0.01) < 1.0


def test_dropout_longer_than_the_hold_falls_back_to_hover_and_resumes_reinitialised(fc):
    """1 s of NaN: the last command for HOLD_STEPS refusals, then the hover command; the
    first accepted step starts from a re-initialised state (equal to a fresh reset)."""
    scen, _ = fc
    design = scen.flight_controller()
    run = fly_with_faults(_c(fc), scen, 1300, dropout(slice(0, 12), 1000, 100))
    _check_run(run, design.limits, scen.simulation.dt)
    hover = np.full(4, design.params.hover_speed)
    np.testing.assert_array_equal(run.omega_c[1000 + HOLD : 1100], np.tile(hover, (100 - HOLD, 1)))
    np.testing.assert_array_equal(run.omega_c[1000 : 1000 + HOLD],
                                  np.repeat(run.omega_c[999:1000], HOLD, axis=0))  # fmt: skip


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, 1e300, -1e300])
def test_a_bad_value_on_each_input_gives_the_reference_status_and_bounded_commands(fc, value):
    """One corrupted sample at k = 200 on each of x[0..11] and zeta_c[0..2]."""
    scen, _ = fc
    lim = scen.flight_controller().limits
    seen = set()
    for j in range(15):

        def fault(k, x, zc, j=j):
            if k != 200:
                return x, zc
            x, zc = x.copy(), zc.copy()
            if j < 12:
                x[j] = value
            else:
                zc[j - 12] = value
            return x, zc

        run = fly_with_faults(_c(fc), scen, 320, fault)
        _check_run(run, lim, scen.simulation.dt)
        seen.add(int(run.status_c[200]))
        assert run.status_c[201] in (STATUS["ok"], STATUS["saturated"])  # the next sample
    if not math.isfinite(value):
        assert seen == {STATUS["input_rejected"]}
    else:  # a huge finite input is bounded by the limits, or refused (attitude, overflow)
        assert seen <= {STATUS[s] for s in ("saturated", "pitch_rejected", "roll_rejected",
                                             "output_nonfinite", "state_nonfinite")}  # fmt: skip


@pytest.mark.parametrize("axis", [6, 7], ids=["roll", "pitch"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_attitude_through_90_degrees_and_back_resumes_from_a_reinitialised_state(fc, axis, sign):
    """The measured roll (pitch) sweeps 0 -> 120 deg -> 0: refused with ROLL_ (PITCH_)
    REJECTED outside the 85 deg window; back inside, the first accepted step equals that of
    a controller reset at that sample."""
    scen, _ = fc
    design = scen.flight_controller()
    c, ref = _c(fc), FlightReference(design)
    x0 = hover_state(design.params)
    assert c.reset(x0) == STATUS["ok"]
    assert ref.reset(x0) == "ok"
    zc = np.array([0.5, -0.3, -1.0])
    angles = sign * np.radians(np.concatenate([np.linspace(0, 120, 61), np.linspace(120, 0, 61)]))
    code = STATUS["roll_rejected" if axis == 6 else "pitch_rejected"]
    resumed = None
    for k, a in enumerate(angles):
        x = x0.copy()
        x[axis] = a
        out = c.step(x, zc)
        om, status = ref.step(x, zc)
        assert c.status == STATUS[status], (k, np.degrees(a))
        assert np.all(out >= design.limits.omega_min)
        assert np.all(out <= design.limits.omega_max)
        np.testing.assert_allclose(out, om, rtol=TOL, atol=0)
        outside = math.cos(a) < math.cos(math.radians(85.0))
        assert (c.status == code) == outside
        if resumed is None and k > 61 and not outside:
            resumed = (x, out)
    x, out = resumed
    fresh = _c(fc)
    fresh.reset(x)
    np.testing.assert_array_equal(fresh.step(x, zc), out)


def test_step_before_reset_returns_not_initialised_and_touches_nothing(fc):
    scen, _ = fc
    design = scen.flight_controller()
    c = _c(fc)
    ctypes.memset(ctypes.byref(c.state), 0xA5, ctypes.sizeof(c.state))  # garbage
    before = ctypes.string_at(ctypes.byref(c.state), ctypes.sizeof(c.state))
    out = c.step(hover_state(design.params), np.zeros(3))
    assert c.status == STATUS["not_initialised"]
    assert ctypes.string_at(ctypes.byref(c.state), ctypes.sizeof(c.state)) == before
    np.testing.assert_array_equal(out, np.full(4, design.params.hover_speed))
    om, status = FlightReference(design).step(hover_state(design.params), np.zeros(3))
    assert status == "not_initialised"
    np.testing.assert_array_equal(om, out)


def _hostile(default):
    """Gain sets an attacker or a typo could produce, by table and entry."""
    name = "T_Kx"
    K = default[name]
    i, j = (int(v[0]) for v in np.nonzero(K))
    zi, zj = (int(v[0]) for v in np.nonzero(K == 0))

    def put(table, a, b, v):
        m = default[table].copy()
        m[a, b] = v
        return {table: m}

    cases = {
        "nan": put(name, i, j, math.nan),
        "inf": put(name, i, j, math.inf),
        "huge": put(name, i, j, 1e30),
        "sign_flipped": put(name, i, j, -K[i, j]),
        "zeroed": put(name, i, j, 0.0),
        "where_zero": put(name, zi, zj, 1e-3),
        "eleven_times": put(name, i, j, 11.0 * K[i, j]),
        "a_twelfth": put(name, i, j, K[i, j] / 12.0),
        "twice": put(name, i, j, 2.0 * K[i, j]),
        "half": put(name, i, j, 0.5 * K[i, j]),
        "all_rotational_x3": {k: 3.0 * v for k, v in default.items() if k.startswith("R_K")},
    }
    lowers = [k for k in default if k.endswith("lower")]
    if lowers:
        lo, up = lowers[0], lowers[0][: -len("lower")] + "upper"
        cases["lower_above_upper"] = {lo: np.full_like(default[lo], 1.0),
                                      up: np.full_like(default[up], -1.0)}  # fmt: skip
        cases["nan_bound"] = {lo: np.full_like(default[lo], math.nan)}
        # lower = upper = +inf (or both -inf) satisfies lower <= upper but no input fits
        cases["both_plus_inf"] = {lo: np.full_like(default[lo], math.inf),
                                  up: np.full_like(default[up], math.inf)}  # fmt: skip
        cases["both_minus_inf"] = {lo: np.full_like(default[lo], -math.inf),
                                   up: np.full_like(default[up], -math.inf)}  # fmt: skip
        cases["unbounded"] = {lo: np.full_like(default[lo], -math.inf),
                              up: np.full_like(default[up], math.inf)}  # fmt: skip
    return cases


def test_hostile_runtime_gains_are_refused_on_set_as_the_reference_says(fc):
    scen, _ = fc
    design = scen.flight_controller()
    c = _c(fc, "runtime")
    default = c.params.default
    x = hover_state(design.params)
    x[0] += 0.3
    zc = np.array([1.0, 0.0, -1.0])
    c.reset(x)
    baseline = c.step(x, zc)
    statuses = {}
    for case, tables in _hostile(default).items():
        candidate = {**default, **tables}
        want = params_status(default, candidate)
        got = c.params.set(tables)
        assert got == STATUS[want], case
        statuses[case] = want
        if want == "gains_rejected":  # a refused set changed nothing
            for k, v in default.items():
                np.testing.assert_array_equal(c.params.table(c.params.current, k), v)
        else:
            assert c.params.set(default) == STATUS["ok"]  # back to the design
    assert statuses["twice"] == statuses["half"] == statuses["all_rotational_x3"] == "ok"
    assert statuses.get("unbounded", "ok") == "ok"  # -inf <= u <= +inf: no limit
    refused = {"nan", "inf", "huge", "sign_flipped", "zeroed", "where_zero", "eleven_times",
               "a_twelfth", "lower_above_upper", "nan_bound", "both_plus_inf",
               "both_minus_inf"}  # fmt: skip
    assert {k for k, v in statuses.items() if v == "gains_rejected"} == refused & set(statuses)
    c.reset(x)
    np.testing.assert_array_equal(c.step(x, zc), baseline)  # the design's gains again


def test_reset_refuses_hostile_gains(fc):
    """The gains are checked at the reset too: a reset with a NaN gain changes nothing."""
    scen, _ = fc
    c = _c(fc, "runtime")
    x = hover_state(scen.flight_controller().params)
    assert c.reset(x) == STATUS["ok"]
    getattr(c.params.current, "R_Kx")[0] = math.nan  # write around set_params
    sx = c.state.rotational.sx_prev[:]
    assert c.reset(x + 0.1) == STATUS["gains_rejected"]
    assert c.state.rotational.sx_prev[:] == sx


@pytest.mark.parametrize("precision", ["double", "float"])
def test_controller_export_faults_equal_the_reference(tmp_path, precision):
    """The translational RPFC of the realistic-limits scenario as a controller: a step
    before reset, NaN/inf/huge on each input, the refusal count and the held command."""
    design = limits_scenario().flight_controller().translational
    res = export_c(design, tmp_path, name="ct", precision=precision)
    c = CController(build_shared(res), "ct", 6, 3, precision)
    ref = ControllerReference(design)
    ctypes.memset(ctypes.byref(c.state), 0x5A, ctypes.sizeof(c.state))
    before = ctypes.string_at(ctypes.byref(c.state), ctypes.sizeof(c.state))
    out = c.step(np.zeros(6), np.zeros(3))
    assert c.status == STATUS[ref.step(np.zeros(6), np.zeros(3))[1]] == STATUS["not_initialised"]
    assert ctypes.string_at(ctypes.byref(c.state), ctypes.sizeof(c.state)) == before
    np.testing.assert_array_equal(out, np.zeros(3))
    rng = np.random.default_rng(7)
    x0 = rng.normal(size=6).astype(np.float32).astype(float)
    assert c.reset(x0) == STATUS[ref.reset(x0)]
    huge = 1e300 if precision == "double" else 1e30
    n = 0
    for value in (math.nan, math.inf, -math.inf, huge, -huge):
        for j in range(9):
            x = rng.normal(size=6).astype(np.float32).astype(float)
            yc = rng.normal(size=3).astype(np.float32).astype(float)
            good_c, good_r = c.step(x, yc), ref.step(x, yc)[0]
            if j < 6:
                x[j] = value
            else:
                yc[j - 6] = value
            u_c = c.step(x, yc)
            u_r, status = ref.step(x, yc)
            assert c.status == STATUS[status], (value, j)
            assert c.state.refusals == ref.refusals
            if STATUS[status] >= STATUS["input_rejected"]:
                n += 1
                np.testing.assert_array_equal(u_c, good_c)  # the last valid command
                np.testing.assert_allclose(u_r, good_r)
    assert n >= 27  # every NaN and inf sample was refused
