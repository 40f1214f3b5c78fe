"""simulate_linear: hand computations, python-control's forced_response as an oracle."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rpfc import PFC, RPFC, DesignError, DiscreteModel, closed_loop
from rpfc.analysis import Ramp, Sine, Step, simulate_linear, to_statespace
from rpfc.errors import UnstableDesignWarning

control = pytest.importorskip("control")


def first_order(a=0.8, b=0.5, dt=0.05):
    return DiscreteModel([[a]], [[b]], [[1.0]], dt)


def test_first_order_one_point_matches_hand_computation():
    # x+ = a x + b u, one point i = 1: beta = C B, so y(k+1) = y + lam (r - y)
    # and y(k) = r (1 - q^k), q = exp(-dt / T).
    a, b, dt, T, r = 0.8, 0.5, 0.05, 0.2, 2.0
    c = PFC(first_order(a, b, dt), [1], T)
    res = simulate_linear(c, 3.0, command=r)
    q = math.exp(-dt / T)
    K = res.t.size
    assert K == 61
    k = np.arange(K)
    y = r * (1 - q**k)
    np.testing.assert_allclose(res.column("y[0]"), y, rtol=0, atol=1e-12)
    # u(k) = (y(k+1) - a y(k)) / b
    u = (r * (1 - q ** (k + 1)) - a * y) / b
    np.testing.assert_allclose(res.column("u[0]"), u, rtol=0, atol=1e-12)
    s = res.metrics[0]
    k10 = math.ceil(math.log(0.9) / math.log(q))  # first k with 1 - q^k >= 0.1
    k90 = math.ceil(math.log(0.1) / math.log(q))
    k_settle = math.ceil(math.log(0.02) / math.log(q))  # first k with q^k <= 0.02
    assert s.rise_time == pytest.approx((k90 - k10) * dt, abs=1e-12)
    assert s.settling_time == pytest.approx(k_settle * dt, abs=1e-12)
    assert s.overshoot == 0.0
    assert s.steady_state_error == pytest.approx(r * q ** (K - 1), abs=1e-12)
    e = r * q**k
    assert s.ise == pytest.approx(r**2 * dt * (1 - q ** (2 * K)) / (1 - q**2), rel=1e-12)
    assert s.iae == pytest.approx(r * dt * (1 - q**K) / (1 - q), rel=1e-12)
    assert s.iae == pytest.approx(float(np.sum(e) * dt), rel=1e-12)
    assert s.control_effort == pytest.approx(float(np.sum(u**2) * dt), rel=1e-12)
    assert s.total_variation == pytest.approx(float(np.sum(np.abs(np.diff(u)))), rel=1e-12)


def test_step_metrics_agree_with_control_step_info_on_second_order():
    m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    c = PFC(m, (80, 90, 150), 0.2)
    res = simulate_linear(c, 6.0)
    sys = to_statespace(c)[0, 0]
    y = control.step_response(sys, T=res.t).outputs
    np.testing.assert_allclose(res.column("y[0]"), y, atol=1e-12)
    # step_info on the output's samples: final value = the last sample
    info = control.step_info(y, res.t, SettlingTimeThreshold=0.02)
    s = res.metrics[0]
    assert s.rise_time == pytest.approx(info["RiseTime"], abs=1e-12)
    assert s.settling_time == pytest.approx(info["SettlingTime"], abs=1e-12)
    assert s.overshoot == pytest.approx(info["Overshoot"], abs=1e-9)


@pytest.mark.parametrize("kind", ["pfc", "rpfc"])
def test_simulation_equals_forced_response_of_the_closed_loop(kind):
    # Mismatched plant, a disturbance step and a sine command: the step-by-step law
    # must equal python-control's response of the closed-loop StateSpace.
    m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    plant = DiscreteModel.from_continuous([[0, 1], [-0.3, -0.5]], [[0], [0.8]], [[1, 0]], 0.01)
    if kind == "pfc":
        c = PFC(m, (80, 90, 150), 0.2)
    else:
        c = RPFC(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)
    res = simulate_linear(
        c, 4.0, command=Sine(1.0, 0.5), plant=plant, disturbance=Step(0.3, at=1.0)
    )
    sys = to_statespace(c, plant)
    U = np.vstack([res.column("yc[0]"), res.column("disturbance[0]")])
    out = control.forced_response(sys, T=res.t, U=U).outputs
    np.testing.assert_allclose(res.column("y[0]"), out[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.column("u[0]"), out[1], rtol=0, atol=1e-8)


def test_rpfc_rejects_a_matched_disturbance_better_than_pfc():
    m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    pfc = PFC(m, (80, 90, 150), 0.2)
    rp = RPFC(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)
    d = Step(0.5, at=1.0)
    ep = abs(simulate_linear(pfc, 10.0, disturbance=d).metrics[0].steady_state_error)
    er = abs(simulate_linear(rp, 10.0, disturbance=d).metrics[0].steady_state_error)
    # PFC: u = Kx x + Kc yc has a static offset -d / (C (I - A - B Kx)^-1 B)^-1 ...
    F = m.A + m.B @ pfc.Kx
    dc = (m.C @ np.linalg.solve(np.eye(2) - F, m.B))[0, 0]
    assert ep == pytest.approx(abs(0.5 * dc), rel=1e-3)
    assert er < 1e-3 * ep


def test_input_bounds_clip_what_the_plant_receives():
    m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    c = PFC(m, (80, 90, 150), 0.2)
    free = simulate_linear(c, 2.0)
    res = simulate_linear(c, 2.0, input_bounds=(-2.0, 2.0))
    u = res.column("u[0]")
    assert u.max() == 2.0
    assert u.min() >= -2.0
    assert free.column("u[0]").max() > 2.0
    np.testing.assert_array_equal(u, np.clip(res.column("u_law[0]"), -2.0, 2.0))
    # the plant integrates the clipped input: x(k+1) = A x + B u
    X = np.column_stack([res.column("x[0]"), res.column("x[1]")])
    np.testing.assert_allclose(X[1:], X[:-1] @ m.A.T + np.outer(u[:-1], m.B[:, 0]), atol=1e-12)


def test_noise_is_seeded():
    c = PFC(first_order(), [1], 0.2)
    a = simulate_linear(c, 1.0, noise_std=0.01, seed=3).column("u[0]")
    b = simulate_linear(c, 1.0, noise_std=0.01, seed=3).column("u[0]")
    d = simulate_linear(c, 1.0, noise_std=0.01, seed=4).column("u[0]")
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, d)


def test_ramp_and_array_commands():
    c = PFC(first_order(), [1], 0.2)
    res = simulate_linear(c, 1.0, command=Ramp(2.0))
    np.testing.assert_allclose(res.column("yc[0]"), 2.0 * res.t)
    assert res.metrics[0].rise_time is None  # no step in a ramp
    arr = np.linspace(0, 1, 21)
    np.testing.assert_array_equal(simulate_linear(c, 1.0, command=arr).column("yc[0]"), arr)


def test_unstable_loop_stops_at_the_first_non_finite_state():
    m = DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0)
    c = PFC(m, [1], 1.0)
    plant = DiscreteModel([[1.0]], [[-10.0]], [[1.0]], 1.0)  # gain sign flipped
    res = simulate_linear(c, 1000.0, plant=plant, divergence_limit=np.inf)
    assert res.status == "non_finite"
    assert np.all(np.isfinite(res.column("y[0]")))
    assert res.t.size < 1001


def test_unstable_loop_stops_when_the_output_leaves_the_divergence_limit():
    m = DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0)
    c = PFC(m, [1], 1.0)
    plant = DiscreteModel([[1.0]], [[-10.0]], [[1.0]], 1.0)  # gain sign flipped
    res = simulate_linear(c, 1000.0, plant=plant)
    # y(k+1) = y + 10 lam (y - 1) with lam = 1 - e^-1: |y| grows by 1 + 10 lam per sample
    lam = 1 - np.exp(-1.0)
    y = res.column("y[0]")
    assert res.status == "diverged"
    assert np.max(np.abs(y)) <= 1e6 < abs(y[-1]) * (1 + 10 * lam) * 1.01
    assert "exceeded 1e+06" in res.message
    assert res.to_dict()["status"] == "diverged"
    # a stated limit
    res = simulate_linear(c, 1000.0, plant=plant, divergence_limit=10.0)
    assert res.status == "diverged"
    assert np.max(np.abs(res.column("y[0]"))) <= 10.0
    with pytest.raises(DesignError, match="divergence_limit"):
        simulate_linear(c, 1.0, divergence_limit=-1.0)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"duration": -1.0}, "duration"),
        ({"duration": 1.0, "command": [[1.0, 2.0]]}, "command"),
        ({"duration": 1.0, "disturbance": np.full(3, np.nan)}, "disturbance"),
        ({"duration": 1.0, "input_bounds": (1.0, -1.0)}, "input_bounds"),
        ({"duration": 1.0, "noise_std": -1.0}, "noise_std"),
        ({"duration": 1.0, "x0": [1.0, 2.0]}, "x0"),
        ({"duration": 1.0, "plant": DiscreteModel(np.eye(2), np.eye(2), np.eye(2), 0.05)}, "plant"),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs, name):
    with pytest.raises(DesignError, match=name):
        simulate_linear(PFC(first_order(), [1], 0.2), **kwargs)


def test_exports(tmp_path):
    rp = RPFC(
        DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01),
        (80, 90, 150),
        0.2,
        [[1.0, 10.0]],
        (100, 110, 200),
        0.5,
    )
    res = simulate_linear(rp, 0.5)
    assert {"u0[0]", "u1[0]", "sigma[0]"} <= set(res.names)
    np.testing.assert_allclose(res.column("u[0]"), res.column("u0[0]") + res.column("u1[0]"))
    table = res.to_arrow()
    assert table.column_names == res.names
    path = res.to_csv(tmp_path / "r.csv")
    back = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_allclose(back[:, res.names.index("y[0]")], res.column("y[0]"))
    with pytest.raises(DesignError, match="no column"):
        res.column("nope")
    fig = res.plot(tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 10_000
    assert [a.get_ylabel() for a in fig.axes][2].startswith("sigma")


@settings(max_examples=40, deadline=None)
@given(
    a=st.floats(-0.9, 0.98),
    b=st.floats(0.1, 5.0),
    point=st.integers(1, 4),
    T=st.floats(0.02, 0.5),
    r=st.floats(0.2, 5.0),
)
def test_metrics_equal_control_step_info_on_random_first_order_loops(a, b, point, T, r):
    # Random first-order plants and one coincidence point: python-control's response
    # of the closed-loop StateSpace and its step_info are the oracles of the simulated
    # output and of the sample-based rise time, settling time and overshoot.
    c = PFC(DiscreteModel([[a]], [[b]], [[1.0]], 0.05), [point], T, warn_unstable=False)
    assume(closed_loop(c).spectral_radius < 0.999)  # a point beyond 1 may not stabilise
    res = simulate_linear(c, 5.0, command=r)
    sys = to_statespace(c)[0, 0] * r
    y = control.forced_response(sys, T=res.t, U=np.ones_like(res.t)).outputs
    np.testing.assert_allclose(res.column("y[0]"), y, atol=1e-9 * r)
    assume(abs(y[-1] - r) < 1e-3 * r)  # settled within the run
    # rpfc's metrics take the output's own final value (not the command): so does the oracle
    info = control.step_info(y, T=res.t, yfinal=y[-1], SettlingTimeThreshold=0.02)
    s = res.metrics[0]
    assert s.rise_time == pytest.approx(info["RiseTime"], abs=1e-9)
    assert s.settling_time == pytest.approx(info["SettlingTime"], abs=1e-9)
    assert s.overshoot == pytest.approx(info["Overshoot"], abs=1e-6)


def _hidden_mode_loop():
    """A PFC loop whose unstable mode the output hardly shows: y = x0 - x1 stays small while
    both states grow (spectral radius 1.01005 per sample)."""
    m = DiscreteModel.from_continuous([[0.0, 1.0], [-1.0, -2.0]], [[0.0], [1.0]], [[1.0, -1.0]],
                                      dt=0.01)  # fmt: skip
    with pytest.warns(UnstableDesignWarning, match="spectral radius 1.01"):
        return PFC(m, [1], 0.2)


def test_a_mode_the_output_does_not_show_stops_the_run_as_diverged():
    c = _hidden_mode_loop()
    rho = float(np.max(np.abs(closed_loop(c).eigenvalues)))
    assert rho > 1.01  # UNSTABLE, by the eigenvalues of A + B Kx
    res = simulate_linear(c, 30.0)
    assert res.status == "diverged"
    assert res.message.startswith("|x[")
    assert "exceeded 1e+06" in res.message
    X = np.column_stack([res.column("x[0]"), res.column("x[1]")])
    assert np.max(np.abs(X)) <= 1e6 < np.max(np.abs(X[-1])) * rho * 1.01
    assert np.max(np.abs(res.column("y[0]"))) <= 1e6  # the output alone never tripped
    # the state grows by the dominant eigenvalue: over the last 100 samples, rho^100
    growth = np.linalg.norm(X[-1]) / np.linalg.norm(X[-101])
    assert growth == pytest.approx(rho**100, rel=0.02)


def test_signals_whose_metrics_would_overflow_are_refused_below_the_cap_they_fly():
    c = PFC(first_order(), [1], 0.2)
    cap = math.sqrt(np.finfo(np.float64).max / 6.0) / 4.0 / 1e6  # 1e6: the divergence factor
    at_most = re.escape(f"{cap:.3g}")
    with pytest.raises(DesignError, match=rf"command reaches 1e\+300: at most {at_most} in"):
        simulate_linear(c, 6.0, command=1e300)
    with pytest.raises(DesignError, match="disturbance reaches"):
        simulate_linear(c, 6.0, disturbance=Step(cap * 10, at=1.0))
    with pytest.raises(DesignError, match="divergence_limit must be"):
        simulate_linear(c, 6.0, divergence_limit=1e300)
    res = simulate_linear(c, 6.0, command=cap / 2)
    assert res.status == "ok"
    assert math.isfinite(res.metrics[0].ise)
    assert math.isfinite(res.metrics[0].control_effort)
    assert res.column("y[0]")[-1] == pytest.approx(cap / 2, rel=1e-6)


@pytest.mark.parametrize(
    ("command", "match"),
    [
        ("1", "command must be a number"),
        (True, "command must be a number"),
        (["1.0"], "command must be a number"),
        (Step("1"), "amplitude must be a number"),
        (Step(1.0, at=-1.0), r"command.at must be >= 0 s"),
        (Ramp(1.0, at=7.0), r"command.at = 7 s is after the run's end \(6 s\)"),
    ],
)
def test_signals_of_the_wrong_kind_or_time_are_refused_naming_them(command, match):
    with pytest.raises(DesignError, match=match):
        simulate_linear(PFC(first_order(), [1], 0.2), 6.0, command=command)


def test_a_zero_signal_may_start_after_the_run():
    res = simulate_linear(PFC(first_order(), [1], 0.2), 6.0, disturbance=Step(0.0, at=30.0))
    assert res.status == "ok"
    assert not np.any(res.column("disturbance[0]"))


def test_a_design_file_names_its_keys_for_the_simulation_parameters():
    from rpfc.designfile import controller_from_dict, simulation_of

    data = {
        "plant": {"form": "discrete", "A": [[0.8]], "B": [[0.5]], "C": [[1.0]], "dt": 0.05},
        "controller": {"kind": "pfc", "coincidence_points": [1], "time_constant": 0.2},
        "simulation": {"duration": 6.0, "disturbance": [0.5], "disturbance_at": 30.0},
    }
    c = controller_from_dict(data)
    with pytest.raises(DesignError, match=r"^simulation.disturbance_at = 30 s is after"):
        simulation_of(data, c)
    data["simulation"] = {"duration": 6.0, "command": [1e300]}
    with pytest.raises(DesignError, match=r"^simulation.command reaches 1e\+300"):
        simulation_of(data, c)
