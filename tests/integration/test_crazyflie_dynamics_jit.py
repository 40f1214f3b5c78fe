"""The Crazyflie derivative compiles with numba as the engines compile the paper plant
(a jitable helper inlined into a kernel) and equals the plain Python function."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rpfc import _jit
from rpfc.crazyflie.dynamics import crazyflie_derivative_into, crazyflie_parameters
from rpfc.crazyflie.vehicles import VEHICLES

pytestmark = pytest.mark.integration


def kernel(xs, ws, p, out):
    for i in range(xs.shape[0]):
        crazyflie_derivative_into(xs[i], ws[i], p, out[i])


@pytest.mark.skipif(not _jit.available(), reason="numba is not available")
@pytest.mark.parametrize("name", list(VEHICLES))
def test_compiled_derivative_equals_python(name):
    v = VEHICLES[name]
    rng = np.random.default_rng(11)
    n = 200
    xs = np.empty((n, 16))
    xs[:, 0:6] = rng.uniform(-3, 3, (n, 6))
    xs[:, 6:8] = rng.uniform(-1.2, 1.2, (n, 2))
    xs[:, 8] = rng.uniform(-3, 3, n)
    xs[:, 9:12] = rng.uniform(-5, 5, (n, 3))
    xs[:, 12:16] = v.hover_speed * rng.uniform(0.4, 1.4, (n, 4))
    ws = np.zeros((n, 13))
    ws[:, 0:4] = v.hover_speed * rng.uniform(0.4, 1.4, (n, 4))
    ws[:, 4:13] = rng.uniform(-0.01, 0.01, (n, 9))
    p = crazyflie_parameters(v)
    want, got = np.empty((n, 16)), np.empty((n, 16))
    kernel(xs, ws, p, want)
    _jit.njit(kernel)(xs, ws, p, got)
    assert_allclose(got, want, rtol=1e-14, atol=1e-14 * np.abs(want).max())
