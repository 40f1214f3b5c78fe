"""The Crazyflie flown by the compiled engines' sample (``[vehicle] preset``) against the
Crazyflie's own 1 kHz loop (rpfc.crazyflie.flight) flying the same controller
(rpfc.crazyflie.library.MixerController: the library's design, both loops every tick,
the "x"-frame mixer) on the same plant: bit for bit, since both run the same functions
(the loop laws, the attitude command, the mixer, crazyflie_derivative_into and the RK4
stage arithmetic) in the same order, compiled or not (no fused multiply-add: numba
compiles without fastmath). And the campaign kernels (lockstep, per-flight) give the
single flight's metrics, a batch mixing paper and Crazyflie runs included."""

from __future__ import annotations

import numpy as np
import pytest

import rpfc
from rpfc.campaign.batch import fly_batch
from rpfc.crazyflie.flight import STEP_SIZE, STEP_TIME, fly
from rpfc.crazyflie.library import MixerController
from rpfc.quadrotor.cf_vehicles import vehicle
from rpfc.sim.scenario import SimulationSettings

pytestmark = pytest.mark.integration

TICK = 0.001


def crazyflie_scenario(name, kind, duration=3.0, dt=TICK, **extra):
    d = {
        "vehicle": {"preset": name},
        "simulation": {"duration": duration, "dt": dt},
        "command": {"kind": "step", "amplitude": [STEP_SIZE, 0.0, 0.0], "start": STEP_TIME},
        "controller": {"kind": kind},
        **extra,
    }
    return rpfc.load_scenario(d)


@pytest.mark.parametrize(("name", "kind"), [("cf21B_500", "rpfc"), ("cf2x_L250", "pfc")])
def test_sample_flight_equals_the_crazyflie_loop(name, kind):
    v = vehicle(name)
    r = rpfc.simulate(crazyflie_scenario(name, kind))
    assert r.engine == "compiled"
    assert r.status.value == "ok"
    f = fly(MixerController(v, kind, TICK), v, "step", record=True, home=np.zeros(3))
    assert f.status == "ok"
    assert f.ticks == r.t.size - 1
    # the loop records the state after each tick, the sample the state at each sample
    np.testing.assert_array_equal(r.state[1:], f.states)
    np.testing.assert_array_equal(r.rotor_command[:-1], f.commands)
    # and it flew the step: 0.5 m north within 5 cm at the end, level within 1 deg
    assert abs(r.state[-1, 0] - STEP_SIZE) < 0.05
    assert np.degrees(np.abs(r.state[-1, 6:8])).max() < 1.0


def test_batch_kernels_give_the_single_flights_metrics():
    short = SimulationSettings(duration=1.0)  # the paper's dt
    cf = [
        crazyflie_scenario("cf21B_500", "rpfc", 1.0, 0.002),
        crazyflie_scenario("cf2x_T350", "pfc", 1.0, 0.002, mismatch={"mass": 1.15}),
    ]
    paper = rpfc.paper_scenario("rpfc", 2).replace(simulation=short)
    runs = [cf[0], paper, cf[1]]
    singles = [rpfc.simulate(s) for s in runs]
    for kernel in ("lockstep", "per-flight"):
        out = fly_batch(runs, threads=1, kernel=kernel, maths="ieee")
        assert out.status == ["ok", "ok", "ok"]
        for i, s in enumerate(singles):
            ise = out.metrics[i, 0:3]
            np.testing.assert_array_equal(ise, [s.ise["x"], s.ise["y"], s.ise["z"]])
    # the mismatch reached the plant: a heavier vehicle flies another flight
    heavier = rpfc.simulate(crazyflie_scenario("cf2x_T350", "pfc", 1.0, 0.002))
    assert heavier.ise["z"] != singles[2].ise["z"]


def test_campaign_vector_maths_flies_the_crazyflie_with_ieee():
    """A campaign's default maths is "vector"; the Crazyflie's kernels are IEEE only, so
    its runs equal the single flight there too."""
    s = crazyflie_scenario("cf2x_P250", "rpfc", 1.0, 0.002)
    out = fly_batch([s, s], threads=1, maths="vector")
    single = rpfc.simulate(s)
    for i in range(2):
        np.testing.assert_array_equal(out.metrics[i, 0:3], [single.ise[a] for a in "xyz"])


def test_preset_changes_the_flight():
    """vehicle.preset reaches the engine (tests/unit/test_keys_reach_engine.py sends it
    here): each preset flies its own plant and design."""
    a = rpfc.simulate(crazyflie_scenario("cf21B_500", "rpfc", 1.0, 0.002))
    b = rpfc.simulate(crazyflie_scenario("cf2x_P250", "rpfc", 1.0, 0.002))
    assert not np.array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.state[0, 12:16], vehicle("cf21B_500").hover_speed)
    np.testing.assert_array_equal(b.state[0, 12:16], vehicle("cf2x_P250").hover_speed)
