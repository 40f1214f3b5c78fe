"""What the lockstep kernel computes once for several flights gives each flight's own
values bit for bit: a command shared by the flights of a block (computed for the first
of them, copied to the others, computed again by each once that flight has ended), and
the zero products skipped for loops that couple only the same axis."""

from __future__ import annotations

import numpy as np
import pytest

from rpfc import load_scenario, paper_scenario
from rpfc.campaign.batch import fly_batch
from rpfc.control.kernel import axes_decoupled
from rpfc.sim.packing import pack_runs
from rpfc.sim.scenario import read_keys_only

pytestmark = pytest.mark.usefixtures("compiled_kernels")  # compiled once per test run


def _scenario(kind: str, amplitude: list[float], position: float, seed: int):
    table = paper_scenario("rpfc", 2).to_dict()
    table["simulation"] = {"duration": 0.3}
    table["command"] = {"kind": kind, "amplitude": amplitude}
    table["mismatch"] = {"mass": 1.0 + 0.01 * seed}  # every flight its own plant
    table["limits"] = {"position": position}
    return load_scenario(read_keys_only(table))


def test_flights_sharing_a_command_fly_as_blocks_of_one():
    a, b = [2.5, 2.5, 2.0], [1.0, -2.0, 0.5]
    # the first flight of command A leaves early (position bound), its followers go on;
    # -0.0 and 0.0 are different commands (the sign of a zero reaches the command)
    runs = [
        _scenario("paper", a, 0.02, 0),
        _scenario("paper", a, 100.0, 1),
        _scenario("paper", a, 100.0, 2),
        _scenario("paper", b, 100.0, 3),
        _scenario("paper", a, 100.0, 4),
        _scenario("step", [0.0, 1.0, 1.0], 100.0, 5),
        _scenario("step", [-0.0, 1.0, 1.0], 100.0, 6),
        _scenario("paper", b, 100.0, 7),
        _scenario("paper", b, 100.0, 8),
    ]
    ref = fly_batch(runs, threads=1, kernel="per-flight")
    assert ref.status[0] == "position_diverged"
    assert ref.status_step[1:] == [None] * 8  # the others fly to the end
    for block in (3, 9):
        out = fly_batch(runs, threads=1, block=block)
        np.testing.assert_array_equal(out.metrics, ref.metrics)
        assert out.status == ref.status
        assert out.status_step == ref.status_step


def test_the_paper_loops_couple_only_the_same_axis():
    inputs, _ = pack_runs([paper_scenario(c, 1) for c in ("pfc", "rpfc")], strict=True)
    mats = (inputs.Kx, inputs.Kc, inputs.S, inputs.Ks, inputs.AmI, inputs.Bm)
    assert axes_decoupled(*mats).tolist() == [True, True]
    coupled = inputs.Kx.copy()
    coupled[1, 1, 0, 2] = 1e-300  # one coupling entry of the second run's rotational loop
    assert axes_decoupled(coupled, *mats[1:]).tolist() == [True, False]
