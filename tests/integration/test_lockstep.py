"""The lockstep batch kernel flies every run as the per-flight kernel does.

``fly_batch(kernel="per-flight")`` is the reference (one flight per ``prange``
iteration, input-limited runs one by one through the single-flight kernel); the lockstep
kernel flies blocks of runs sample by sample together with the same per-sample
functions. Every row must agree within 1e-12 (relative, with an absolute floor of 1e-12
for the ISE of a flight without error) and the status, its step, the clipped samples
and the saturation shares must be equal: on random scenarios of every command,
disturbance, frame, integrator, actuator and mismatch setting, flights that fail early
(each failure status), runs of different lengths in one block, input limits with each
anti-windup mode and the cascade limits.
"""

from __future__ import annotations

import numpy as np
import pytest

from rpfc import load_scenario, paper_scenario
from rpfc.campaign.batch import fly_batch
from rpfc.control.constraints import ANTI_WINDUP_MODES
from rpfc.sim import compiled
from rpfc.sim.scenario import read_keys_only

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(not compiled.available(), reason="numba not available"),
]

RTOL = 1e-12
MODES = ANTI_WINDUP_MODES  # every mode the library offers


def _table(seed: int, limited: bool) -> dict:
    rng = np.random.default_rng(seed)
    pick = lambda options: options[rng.integers(len(options))]  # noqa: E731
    table = {
        "name": f"lockstep-{seed}",
        "simulation": {
            "duration": float(rng.choice([1.0, 1.5, 2.0])),  # runs of different lengths
            "integrator": pick(["rk4", "euler"]),
        },
        "vehicle": {"mass": float(rng.uniform(0.4, 0.7))},
        "mismatch": {
            "mass": float(rng.uniform(0.8, 1.2)),
            "inertia": float(rng.uniform(0.8, 1.2)),
            "rotor_time_constant": float(rng.uniform(0.5, 2.0)),
        },
        "command": {
            "kind": pick(["paper", "as-printed", "step", "hover"]),
            "amplitude": rng.uniform(-2, 2, 3).tolist(),
        },
        "disturbance": {
            "kind": pick(["none", "constant", "periodic"]),
            "force": rng.uniform(-1, 1, 3).tolist(),
            "moment": rng.uniform(-0.1, 0.1, 3).tolist(),
            "angular_frequency": float(rng.uniform(0.2, 3.0)),
            "frame": pick(["body", "inertial"]),
        },
        "actuators": {
            "omega_min": float(rng.uniform(0, 300)),
            "omega_max": float(rng.uniform(560, 900)),
            "delay": 0.01 * int(rng.integers(0, 4)),
        },
        # tight limits on some runs: they fail early, each with its own status
        "limits": {
            "tilt": float(rng.choice([2.0, 20.0, 60.0])),
            "tilt_time": float(rng.choice([0.02, 0.3])),
            "position": float(rng.choice([0.05, 100.0])),
            "attitude_singular": float(rng.choice([1.0, 89.0])),
        },
        "controller": {
            "kind": pick(["pfc", "rpfc"]),
            "translational": {"sigma_reference": pick(["decay", "printed", "zero"])},
            "rotational": {"time_constant": float(rng.uniform(0.03, 0.1))},
        },
    }
    if limited:
        bound = rng.uniform(0.3, 1.5, 3)
        if rng.integers(2):
            table["limits"].update(
                max_tilt=float(rng.uniform(20, 50)),
                thrust_min=float(rng.uniform(0.0, 0.2)),
                thrust_max=float(rng.uniform(0.6, 1.0)),
            )
        table["controller"]["translational"].update(
            input_limits=[(-bound).tolist(), bound.tolist()],
            anti_windup=pick(MODES),
        )
        table["controller"]["rotational"]["anti_windup"] = pick(MODES)
        table["disturbance"]["force"] = rng.uniform(-2, 2, 3).tolist()
    return read_keys_only(table)  # the keys each kind reads


def _scenarios(seeds: range, limited: bool) -> list:
    return [load_scenario(_table(seed, limited)) for seed in seeds]


def assert_same_rows(scenarios: list, block: int) -> None:
    ref = fly_batch(scenarios, threads=1, kernel="per-flight")
    out = fly_batch(scenarios, threads=2, kernel="lockstep", block=block)
    assert out.status == ref.status
    assert out.status_step == ref.status_step
    assert out.messages == ref.messages
    np.testing.assert_array_equal(out.clipped, ref.clipped)
    np.testing.assert_array_equal(out.saturation, ref.saturation)
    np.testing.assert_allclose(out.metrics, ref.metrics, rtol=RTOL, atol=1e-12)


@pytest.mark.parametrize("block", [1, 5, 64])
def test_random_scenarios_same_rows(block):
    scenarios = _scenarios(range(40), limited=False)
    assert {s.simulation.integrator for s in scenarios} == {"rk4", "euler"}
    statuses = set(fly_batch(scenarios, threads=1).status)
    # the set covers early failures of several kinds besides full flights
    assert {"ok", "tilt_exceeded", "position_diverged"} <= statuses
    assert_same_rows(scenarios, block)


def test_limited_scenarios_same_rows():
    scenarios = _scenarios(range(100, 124), limited=True)
    cascade = [s.cascade_limits() is not None for s in scenarios]
    assert any(cascade)
    assert not all(cascade)
    rpfc = [s.controller for s in scenarios if s.controller.kind == "rpfc"]  # PFC has none
    modes = {c.translational.anti_windup for c in rpfc} | {c.rotational.anti_windup for c in rpfc}
    assert modes == set(MODES)
    assert_same_rows(scenarios, block=7)


def test_mixed_batch_with_errors_wind_and_noise():
    """Runs with and without limits in one batch (two kernels, rows put back in order),
    a run whose scenario could not be built, and runs with wind or sensor noise (flown
    one by one by both)."""
    plain = _scenarios(range(200, 206), limited=False)
    limited = _scenarios(range(300, 304), limited=True)
    windy = paper_scenario("rpfc", 2).to_dict()
    windy["simulation"] = {"duration": 1.0}
    windy["wind"] = {"steady": [1.0, 0.0, 0.0], "turbulence": "light", "seed": 3}
    noisy = paper_scenario("pfc", 3).to_dict()
    noisy["simulation"] = {"duration": 1.0}
    noisy["sensors"] = {"position_noise": 0.005, "seed": 4}
    mixed = [
        plain[0],
        limited[0],
        ValueError("no scenario"),
        plain[1],
        load_scenario(windy),
        limited[1],
        load_scenario(noisy),
        *plain[2:],
        *limited[2:],
    ]
    assert_same_rows(mixed, block=3)


def test_paper_flights_same_rows():
    """The six paper flights (100 s, RK4): the rows of both kernels are equal bit for bit."""
    scenarios = [paper_scenario(c, k) for c in ("pfc", "rpfc") for k in (1, 2, 3)]
    ref = fly_batch(scenarios, threads=1, kernel="per-flight")
    out = fly_batch(scenarios)  # numba's threads, the default block
    np.testing.assert_array_equal(out.metrics, ref.metrics)
    assert out.status == ref.status == ["ok"] * 6


def test_simulate_record_is_one_buffer_in_its_final_layout():
    """The compiled engine writes the record once: every array of the result is a
    C-contiguous view of one buffer (no copy after the kernel)."""
    from rpfc import simulate
    from rpfc.sim.scenario import SimulationSettings

    s = paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=1.0))
    r = simulate(s, engine="compiled")
    arrays = [r.state, r.attitude_command, r.rotor_command, r.force, r.moment]
    arrays += [a for loop in r.loops.values() for a in loop.values()]
    assert all(a.flags.c_contiguous for a in arrays)
    assert len({id(a.base) for a in arrays}) == 1
    assert r.state.shape == (101, 16)


VECTOR_RTOL = 1e-9  # the vector special functions: each within 1 ulp of the library


@pytest.mark.parametrize("limited", [False, True])
def test_vector_maths_rows_match_the_ieee_rows(limited):
    """The kernel with the vector special functions (rpfc._vecmath) against the IEEE
    one, the reference: on random scenarios of every setting (early failures, limits,
    both integrators) each run's status and step are equal and every metric is within
    1e-9 relative (absolute floor 1e-12)."""
    scenarios = _scenarios(range(400, 430), limited=limited)
    ref = fly_batch(scenarios, threads=2, maths="ieee")
    out = fly_batch(scenarios, threads=2, maths="vector")
    assert len(set(ref.status)) >= 2  # full flights and early failures
    assert out.status == ref.status
    assert out.status_step == ref.status_step
    np.testing.assert_allclose(out.metrics, ref.metrics, rtol=VECTOR_RTOL, atol=1e-12)
    np.testing.assert_array_equal(out.saturation, ref.saturation)
    np.testing.assert_array_equal(out.clipped, ref.clipped)


def test_vector_maths_paper_flights():
    scenarios = [paper_scenario(c, k) for c in ("pfc", "rpfc") for k in (1, 2, 3)]
    ref = fly_batch(scenarios, maths="ieee")
    out = fly_batch(scenarios, maths="vector")
    assert out.status == ref.status == ["ok"] * 6
    np.testing.assert_allclose(out.metrics, ref.metrics, rtol=VECTOR_RTOL)
    assert not np.array_equal(out.metrics, ref.metrics)  # other functions indeed


@pytest.mark.parametrize("limited", [False, True])
def test_axes_kernels_equal_the_general_kernels(monkeypatch, limited):
    """The kernels that skip the zero products of loops coupling only the same axis give
    the rows of the general kernels bit for bit (here every run's loops are decoupled;
    the general kernels are made to fly them)."""
    from rpfc.sim import lockstep

    scenarios = _scenarios(range(400, 424), limited=limited)
    axes = fly_batch(scenarios, threads=1, block=8)
    monkeypatch.setattr(lockstep, "axes_decoupled", lambda *m: np.zeros(len(scenarios), bool))
    general = fly_batch(scenarios, threads=1, block=8)
    np.testing.assert_array_equal(axes.metrics, general.metrics)
    np.testing.assert_array_equal(axes.clipped, general.clipped)
    assert axes.status == general.status
    assert axes.status_step == general.status_step
