"""Every engine flies the same short flights the same way (the fast suite's guard against
drift between them), and the table of what each engine flies is obeyed.

2 s flights of random scenarios covering each command, disturbance, frame, integrator,
controller, actuator delay, sensor noise, wind and input/cascade limit setting:

- the compiled single flight against the Python engine (the readable reference, whose
  controls are the loop-law objects of eqs. 21/48, not the gain form): every recorded
  column within 1e-9 of its largest magnitude, statuses, steps and counts equal;
- the batch kernels (per-flight and lockstep, blocks of 1, 3 and 64) against the single
  flight: the same parts in the same order, so every metric is equal bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from rpfc import load_scenario, simulate
from rpfc.campaign.batch import METRIC_NAMES, fly_batch
from rpfc.sim import compiled, engines
from rpfc.sim.layout import finish_metrics
from rpfc.sim.scenario import read_keys_only

pytestmark = [
    pytest.mark.skipif(not compiled.available(), reason="numba not available"),
    pytest.mark.usefixtures("compiled_kernels"),  # compiled once per test run
]

RTOL = 1e-9


def _table(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    pick = lambda options: options[rng.integers(len(options))]  # noqa: E731
    table = {
        "name": f"short-{seed}",
        "simulation": {"duration": 2.0, "integrator": pick(["rk4", "euler"])},
        "mismatch": {"mass": float(rng.uniform(0.8, 1.2)), "inertia": 1.1},
        "command": {"kind": pick(["paper", "step", "hover"]), "amplitude": [0.5, -0.5, 0.5]},
        "disturbance": {
            "kind": pick(["none", "constant", "periodic"]),
            "force": rng.uniform(-1, 1, 3).tolist(),
            "moment": rng.uniform(-0.01, 0.01, 3).tolist(),
            "frame": pick(["body", "inertial"]),
        },
        "actuators": {"delay": 0.01 * int(rng.integers(0, 3))},
        "controller": {"kind": pick(["pfc", "rpfc"])},
    }
    if seed % 4 == 1:
        table["sensors"] = {"position_noise": 0.002, "rate_noise": 0.005, "seed": seed}
    if seed % 4 == 2:
        table["wind"] = {"steady": [1.0, -0.5, 0.0], "turbulence": "light", "seed": seed}
    if seed == 3:  # the cascade's tilt limit, thrust cap and priority mixer
        table["limits"] = {"max_tilt": 30.0, "thrust_max": 0.95}  # of the thrust at omega_max
        table["actuators"]["omega_max"] = 800.0
    if seed == 7:  # a box on the translational input, with anti-windup
        table["controller"]["translational"] = {
            "input_limits": [[-1.0, -1.0, -2.0], [1.0, 1.0, 2.0]],
            "anti_windup": "applied",
        }
    if seed == 5:  # a tilt limit the flight breaks: an early end, at the same step
        table["limits"] = {"tilt": 1.0, "tilt_time": 0.05}
    return read_keys_only(table)  # the keys each kind reads


SCENARIOS = [load_scenario(_table(seed)) for seed in range(8)]


def test_the_set_covers_every_engine_feature():
    s = SCENARIOS
    assert {x.simulation.integrator for x in s} == {"rk4", "euler"}
    assert {x.controller.kind for x in s} == {"pfc", "rpfc"}
    assert any(x.wind.active for x in s)
    assert any(x.sensors.active for x in s)
    assert any(x.cascade_limits() is not None for x in s)
    assert any(x.limited for x in s)


@pytest.mark.parametrize("index", range(len(SCENARIOS)))
def test_compiled_flight_equals_the_python_engine(index):
    s = SCENARIOS[index]
    a, b = simulate(s, engine="compiled"), simulate(s, engine="python")
    assert (a.engine, b.engine) == ("compiled", "python")
    assert (a.status, a.status_step, a.clipped_steps) == (b.status, b.status_step, b.clipped_steps)
    assert a.rotor_saturation == b.rotor_saturation
    assert set(a.loops) == set(b.loops)
    pairs = [(n, getattr(a, n), getattr(b, n)) for n in ("t", "state", "position_command")]
    pairs += [(n, getattr(a, n), getattr(b, n)) for n in ("attitude_command", "rotor_command")]
    pairs += [(n, getattr(a, n), getattr(b, n)) for n in ("force", "moment")]
    pairs += [(f"{lp}.{k}", a.loops[lp][k], b.loops[lp][k]) for lp in a.loops for k in a.loops[lp]]
    for name, x, y in pairs:
        assert x.shape == y.shape, name
        scale = np.maximum(np.abs(y).max(axis=0), 1e-300)
        assert (np.abs(x - y).max(axis=0) / scale).max() <= RTOL, name


def _single_flight_metrics(s) -> np.ndarray:
    out = compiled.fly_compiled(s, s.limits, record=False)
    row = out.metrics.copy()[None, :]
    finish_metrics(row, np.array([float(out.t.size)]))
    return row[0]


@pytest.mark.parametrize(
    ("kernel", "block"), [("per-flight", None), ("lockstep", 3), ("lockstep", 64)]
)
def test_batch_kernels_equal_the_single_flight_bit_for_bit(kernel, block):
    batch = fly_batch(SCENARIOS, threads=1, kernel=kernel, block=block)
    for j, s in enumerate(SCENARIOS):
        np.testing.assert_array_equal(batch.metrics[j], _single_flight_metrics(s))
    r = simulate(SCENARIOS[0])
    assert batch.metrics[0, METRIC_NAMES.index("ise_z")] == pytest.approx(r.ise["z"], rel=1e-12)


def test_each_engine_refuses_what_its_table_row_excludes():
    windy = next(s for s in SCENARIOS if s.wind.active)
    assert engines.unsupported_reason(windy, "python") is None
    assert engines.unsupported_reason(windy, "compiled") is None
    assert engines.unsupported_reason(windy, "batch") == (
        "the batch engine does not fly wind (wind)"
    )
    mpc = SCENARIOS[0].to_dict()
    mpc["controller"] = {"kind": "mpc"}
    reason = engines.unsupported_reason(load_scenario(mpc), "compiled")
    assert reason == (
        "the compiled engine does not fly controller kinds other than pfc/rpfc "
        "(controller kind 'mpc' (translational loop))"
    )
    for row in engines.SUPPORT:
        assert "python" in row.engines  # the reference flies everything
    with pytest.raises(ValueError, match="engine must be one of"):
        engines.unsupported_reason(windy, "gpu")
    table = engines.support_markdown().splitlines()
    assert len(table) == 2 + len(engines.SUPPORT)
    assert table[2 + [r.name for r in engines.SUPPORT].index("wind")] == "| wind | yes | yes | no |"
