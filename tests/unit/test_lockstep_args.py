"""fly_batch's kernel options are checked, and the lockstep kernel picks the variant
with limits exactly for the runs that have limits."""

from __future__ import annotations

import numpy as np
import pytest

from rpfc.campaign.batch import BATCH_KERNELS, fly_batch
from rpfc.errors import SimulationError
from rpfc.sim.layout import OPT_MAX_TILT, OPTION_NAMES
from rpfc.sim.lockstep import needs_limits

pytestmark = pytest.mark.usefixtures("compiled_kernels")  # compiled once per test run


def test_kernel_names():
    assert BATCH_KERNELS == ("lockstep", "per-flight")


@pytest.mark.parametrize("kernel", ["", "fast", None, 1])
def test_unknown_kernel_is_a_simulation_error(kernel):
    with pytest.raises(SimulationError, match="kernel must be one of 'lockstep', 'per-flight'"):
        fly_batch([], kernel=kernel)


@pytest.mark.parametrize("block", [0, -3, 2.5, True, "8"])
def test_block_must_be_a_positive_integer(block):
    with pytest.raises(SimulationError, match="block must be a positive integer"):
        fly_batch([], block=block)


@pytest.mark.parametrize("maths", ["", "fast", None, "IEEE"])
def test_unknown_maths_is_a_simulation_error(maths):
    with pytest.raises(SimulationError, match="maths must be one of 'ieee', 'vector'"):
        fly_batch([], maths=maths)


def test_empty_batch():
    out = fly_batch([])
    assert out.metrics.shape == (0, 12)
    assert out.status == []


def test_needs_limits_flags_input_and_cascade_limits():
    lim = np.array([[False, False], [True, False], [False, True], [False, False]])
    opts = np.zeros((4, len(OPTION_NAMES)))
    opts[:, OPT_MAX_TILT] = [np.inf, np.inf, np.inf, 0.5]
    assert needs_limits(lim, opts).tolist() == [False, True, True, True]
