"""The compiled engine mirrors the Python engine: every recorded signal equal.

"Within 1e-9 relative" is measured per signal column against that column's largest
magnitude over the flight (a signal that crosses zero has no meaningful pointwise
relative error): ``|compiled - python| <= 1e-9 * max|python|``.
"""

from __future__ import annotations

import numpy as np
import pytest

from rpfc import load_scenario, paper_scenario, simulate
from rpfc.sim import compiled
from rpfc.sim.scenario import read_keys_only

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(not compiled.available(), reason="numba not available"),
]

RTOL = 1e-9


def assert_same_record(a, b):
    assert a.engine == "compiled"
    assert b.engine == "python"
    assert a.status == b.status
    assert a.status_step == b.status_step
    assert a.clipped_steps == b.clipped_steps
    assert a.rotor_saturation == b.rotor_saturation
    pairs = [
        ("t", a.t[:, None], b.t[:, None]),
        ("state", a.state, b.state),
        ("position_command", a.position_command, b.position_command),
        ("attitude_command", a.attitude_command, b.attitude_command),
        ("rotor_command", a.rotor_command, b.rotor_command),
        ("force", a.force, b.force),
        ("moment", a.moment, b.moment),
    ]
    assert set(a.loops) == set(b.loops)
    for loop in a.loops:
        for sig in a.loops[loop]:
            pairs.append((f"{loop}.{sig}", a.loops[loop][sig], b.loops[loop][sig]))
    for name, x, y in pairs:
        assert x.shape == y.shape, name
        scale = np.maximum(np.abs(y).max(axis=0), 1e-300)
        err = (np.abs(x - y).max(axis=0) / scale).max()
        assert err <= RTOL, (name, err)
    for key in a.ise:
        assert a.ise[key] == pytest.approx(b.ise[key], rel=RTOL, abs=1e-12)
    for key in a.msv:
        assert a.msv[key] == pytest.approx(b.msv[key], rel=RTOL)


@pytest.mark.parametrize("ctrl", ["pfc", "rpfc"])
@pytest.mark.parametrize("cond", [1, 2, 3])
def test_paper_flights_equal(ctrl, cond):
    s = paper_scenario(ctrl, cond)
    assert_same_record(simulate(s, engine="compiled"), simulate(s, engine="python"))


def _random_scenario(seed: int):
    return load_scenario(read_keys_only(_random_table(seed)))


def _random_table(seed: int):
    rng = np.random.default_rng(seed)
    kind = ["none", "constant", "periodic"][rng.integers(3)]
    return {
        "name": f"random-{seed}",
        "simulation": {"duration": 5.0, "integrator": ["rk4", "euler"][rng.integers(2)]},
        "vehicle": {"mass": float(rng.uniform(0.4, 0.7))},
        "mismatch": {
            "mass": float(rng.uniform(0.8, 1.2)),
            "inertia": float(rng.uniform(0.8, 1.2)),
            "rotor_time_constant": float(rng.uniform(0.5, 2.0)),
        },
        "command": {
            "kind": ["paper", "step", "hover"][rng.integers(3)],
            "amplitude": rng.uniform(-2, 2, 3).tolist(),
        },
        "disturbance": {
            "kind": kind,
            "force": rng.uniform(-1, 1, 3).tolist(),
            "moment": rng.uniform(-0.1, 0.1, 3).tolist(),
            "angular_frequency": float(rng.uniform(0.2, 3.0)),
            "frame": ["body", "inertial"][rng.integers(2)],
        },
        "actuators": {
            "omega_min": float(rng.uniform(0, 300)),
            "omega_max": float(rng.uniform(560, 900)),
            "delay": 0.01 * int(rng.integers(0, 4)),
        },
        "sensors": (
            {
                "position_noise": 0.005,
                "velocity_noise": 0.01,
                "attitude_noise": 0.002,
                "rate_noise": 0.01,
                "seed": seed,
            }
            if rng.integers(2)
            else {}
        ),
        "wind": (
            {
                "steady": rng.uniform(-3, 3, 3).tolist(),
                "turbulence": "light",
                "gusts": [{"start": 1.0, "length": 1.5, "amplitude": [0.0, 4.0, 0.0]}],
                "seed": seed,
            }
            if rng.integers(2)
            else {}
        ),
        "limits": {"tilt": float(rng.uniform(20, 60))},
        "controller": {
            "kind": ["pfc", "rpfc"][rng.integers(2)],
            "translational": {"sigma_reference": ["decay", "printed", "zero"][rng.integers(3)]},
            "rotational": {"time_constant": float(rng.uniform(0.03, 0.1))},
        },
    }


@pytest.mark.parametrize("seed", range(12))
def test_random_scenarios_equal(seed):
    s = _random_scenario(seed)
    assert_same_record(simulate(s, engine="compiled"), simulate(s, engine="python"))


def _random_limited_scenario(seed: int):
    """A random scenario with every limit on: the cascade's tilt limit, thrust range and
    priority mixer, a box on the translational input and a random anti-windup mode.

    3 s flights: with yaw given up by the mixer some flights are chaotic, and the
    rounding difference of the engines grows from 1e-15 to 2e-9 (relative) in 5 s."""
    rng = np.random.default_rng(1000 + seed)
    table = _random_table(seed)
    table["simulation"]["duration"] = 3.0
    modes = ["none", "applied", "conditional"]
    bound = rng.uniform(0.3, 1.5, 3)
    table["limits"].update(
        max_tilt=float(rng.uniform(20, 50)),
        thrust_min=float(rng.uniform(0.0, 0.2)),
        thrust_max=float(rng.uniform(0.6, 1.0)),
    )
    table["actuators"]["omega_max"] = float(rng.uniform(650, 800))
    table["controller"]["translational"].update(
        input_limits=[(-bound).tolist(), bound.tolist()],
        anti_windup=modes[rng.integers(3)],
    )
    table["controller"]["rotational"]["anti_windup"] = modes[rng.integers(3)]
    table["disturbance"]["force"] = rng.uniform(-2, 2, 3).tolist()
    return load_scenario(read_keys_only(table)), bound


@pytest.mark.parametrize("seed", range(12))
def test_random_scenarios_with_limits_equal(seed):
    s, bound = _random_limited_scenario(seed)
    a, b = simulate(s, engine="compiled"), simulate(s, engine="python")
    assert_same_record(a, b)
    # the limits act: the translational input sits on its bound at some sample
    assert np.any(np.isclose(np.abs(b.force), bound[None, :], rtol=0, atol=1e-12))
    assert np.all(np.abs(b.force) <= bound[None, :] * (1 + 1e-15))


def test_diverging_flight_equal():
    s = paper_scenario("rpfc", 1, "as-printed-command")
    a, b = simulate(s, engine="compiled"), simulate(s, engine="python")
    assert not a.ok
    assert_same_record(a, b)
    assert a.message == b.message
