"""The paper's six flights are ``ok`` under the default ``[criteria]``, with a margin:
their RMS errors, tilt and saturation computed here from the record (numpy only)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rpfc import paper_scenario, simulate
from rpfc.sim.criteria import CriteriaSpec

pytestmark = pytest.mark.integration


@pytest.mark.parametrize("kind", ["pfc", "rpfc"])
@pytest.mark.parametrize("condition", [1, 2, 3])
def test_paper_flight_is_ok_well_inside_the_default_criteria(kind, condition):
    r = simulate(paper_scenario(kind, condition))
    c = CriteriaSpec()
    assert r.ok, r.message
    n = r.t.size
    e = r.position_command - r.position
    rms_position = math.sqrt(float(np.sum(e * e)) / n)
    yaw = r.attitude_command[:, 2] - r.attitude[:, 2]
    rms_yaw = math.degrees(math.sqrt(float(np.sum(yaw * yaw)) / n))
    tilt = math.degrees(
        float(np.max(np.arccos(np.cos(r.attitude[:, 0]) * np.cos(r.attitude[:, 1]))))
    )
    # the worst of the six: 0.18 m, 1.34 deg, 26.2 deg, no saturation
    assert rms_position < 0.4 * c.position_error
    assert rms_yaw < 0.3 * c.yaw_error
    assert tilt < 0.6 * c.tilt
    assert max(r.rotor_saturation) == 0.0
    assert r.clipped_steps == 0
