"""The Python engine flies a Crazyflie scenario (``[vehicle] preset``): the sample's parts
un-jitted with the Crazyflie's constants (rpfc.sim.sample_xframe), its controls' thrust
and moment through the "x" frame's mixer. Its record equals the compiled engine's to 1e-9
of each signal's largest magnitude, the standard of the paper's engines
(test_engines_equal.py): the plant, the mixer and the checks are the same functions, but
the Python engine's controls are the loop-law objects (numpy products) where the compiled
engine runs the packed kernel's loops, so the sums round in another order."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from integration.test_engines_equal import assert_same_record
from rpfc import load_scenario, simulate
from rpfc.quadrotor.cf_vehicles import VEHICLES
from rpfc.sim import compiled

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(not compiled.available(), reason="numba not available"),
]


def _example(kind: str, duration: float = 1.5):
    """examples/crazyflie_step.toml shortened, with ``kind``, its step at 0.5 s on every
    axis (0.5 m north, 0.3 m east, 0.2 m up): the per-signal standard needs each signal
    to move (a signal the flight leaves at rounding level has no meaningful scale)."""
    with open("examples/crazyflie_step.toml", "rb") as fh:
        d = tomllib.load(fh)
    d["simulation"]["duration"] = duration
    d["controller"]["kind"] = kind
    d["command"]["amplitude"] = [0.5, 0.3, -0.2]
    return load_scenario(d)


@pytest.mark.parametrize("kind", ["rpfc", "pfc"])
def test_python_engine_flies_the_crazyflie_as_the_compiled_engine(kind):
    s = _example(kind)
    a, b = simulate(s, engine="compiled"), simulate(s, engine="python")
    assert b.status.value == "ok"
    assert_same_record(a, b)
    # the plant is the same function: while the rotor commands agree bit for bit (at
    # hover, before the step), so does every state they lead to
    differ = np.flatnonzero((a.rotor_command != b.rotor_command).any(axis=1))
    k0 = int(differ[0]) if differ.size else a.t.size
    assert k0 > 100
    np.testing.assert_array_equal(a.state[: k0 + 1], b.state[: k0 + 1])
    # it flew the Crazyflie, not the paper's vehicle: before the step it hovers on the
    # preset's rotor speed (four thrusts f(O_h) carry the weight, a closed form) ...
    v = VEHICLES["cf21B_500"]
    hover = b.rotor_command[: int(0.4 / s.simulation.dt)]
    assert 4.0 * v.rotor_thrust(float(hover.mean())) == pytest.approx(v.mass * v.gravity, 1e-9)
    # ... and the step moves it toward the command (NED: z down)
    north, east, down = b.state[-1, :3]
    assert north > 0.25
    assert east > 0.15
    assert down < -0.1
