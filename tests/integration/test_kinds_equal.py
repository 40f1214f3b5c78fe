"""Every command kind x disturbance kind x frame x integrator flies the same through the
campaign batch kernel and through single flights on both engines.

The batch kernel generates its signals in the kernel (from the components' parameter
vectors) and returns metrics only; single flights evaluate the components over all
times first and record every sample. The metric row of a single flight is recomputed
here from its record with numpy (ISE, MSV, max tilt from cos(Phi) cos(Theta), max rotor
speed), an oracle independent of the kernels' accumulators.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rpfc import paper_scenario, simulate
from rpfc.campaign.batch import METRIC_NAMES, fly_batch
from rpfc.sim import compiled
from rpfc.sim.commands import COMMAND_KEYS
from rpfc.sim.disturbances import DISTURBANCE_KEYS
from rpfc.sim.kinds import COMMAND_KINDS, DISTURBANCE_KINDS, FRAMES
from rpfc.sim.scenario import CommandSpec, ControllerSpec, DisturbanceSpec, SimulationSettings

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(not compiled.available(), reason="numba not available"),
]

INTEGRATORS = ("rk4", "euler")
COMBOS = list(itertools.product(COMMAND_KINDS, DISTURBANCE_KINDS, FRAMES, INTEGRATORS))
#: batch kernel vs compiled single flight: the same arithmetic, asked to agree to 1e-12.
RTOL = 1e-12
#: either vs the Python engine (pfc_step/rpfc_step instead of the gain form): the
#: engines' tolerance of tests/integration/test_engines_equal.py.
RTOL_PYTHON = 1e-9


def metric_row(r) -> np.ndarray:
    """The METRIC_NAMES row of a recorded flight, from its arrays."""
    values = {f"ise_{k}": v for k, v in r.ise.items()}
    values.update({f"msv_{k}": v for k, v in r.msv.items()})
    ctilt = np.cos(r.state[:, 6]) * np.cos(r.state[:, 7])
    values["max_tilt_deg"] = math.degrees(math.acos(min(1.0, max(-1.0, min(1.0, ctilt.min())))))
    values["max_rotor_speed"] = float(np.abs(r.state[:, 12:16]).max())
    return np.array([values[name] for name in METRIC_NAMES])


def assert_rows_equal(a: np.ndarray, b: np.ndarray, rtol: float, what: str) -> None:
    # ISE of a hover without disturbance is ~0: an absolute floor of 1e-12 (m^2, rad^2)
    np.testing.assert_allclose(a, b, rtol=rtol, atol=1e-12, err_msg=what)


vec3 = st.tuples(*[st.floats(-1.0, 1.0)] * 3)


def _reads(keys, **values):
    return {k: v for k, v in values.items() if k in keys}


@settings(
    max_examples=8, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    controller=st.sampled_from(("pfc", "rpfc")),
    amplitude=vec3,
    command_frequency=st.floats(0.05, 2.0),
    start=st.floats(0.0, 1.5),
    force=vec3,
    moment=st.tuples(*[st.floats(-0.05, 0.05)] * 3),
    disturbance_frequency=st.floats(0.1, 5.0),
    duration=st.sampled_from((1.0, 2.0, 3.0)),
)
def test_every_kind_equal_in_batch_and_single_flights(
    controller, amplitude, command_frequency, start, force, moment, disturbance_frequency, duration
):
    base = paper_scenario(controller, 1)
    scenarios = [
        base.replace(
            controller=ControllerSpec(kind=controller),
            command=CommandSpec(  # the keys the kind reads (the others are refused)
                kind=c,
                **_reads(
                    COMMAND_KEYS[c],
                    amplitude=amplitude,
                    angular_frequency=command_frequency,
                    start=start,
                ),
            ),
            disturbance=DisturbanceSpec(
                kind=d,
                **_reads(
                    DISTURBANCE_KEYS[d],
                    force=force,
                    moment=moment,
                    angular_frequency=disturbance_frequency,
                    frame=frame,
                ),
            ),
            simulation=SimulationSettings(duration=duration, integrator=integ),
        )
        for c, d, frame, integ in COMBOS
    ]
    out = fly_batch(scenarios, threads=1)
    for j, (s, combo) in enumerate(zip(scenarios, COMBOS, strict=True)):
        comp = simulate(s, engine="compiled")
        py = simulate(s, engine="python")
        assert out.status[j] == comp.status.value == py.status.value, combo
        assert out.status_step[j] == comp.status_step == py.status_step, combo
        assert comp.t.size == round(duration / s.simulation.dt) + 1 or not comp.ok, combo
        row_comp, row_py = metric_row(comp), metric_row(py)
        assert_rows_equal(out.metrics[j], row_comp, RTOL, f"batch vs compiled {combo}")
        assert_rows_equal(row_comp, row_py, RTOL_PYTHON, f"compiled vs python {combo}")
        assert_rows_equal(out.metrics[j], row_py, RTOL_PYTHON, f"batch vs python {combo}")
        np.testing.assert_allclose(out.saturation[j], comp.rotor_saturation, rtol=0, atol=0)
        assert out.clipped[j] == comp.clipped_steps == py.clipped_steps, combo
