"""The plant across the flights of a block (structure of arrays): each flight's step is
that of the one-flight integrators, bit for bit, whatever the mix of integrators and
periods; the vector maths' sin/cos from one reduction are the vector sin and cos."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rpfc._jit import HAVE_NUMBA, jitted, vector_function
from rpfc.quadrotor.dynamics import (
    LANE_PARAMETERS,
    attitude_trig_lanes,
    hover_state,
    lane_parameters_into,
    quadrotor_derivative,
)
from rpfc.quadrotor.integrators import euler_step, rk4_step, step_lanes
from rpfc.quadrotor.params import QuadrotorParams

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not available")


def _flights(n: int, seed: int = 3):
    rng = np.random.default_rng(seed)
    par = QuadrotorParams()
    x = np.array([hover_state(par) for _ in range(n)])
    x[:, 3:6] = rng.uniform(-2, 2, (n, 3))
    x[:, 6:9] = rng.uniform(-1.2, 1.2, (n, 3))
    x[:, 9:12] = rng.uniform(-3, 3, (n, 3))
    x[:, 12:] += rng.uniform(-60, 60, (n, 4))
    w = np.zeros((n, 13))
    w[:, :4] = x[:, 12:] + rng.uniform(-40, 40, (n, 4))
    w[:, 4:] = rng.uniform(-0.3, 0.3, (n, 9))
    p = np.array([par.as_vector() for _ in range(n)])
    p[:, 0] *= rng.uniform(0.9, 1.3, n)  # mass
    dt = rng.choice([1e-3, 1e-2, 2.5e-3], n)
    rk4 = rng.random(n) < 0.5
    rk4[:2] = True, False
    return x, w, p, dt, rk4


def _lanes_step(step, x, w, p, dt, rk4):
    n = x.shape[0]
    X = np.ascontiguousarray(x.T)
    lane = np.empty((LANE_PARAMETERS, n))
    for f in range(n):
        lane_parameters_into(p[f], lane, f)
    k, tmp, trig = np.zeros((4, 16, n)), np.zeros((16, n)), np.zeros((6, n))
    step(X, np.ascontiguousarray(w.T), lane, dt, rk4, k, tmp, trig, n, False)
    return X.T


def _one_by_one(x, w, p, dt, rk4):
    return np.array(
        [
            (rk4_step if rk4[f] else euler_step)(quadrotor_derivative, x[f], w[f], p[f], dt[f])
            for f in range(x.shape[0])
        ]
    )


def test_step_lanes_is_each_flights_own_step_bit_for_bit():
    x, w, p, dt, rk4 = _flights(7)
    assert np.array_equal(_lanes_step(step_lanes, x, w, p, dt, rk4), _one_by_one(x, w, p, dt, rk4))


@needs_numba
def test_compiled_step_lanes_is_each_flights_own_step_bit_for_bit():
    x, w, p, dt, rk4 = _flights(67)  # more than a vector's width, with a remainder
    got = _lanes_step(jitted(step_lanes), x, w, p, dt, rk4)
    assert np.array_equal(got, _one_by_one(x, w, p, dt, rk4))


@needs_numba
def test_ieee_trig_is_the_librarys_at_every_angle():
    """Compiled with the IEEE library, the fix-up of large angles compiles away and every
    value is still math.cos / math.sin, bit for bit (large, inf and NaN included)."""
    rng = np.random.default_rng(12)
    a = np.concatenate([rng.uniform(-4.0, 4.0, 3_000), [1e5, -3e7, 1e300, np.inf, -np.inf]])
    a = np.concatenate([a, [np.nan, 0.0, -0.0, 5e-320, 2.0**-30]])
    n = a.size // 3
    x = np.zeros((16, n))
    x[6:9] = a[: 3 * n].reshape(3, n)
    trig = np.empty((6, n))
    jitted(attitude_trig_lanes)(x, trig, n)
    for i in range(3):
        for f in range(n):
            v = x[6 + i, f]
            c, s = trig[2 * i, f], trig[2 * i + 1, f]
            if math.isnan(v) or math.isinf(v):
                assert math.isnan(c)
                assert math.isnan(s)
            else:
                assert (c, s) == (math.cos(v), math.sin(v))
                assert math.copysign(1.0, s) == math.copysign(1.0, math.sin(v))  # -0.0


@needs_numba
def test_vector_trig_is_the_vector_sin_and_cos():
    rng = np.random.default_rng(11)
    k = np.arange(-3000, 3001) * (math.pi / 4)  # the reduction's worst cases
    a = np.concatenate([rng.uniform(-math.pi, math.pi, 20_000), rng.uniform(-9e4, 9e4, 5_000), k])
    a = np.concatenate([a, np.nextafter(k, np.inf), np.nextafter(k, -np.inf), [0.0, -0.0]])
    a = np.concatenate([a, [1e5, -3e7, 1e300, np.inf, -np.inf, np.nan]])  # the library's
    a = a[: a.size // 3 * 3]
    n = a.size // 3
    x = np.zeros((16, n))
    x[6:9] = a.reshape(3, n)
    trig = np.empty((6, n))
    jitted(attitude_trig_lanes, "vector")(x, trig, n)
    vsin, vcos = vector_function("sin"), vector_function("cos")
    for i in range(3):
        angles = x[6 + i]
        want_c = np.array([vcos(v) for v in angles])
        want_s = np.array([vsin(v) for v in angles])
        assert np.array_equal(trig[2 * i], want_c, equal_nan=True)
        assert np.array_equal(trig[2 * i + 1], want_s, equal_nan=True)
    big = ~(np.abs(x[6:9]) < 1e5)
    assert big.sum() == 6  # those six: the library's values
    lib = [math.cos(v) if math.isfinite(v) else math.nan for v in x[6:9][big]]
    assert np.array_equal(trig[0::2][big], lib, equal_nan=True)


@needs_numba
@pytest.mark.parametrize("scale", [0.5, 3.0, 2e5])  # no reduction, reduced, the library's
def test_vector_loop_states_within_a_few_ulp_of_the_library(scale):
    from rpfc.quadrotor.dynamics import controller_states_into

    rng = np.random.default_rng(5)
    vec = jitted(controller_states_into, "vector")
    for _ in range(200):
        x = rng.uniform(-1, 1, 16)
        x[6:8] = rng.uniform(-scale, scale, 2)
        if abs(math.cos(x[7])) < 1e-3:  # tan(Theta) ill-conditioned near +-90 deg
            continue
        want_t, want_r = np.empty(6), np.empty(6)
        got_t, got_r = np.empty(6), np.empty(6)
        c_want = controller_states_into(x, want_t, want_r)
        c_got = vec(x, got_t, got_r)
        assert np.array_equal(got_t, want_t)
        np.testing.assert_allclose(got_r, want_r, rtol=1e-14, atol=1e-15)
        assert c_got == pytest.approx(c_want, rel=1e-15, abs=1e-16)
