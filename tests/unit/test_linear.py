"""DiscreteModel: zero-order hold, python-control import, validation."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from rpfc import DesignError, DiscreteModel


def _random_continuous(seed: int, n: int, m: int):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(m, n))
    return A, B, C


# --------------------------------------------------------------------------- ZOH


@pytest.mark.parametrize("dt", [0.01, 0.1, 0.5, 2.0])
def test_zoh_double_integrator_closed_form(dt):
    # x1' = x2, x2' = u  =>  Ad = [[1, dt], [0, 1]], Bd = [[dt^2/2], [dt]] exactly.
    model = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], dt)
    np.testing.assert_allclose(model.A, [[1.0, dt], [0.0, 1.0]], rtol=0, atol=1e-14)
    np.testing.assert_allclose(model.B, [[dt**2 / 2], [dt]], rtol=1e-13, atol=1e-16)
    np.testing.assert_array_equal(model.C, [[1.0, 0.0]])
    assert model.dt == dt
    assert (model.n, model.m) == (2, 1)


def test_zoh_first_order_closed_form():
    # x' = -a x + b u  =>  Ad = exp(-a dt), Bd = b (1 - exp(-a dt)) / a.
    a, b, dt = 3.0, 2.0, 0.05
    model = DiscreteModel.from_continuous([[-a]], [[b]], [[1.0]], dt)
    assert model.A[0, 0] == pytest.approx(np.exp(-a * dt), rel=1e-14)
    assert model.B[0, 0] == pytest.approx(b * (1 - np.exp(-a * dt)) / a, rel=1e-13)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 5),
    m=st.integers(1, 2),
    dt=st.floats(1e-3, 0.5),
)
def test_from_continuous_matches_scipy_cont2discrete(seed, n, m, dt):
    A, B, C = _random_continuous(seed, n, m)
    model = DiscreteModel.from_continuous(A, B, C, dt)
    Ad, Bd, Cd, _, dt_out = scipy.signal.cont2discrete(
        (A, B, C, np.zeros((m, m))), dt, method="zoh"
    )
    # bit for bit: the same expm of the same augmented matrix, without importing
    # scipy.signal in rpfc (the flights' bit-identity rests on it)
    np.testing.assert_array_equal(model.A, Ad)
    np.testing.assert_array_equal(model.B, Bd)
    np.testing.assert_array_equal(model.C, Cd)
    assert model.dt == dt_out
    # Independent of scipy.signal: Van Loan, expm([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]].
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = scipy.linalg.expm(M * dt)
    np.testing.assert_allclose(model.A, E[:n, :n], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(model.B, E[:n, n:], rtol=1e-10, atol=1e-12)


def test_simulate_matches_plain_loop():
    rng = np.random.default_rng(7)
    A = 0.5 * rng.normal(size=(3, 3))
    B = rng.normal(size=(3, 2))
    C = rng.normal(size=(2, 3))
    model = DiscreteModel(A, B, C, 0.1)
    U = rng.normal(size=(6, 2))
    x0 = rng.normal(size=3)
    X, Y = model.simulate(U, x0)
    x = x0.copy()
    for k in range(6):
        np.testing.assert_allclose(X[k], x, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(Y[k], C @ x, rtol=1e-13, atol=1e-14)
        x = A @ x + B @ U[k]
    np.testing.assert_allclose(X[6], x, rtol=1e-13, atol=1e-14)


def test_model_is_immutable():
    model = DiscreteModel([[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]], [[1.0, 0.0]], 0.1)
    with pytest.raises(ValueError, match="read-only"):
        model.A[0, 0] = 2.0
    with pytest.raises(AttributeError):
        model.dt = 0.2  # type: ignore[misc]


def test_input_arrays_are_copied():
    A = np.array([[1.0, 0.1], [0.0, 1.0]])
    model = DiscreteModel(A, [[0.005], [0.1]], [[1.0, 0.0]], 0.1)
    A[0, 0] = 5.0
    assert model.A[0, 0] == 1.0


# ------------------------------------------------------------- python-control


def test_from_statespace_continuous_needs_dt_and_discretises():
    A, B, C = _random_continuous(3, 3, 1)
    sys = control.ss(A, B, C, np.zeros((1, 1)))
    assert sys.dt == 0
    model = DiscreteModel.from_statespace(sys, dt=0.05)
    Ad, Bd, *_ = scipy.signal.cont2discrete((A, B, C, np.zeros((1, 1))), 0.05, method="zoh")
    np.testing.assert_allclose(model.A, Ad, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(model.B, Bd, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(model.C, C, rtol=0, atol=0)
    assert model.dt == 0.05
    # Also against python-control's own zero-order hold.
    sysd = control.c2d(sys, 0.05, method="zoh")
    np.testing.assert_allclose(model.A, sysd.A, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(model.B, sysd.B, rtol=1e-10, atol=1e-12)
    with pytest.raises(DesignError, match="dt is required"):
        DiscreteModel.from_statespace(sys)


def test_from_statespace_discrete_uses_its_own_dt():
    A = [[0.9, 0.1], [0.0, 0.8]]
    B = [[0.0], [1.0]]
    C = [[1.0, 0.0]]
    sys = control.ss(A, B, C, [[0.0]], 0.2)
    model = DiscreteModel.from_statespace(sys)
    assert model.dt == 0.2
    np.testing.assert_array_equal(model.A, A)
    np.testing.assert_array_equal(model.B, B)
    np.testing.assert_array_equal(model.C, C)
    assert DiscreteModel.from_statespace(sys, dt=0.2).dt == 0.2
    with pytest.raises(DesignError, match=r"dt=0\.1 differs .* sampling time 0\.2"):
        DiscreteModel.from_statespace(sys, dt=0.1)


def test_from_statespace_rejects_feedthrough():
    sys = control.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], [[0.5]])
    with pytest.raises(DesignError, match="D must be zero"):
        DiscreteModel.from_statespace(sys, dt=0.1)
    sysd = control.ss([[0.9]], [[1.0]], [[1.0]], [[1.0]], 0.1)
    with pytest.raises(DesignError, match="D must be zero"):
        DiscreteModel.from_statespace(sysd)


def test_from_statespace_rejects_non_statespace():
    with pytest.raises(DesignError, match="StateSpace"):
        DiscreteModel.from_statespace(object(), dt=0.1)


def test_from_statespace_rejects_unspecified_dt():
    sys = control.ss([[0.9]], [[1.0]], [[1.0]], [[0.0]], True)
    with pytest.raises(DesignError, match="unspecified"):
        DiscreteModel.from_statespace(sys)
