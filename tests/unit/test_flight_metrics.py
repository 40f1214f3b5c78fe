"""Flight metrics: the record's NumPy values against plain sums, and the compiled
engine's kernel metric row against the record it flew (bit for bit)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import rpfc
from rpfc.sim.metrics import FlightMetrics
from rpfc.sim.scenario import SimulationSettings

finite = st.floats(-3.0, 3.0, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(
    state=arrays(np.float64, st.tuples(st.integers(1, 30), st.just(16)), elements=finite),
    data=st.data(),
)
def test_record_metrics_are_the_plain_sums_of_their_definitions(state, data):
    k = state.shape[0]
    pc = data.draw(arrays(np.float64, (k, 3), elements=finite))
    ac = data.draw(arrays(np.float64, (k, 3), elements=finite))
    m = FlightMetrics.of_record(pc, ac, state)
    cmd = np.hstack([pc, ac])
    out = state[:, [0, 1, 2, 6, 7, 8]]
    for j, key in enumerate(("x", "y", "z", "phi", "theta", "psi")):
        # a Python loop in sample order: the sum a kernel accumulates (e * e, as the
        # kernel squares: x ** 2 goes through pow, which may differ by an ulp)
        total = 0.0
        for i in range(k):
            e = float(cmd[i, j] - out[i, j])
            total += e * e
        assert m.ise[key] == total
    for j in range(4):
        assert m.msv[f"omega{j + 1}"] == pytest.approx(
            sum(state[i, 12 + j] ** 2 for i in range(k)) / k, rel=1e-14
        )
    tilt = max(
        math.degrees(math.acos(max(-1.0, min(1.0, math.cos(r[6]) * math.cos(r[7]))))) for r in state
    )
    assert m.max_tilt_deg == pytest.approx(tilt, abs=1e-9)


def test_no_samples_give_zero_sums_and_no_mean():
    m = FlightMetrics.of_record(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 16)))
    assert m.max_tilt_deg == 0.0
    assert set(m.ise.values()) == {0.0}
    assert all(math.isnan(v) for v in m.msv.values())  # a mean of no sample


@pytest.mark.parametrize(("kind", "condition"), [("rpfc", 2), ("pfc", 3), ("rpfc", 1)])
def test_compiled_kernel_metrics_equal_those_of_its_record(kind, condition):
    s = rpfc.paper_scenario(kind, condition).replace(simulation=SimulationSettings(duration=3.0))
    r = rpfc.simulate(s, engine="compiled")
    assert r.engine == "compiled"
    assert r.ok
    mine = FlightMetrics.of_record(r.position_command, r.attitude_command, r.state)
    assert r.metrics == mine  # the kernel's row, exactly the record's NumPy values
    assert r.ise == mine.ise
    assert r.msv == mine.msv
    assert r.max_tilt_deg == mine.max_tilt_deg
    # the properties hand out copies: a caller's edit does not change the result
    r.ise["x"] = -1.0
    assert r.ise["x"] == mine.ise["x"]
