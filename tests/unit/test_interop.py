"""python-control round trip: from_statespace of a transfer function, the closed loop out."""

from __future__ import annotations

import numpy as np
import pytest

from rpfc import PFC, RPFC, DesignError, DiscreteModel
from rpfc.analysis import closed_loop_matrices, to_statespace

control = pytest.importorskip("control")

FREQS = np.array([0.01, 0.3, 1.0, 3.0, 10.0, 30.0])  # rad/s, below Nyquist (pi / 0.05)


def _response(sys, w):
    return np.asarray(control.frequency_response(sys, w).complex).reshape(-1)


def test_continuous_transfer_function_with_dt_equals_c2d():
    g = control.tf([2.0], [1.0, 3.0, 2.0])  # 2 / ((s + 1)(s + 2))
    m = DiscreteModel.from_statespace(g, dt=0.05)
    assert (m.n, m.m, m.dt) == (2, 1, 0.05)
    back = control.ss(m.A, m.B, m.C, 0, m.dt)
    oracle = control.c2d(g, 0.05, method="zoh")
    np.testing.assert_allclose(_response(back, FREQS), _response(oracle, FREQS), rtol=1e-10)


def test_discrete_transfer_function_keeps_its_dt():
    g = control.tf([0.5], [1.0, -0.9], 0.1)
    m = DiscreteModel.from_statespace(g)
    assert m.dt == 0.1
    # impulse response of 0.5 / (z - 0.9): 0, 0.5, 0.45, 0.405
    _, y = m.simulate([[1.0], [0.0], [0.0]], np.zeros(m.n))
    np.testing.assert_allclose(y.ravel(), [0.0, 0.5, 0.45, 0.405], atol=1e-12)


def test_continuous_statespace_with_dt():
    sys = control.ss([[0, 1], [-2, -3]], [[0], [1]], [[1, 0]], 0)
    a = DiscreteModel.from_statespace(sys, dt=0.05)
    b = DiscreteModel.from_continuous([[0, 1], [-2, -3]], [[0], [1]], [[1, 0]], 0.05)
    np.testing.assert_array_equal(a.A, b.A)


@pytest.mark.parametrize(
    ("sys", "dt", "match"),
    [
        (control.tf([1.0, 0.0], [1.0, 1.0]), 0.1, "D must be zero"),
        (control.tf([1.0], [1.0, 1.0]), None, "dt is required"),
        ("not a system", 0.1, "control.StateSpace or TransferFunction"),
    ],
)
def test_bad_systems(sys, dt, match):
    with pytest.raises(DesignError, match=match):
        DiscreteModel.from_statespace(sys, dt=dt)


def test_closed_loop_statespace_is_labelled_and_tracks_without_offset():
    m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    c = RPFC(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)
    sys = to_statespace(c)
    assert sys.input_labels == ["yc[0]", "disturbance[0]"]
    assert sys.output_labels == ["y[0]", "u[0]"]
    assert sys.state_labels == ["x0", "x1", "z0"]
    assert sys.dt == 0.01
    # On the nominal plant the loop is the augmented system of eqs. 50-53 ...
    from rpfc import closed_loop

    np.testing.assert_allclose(sys.A, closed_loop(c).matrix, atol=1e-14)
    # ... which tracks a constant command without offset and rejects a matched
    # constant disturbance (the z state integrates it): DC gains 1 and 0.
    dc = control.dcgain(sys)
    assert dc[0, 0] == pytest.approx(1.0, abs=1e-9)
    assert dc[0, 1] == pytest.approx(0.0, abs=1e-9)


def test_pfc_closed_loop_matrix_is_a_plus_b_kx():
    m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    c = PFC(m, (80, 90, 150), 0.2)
    cl = closed_loop_matrices(c)
    np.testing.assert_array_equal(cl.F, m.A + m.B @ c.Kx)
    sys = to_statespace(c)
    # PFC's static offset under a unit matched disturbance: C (I - F)^-1 B
    off = (m.C @ np.linalg.solve(np.eye(2) - cl.F, m.B))[0, 0]
    assert control.dcgain(sys)[0, 1] == pytest.approx(off, rel=1e-12)
    assert abs(off) > 1e-3
