"""Step metrics equal control.step_info; setpoint and disturbance responses apart."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpfc import PFC, RPFC, DiscreteModel
from rpfc.analysis import Step, simulate_linear, step_metrics
from rpfc.analysis.metrics import disturbance_metrics

control = pytest.importorskip("control")


def _compare(mine, info):
    assert mine.rise_time == pytest.approx(info["RiseTime"], abs=1e-12)
    if np.isnan(info["SettlingTime"]):
        assert mine.settling_time is None
    else:
        assert mine.settling_time == pytest.approx(info["SettlingTime"], abs=1e-12)
    assert mine.overshoot == pytest.approx(info["Overshoot"], abs=1e-9)
    assert mine.undershoot == pytest.approx(info["Undershoot"], abs=1e-9)
    assert mine.peak == pytest.approx(info["Peak"], rel=1e-12)
    assert mine.peak_time == pytest.approx(info["PeakTime"], abs=1e-12)


@settings(max_examples=25, deadline=None)
@given(
    zeta=st.floats(0.1, 1.5),
    wn=st.floats(0.5, 5.0),
    zero=st.floats(-3.0, 3.0).filter(lambda z: abs(z) > 0.2),
    gain=st.floats(0.3, 3.0),
)
def test_step_metrics_equal_control_step_info(zeta, wn, zero, gain):
    # gain (1 - s/zero) wn^2 / (s^2 + 2 zeta wn s + wn^2): a final value other than the
    # command (gain != 1), and undershoot for a right-half-plane zero (zero > 0)
    sys = control.c2d(
        control.tf([-gain * wn**2 / zero, gain * wn**2], [1, 2 * zeta * wn, wn**2]), 0.05
    )
    t = np.arange(0, 20.0 + 1e-9, 0.05)
    y = control.step_response(sys, t).outputs
    info = control.step_info(y, t)
    mine = step_metrics(t, y, np.ones_like(t), np.zeros_like(t))
    _compare(mine, info)
    assert mine.final_value == pytest.approx(y[-1])
    assert mine.steady_state_error == pytest.approx(1.0 - y[-1])


def test_a_later_step_from_an_offset_is_measured_like_step_info_on_the_shifted_response():
    sys = control.c2d(control.tf([2.0], [1, 0.8, 1.0]), 0.05)
    t = np.arange(0, 30.0 + 1e-9, 0.05)
    y = control.step_response(sys, t).outputs
    k0 = 100  # the command steps from 0.5 to 1.5 at t = 5 s on an output sitting at 3.0
    yc = np.where(np.arange(t.size) >= k0, 1.5, 0.5)
    yy = np.concatenate([np.full(k0, 3.0), 3.0 + y[: t.size - k0]])
    mine = step_metrics(t, yy, yc, np.zeros_like(t))
    _compare(mine, control.step_info(y[: t.size - k0], t[: t.size - k0]))


def _di():
    return DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)


@pytest.mark.parametrize(
    "make",
    [
        lambda: PFC(_di(), (80, 90, 150), 0.2),
        lambda: RPFC(_di(), (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5),
    ],
    ids=["pfc", "rpfc"],
)
def test_disturbance_does_not_count_as_overshoot(make):
    c = make()
    load = Step(0.5, at=3.0)
    res = simulate_linear(c, 6.0, command=1.0, disturbance=load)
    clean = simulate_linear(c, 6.0, command=1.0)
    # the setpoint metrics are those of the run without the disturbance, by step_info
    info = control.step_info(clean.column("y[0]"), clean.t)
    _compare(res.metrics[0], info)
    # the disturbance block: superposition, computed here from the two runs
    dy = res.column("y[0]") - clean.column("y[0]")
    after = res.t >= 3.0
    d = res.disturbance[0]
    assert d.onset == pytest.approx(3.0)
    k = int(np.argmax(np.abs(dy[after])))
    assert d.peak_deviation == pytest.approx(dy[after][k], abs=1e-12)
    assert d.iae == pytest.approx(np.sum(np.abs(dy[after])) * 0.01, rel=1e-9)
    assert d.offset == pytest.approx(dy[-1], abs=1e-12)
    # the whole-run costs keep the disturbance
    e = res.column("yc[0]") - res.column("y[0]")
    assert res.metrics[0].ise == pytest.approx(np.sum(e**2) * 0.01, rel=1e-12)
    assert "disturbance rejection" in res.metrics_table()
    assert clean.disturbance == (None,)


def test_shipped_double_integrator_setpoint_overshoot():
    from pathlib import Path

    from rpfc.designfile import controller_from_dict, simulation_of
    from rpfc.errors import DesignError
    from rpfc.io import read_toml

    root = Path(__file__).resolve().parents[2]
    data = read_toml(root / "examples" / "double_integrator.toml", DesignError, "design")
    res = simulation_of(data, controller_from_dict(data))
    full_max = np.max(res.column("y[0]"))
    assert full_max > 1.019  # the load pushes the output 1.95 % above the command
    assert res.metrics[0].overshoot == pytest.approx(
        control.step_info(res.setpoint_output[:, 0], res.t)["Overshoot"], abs=1e-12
    )
    assert res.metrics[0].overshoot < 0.5


def test_recovery_time_closed_form():
    t = np.arange(40.0)
    dy = np.where(t >= 5, 0.8 ** (t - 5), 0.0)
    d = disturbance_metrics(t, dy, np.zeros_like(t), t >= 5)
    # |0.8^k - 0.8^34| > 0.02 for k <= 17 (0.8^17 = 0.0225), within from k = 18
    assert d.recovery_time == 18.0
    assert d.peak_deviation == 1.0
    assert d.peak_time == 0.0
