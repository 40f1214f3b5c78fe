"""The controls across the flights of a block (structure of arrays, flight index last):
each flight's values are those of the one-flight functions, bit for bit, compiled (the
loops over the flights vectorised) and as plain Python."""

from __future__ import annotations

import numpy as np
import pytest

from rpfc._jit import HAVE_NUMBA, jitted
from rpfc.control.kernel import gain_law_column, gain_law_into
from rpfc.quadrotor.cascade import attitude_command_into, mixer_into
from rpfc.quadrotor.dynamics import (
    attitude_trig_lanes,
    controller_states_into,
    controller_states_trig_into,
    hover_state,
)
from rpfc.quadrotor.integrators import step_lanes, step_lanes_trig
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.sim.sample_controls import attitude_command_lanes, mixer_lanes  # marks the helpers

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not available")
COMPILED = [False, pytest.param(True, marks=needs_numba)]


def _maybe(fn, compiled):
    return jitted(fn) if compiled else fn


def _law_column_py(m, n, rp, Kx, Kc, S, Ks, AmI, Bm, sig, sxp, q, comp, hold, x, yc, u0, u1, u, N):
    for f in range(N):
        gain_law_column(
            m, n, rp, Kx, Kc, S, Ks, AmI, Bm, sig, sxp, q, comp, hold, x, yc, u0, u1, u, f
        )


@pytest.mark.parametrize("compiled", COMPILED)
def test_gain_law_column_is_each_flights_gain_law_bit_for_bit(compiled):
    rng = np.random.default_rng(7)
    N, m, n = 67, 3, 6  # more than a vector's width, with a remainder
    rp = rng.random(N) < 0.6
    gains = [rng.normal(size=(m, k, N)) for k in (n, m, n, m, n, m)]
    state = [rng.normal(size=(m, N)) for _ in range(4)]  # sigma, S x(k-1), q, comp
    hold = (rng.random((m, N)) < 0.3).astype(float)
    law = _maybe(_law_column_py, compiled)
    rows = [[a[..., f].copy() for a in state] for f in range(N)]
    for _ in range(4):  # a few steps: the carried state too
        x, yc = rng.normal(size=(n, N)), rng.normal(size=(m, N))
        u0, u1, u = np.empty((m, N)), np.empty((m, N)), np.empty((m, N))
        law(m, n, rp, *gains, *state, hold, x, yc, u0, u1, u, N)
        for f in range(N):
            g = [a[..., f].copy() for a in gains]
            w0, w1, w = np.empty(m), np.empty(m), np.empty(m)
            gain_law_into(
                rp[f], *g, *rows[f], hold[:, f].copy(), x[:, f].copy(), yc[:, f].copy(), w0, w1, w
            )
            for got, want in zip((u0, u1, u), (w0, w1, w), strict=True):
                assert np.array_equal(got[:, f], want)
            for got, want in zip(state, rows[f], strict=True):
                assert np.array_equal(got[:, f], want)


def _forces(N, rng):
    f = rng.normal(0.0, 3.0, (3, N))
    par = QuadrotorParams()
    f[2, 0] = par.mass * par.gravity  # f_z = 0 (Theta_c from the sign of f_x)
    f[:, 1] = (0.0, 0.0, par.mass * par.gravity)  # F_z = 0
    f[:, 2] = (0.0, 1.0, par.mass * par.gravity)  # f_z = 0, f_x = 0
    f[:, 3] = (np.nan, 0.0, 0.0)
    return f


@pytest.mark.parametrize("compiled", COMPILED)
def test_attitude_command_lanes_is_each_flights_command_bit_for_bit(compiled):
    rng = np.random.default_rng(8)
    N = 41
    f_u = _forces(N, rng)
    masses = [QuadrotorParams().mass] * 4 + list(rng.uniform(0.4, 0.7, N - 4))  # 4: _forces'
    p = np.array([QuadrotorParams(mass=mass).as_vector() for mass in masses]).T
    eta, thrust, work = np.empty((3, N)), np.empty(N), np.empty((3, N))
    _maybe(attitude_command_lanes, compiled)(f_u, np.ascontiguousarray(p), eta, thrust, work, N)
    for f in range(N):
        want = np.empty(3)
        Fz = attitude_command_into(f_u[:, f].copy(), p[:, f].copy(), want)
        assert np.array_equal(eta[:, f], want, equal_nan=True)
        assert np.array_equal(thrust[f], Fz, equal_nan=True)
    assert eta[1, 0] == -np.copysign(0.5 * np.pi, f_u[0, 0])  # f_z = 0 (84)
    assert eta[:, 1].tolist() == [0.0, 0.0, 0.0]
    assert thrust[1] == 0.0


@pytest.mark.parametrize("compiled", COMPILED)
def test_mixer_lanes_is_each_flights_mixer_bit_for_bit(compiled):
    rng = np.random.default_rng(9)
    N = 37
    par = QuadrotorParams()
    Fz = rng.uniform(0.0, 2.0, N) * par.mass * par.gravity
    moment = rng.normal(0.0, 0.05, (3, N))
    moment[:, 0] = (0.0, 0.0, 50.0)  # clipped: a negative squared speed
    Fz[1] = np.nan
    p = np.ascontiguousarray(np.array([par.as_vector()] * N).T)
    oc, clipped = np.empty((4, N)), np.empty(N, dtype=np.bool_)
    _maybe(mixer_lanes, compiled)(Fz, moment, p, oc, clipped, N)
    for f in range(N):
        want = np.empty(4)
        was = mixer_into(Fz[f], moment[:, f].copy(), p[:, f].copy(), want)
        assert np.array_equal(oc[:, f], want, equal_nan=True)
        assert clipped[f] == was
    assert clipped[0]
    assert clipped.sum() < N


def _states(n, rng):
    x = np.array([hover_state(QuadrotorParams()) for _ in range(n)])
    x[:, :6] = rng.uniform(-2, 2, (n, 6))
    x[:, 6:9] = rng.uniform(-1.2, 1.2, (n, 3))
    x[:, 9:12] = rng.uniform(-3, 3, (n, 3))
    return x


@pytest.mark.parametrize("compiled", COMPILED)
def test_loop_states_from_the_plants_trig_are_the_loop_states_bit_for_bit(compiled):
    rng = np.random.default_rng(10)
    n = 33
    x = _states(n, rng)
    trig = np.empty((6, n))
    attitude_trig_lanes(np.ascontiguousarray(x.T), trig, n)  # plain: the library's
    states = _maybe(controller_states_trig_into, compiled)
    for f in range(n):
        want_t, want_r, got_t, got_r = (np.empty(6) for _ in range(4))
        c_want = controller_states_into(x[f], want_t, want_r)
        c_got = states(x[f], trig[0, f], trig[1, f], trig[2, f], trig[3, f], got_t, got_r)
        assert c_got == c_want
        assert np.array_equal(got_t, want_t)
        assert np.array_equal(got_r, want_r)


@pytest.mark.parametrize("compiled", COMPILED)
def test_step_with_the_known_trig_is_the_step_bit_for_bit(compiled):
    from rpfc.quadrotor.dynamics import LANE_PARAMETERS, lane_parameters_into

    rng = np.random.default_rng(12)
    n = 19
    x = np.ascontiguousarray(_states(n, rng).T)
    w = np.ascontiguousarray(np.concatenate([x[12:] + 5.0, rng.uniform(-0.3, 0.3, (9, n))]))
    p = np.empty((LANE_PARAMETERS, n))
    for f in range(n):
        lane_parameters_into(QuadrotorParams().as_vector(), p, f)
    dt, rk4 = np.full(n, 0.01), rng.random(n) < 0.5
    want, got = x.copy(), x.copy()
    work = [np.zeros((4, 16, n)), np.zeros((16, n)), np.zeros((6, n))]
    _maybe(step_lanes, compiled)(want, w, p, dt, rk4, *work, n)
    x_trig = np.empty((6, n))
    attitude_trig_lanes(got, x_trig, n)  # plain: the library's
    _maybe(step_lanes_trig, compiled)(got, w, p, dt, rk4, *work, x_trig, n)
    assert np.array_equal(got, want)
