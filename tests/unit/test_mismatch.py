"""closed_loop / robustness on a true plant other than the design model; verdict texts."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from rpfc import PFC, RPFC, DesignError, DiscreteModel, UnstableDesignWarning, closed_loop
from rpfc.analysis import closed_loop_matrices, robustness, simulate_linear


def di(dt=0.01):
    return DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], dt)


def rpfc():
    return RPFC(di(), (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)


def scaled(model, gain):
    return DiscreteModel(model.A, gain * model.B, model.C, model.dt)


@pytest.mark.parametrize("make", [lambda: PFC(di(), (80, 90, 150), 0.2), rpfc])
@pytest.mark.parametrize("gain", [0.5, 1.0, 1.7])
def test_closed_loop_on_a_true_plant_is_the_simulated_loop(make, gain):
    c = make()
    true = scaled(c.design.model, gain)
    rep = closed_loop(c, true)
    F = closed_loop_matrices(c, true).F  # built from the step equations (37), (22)-(25)
    np.testing.assert_allclose(rep.matrix, F, atol=1e-12)
    assert rep.mismatched
    # the free response of the simulated loop decays like the spectral radius says
    x0 = np.array([1.0, 0.0])
    res = simulate_linear(c, 20.0, command=0.0, plant=true, x0=x0)
    y = np.abs(res.column("y[0]"))
    k = y.size - 1
    assert y[-1] <= 50 * rep.spectral_radius**k + 1e-12
    # and robustness on that plant reports that loop's verdict
    rob = robustness(c, true)
    assert rob.spectral_radius == pytest.approx(rep.spectral_radius, rel=1e-9)
    assert rob.verdict == rep.verdict


def test_closed_loop_without_plant_equals_eq_50():
    c = rpfc()
    rep = closed_loop(c)
    assert not rep.mismatched
    np.testing.assert_allclose(rep.matrix, rep.Ae + rep.Be @ rep.Fe, atol=0)
    np.testing.assert_allclose(closed_loop(c, c.design.model).matrix, rep.matrix, atol=1e-15)


def test_plant_of_the_wrong_shape_is_refused():
    with pytest.raises(DesignError, match="n = 2 states"):
        closed_loop(rpfc(), DiscreteModel([[0.5]], [[1.0]], [[1.0]], 0.01))
    with pytest.raises(DesignError, match=r"plant\.dt"):
        closed_loop(rpfc(), di(0.02))


def test_unstable_verdict_line_says_unstable_and_gives_no_time_constant():
    c = rpfc()
    rep = closed_loop(c, scaled(c.design.model, -1.0))  # the input's sign flipped
    assert rep.verdict == "UNSTABLE"
    first = str(rep).splitlines()[0]
    assert first.endswith("is UNSTABLE)")
    assert "MARGINAL" not in first
    text = str(rep.diagnostics)
    assert "no time constant" in text
    assert rep.diagnostics.dominant_time_constant == np.inf
    assert rep.diagnostics.to_dict()["dominant_time_constant"] is None


def test_marginal_design_has_no_dominant_time_constant():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableDesignWarning)
        c = PFC(di(), (1, 2, 3), 0.2)  # a closed-loop eigenvalue at z = -1
    rep = closed_loop(c)
    assert rep.verdict == "MARGINAL"
    assert rep.diagnostics.dominant_time_constant == np.inf  # not -dt / log(1 - 1e-15)
    assert "9.0e+12" not in str(rep.diagnostics)
    rob = robustness(c)
    assert rob.verdict == "MARGINAL"
    assert "no margins" in str(rob)


def test_output_time_constant_ignores_a_mode_the_output_does_not_see():
    # a slow lag the input does not reach and the output does not see, beside a fast one
    A = np.diag([0.99, 0.5])
    B = np.array([[0.0], [1.0]])
    C = np.array([[0.0, 1.0]])
    m = DiscreteModel(A, B, C, 1.0)
    c = PFC(m, [2], 1.0)
    d = closed_loop(c).diagnostics
    z = np.linalg.eigvals(m.A + m.B @ c.Kx)
    slow, fast = sorted(np.abs(z), reverse=True)
    assert slow == pytest.approx(0.99)
    assert d.dominant_time_constant == pytest.approx(-1.0 / np.log(slow), rel=1e-9)
    assert d.output_time_constant == pytest.approx(-1.0 / np.log(fast), rel=1e-9)
    assert "in the output" in str(d)
