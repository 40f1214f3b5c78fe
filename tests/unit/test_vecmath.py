"""The vector special functions (rpfc._vecmath) against the IEEE library: at most 1 ulp
apart on the ranges the flights use, the same special values, the library beyond the
reduced range."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from rpfc._jit import HAVE_NUMBA, vector_function

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not available")

RANGES = {
    "sin": [(-math.pi, math.pi), (-1e4, 1e4)],
    "cos": [(-math.pi, math.pi), (-1e4, 1e4)],
    "asin": [(-1.0, 1.0)],
    "atan": [(-50.0, 50.0), (-1e12, 1e12)],
}


@functools.cache  # one compilation per function for the two tests below
def _apply(name: str):
    import numba

    lib, vec = getattr(math, name), vector_function(name)

    @numba.njit
    def both(x, a, b):
        for i in range(x.shape[0]):
            a[i] = lib(x[i])
            b[i] = vec(x[i])

    def run(x):
        a, b = np.empty_like(x), np.empty_like(x)
        both(x, a, b)
        return a, b

    return run


def ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ia, ib = a.view(np.int64), b.view(np.int64)
    ia = np.where(ia < 0, np.int64(-(2**63)) - ia, ia)
    ib = np.where(ib < 0, np.int64(-(2**63)) - ib, ib)
    return np.abs(ia - ib)


@pytest.mark.parametrize("name", sorted(RANGES))
def test_within_one_ulp_of_the_library(name):
    rng = np.random.default_rng(7)
    run = _apply(name)
    for lo, hi in RANGES[name]:
        x = rng.uniform(lo, hi, 50_000)
        if name in ("sin", "cos"):  # the worst cases of the reduction: near k pi/4
            k = np.arange(-2000, 2001) * (math.pi / 4)
            x = np.concatenate([x, k, np.nextafter(k, np.inf), np.nextafter(k, -np.inf)])
        a, b = run(x)
        assert ulps(a, b).max() <= 1, (name, lo, hi)


@pytest.mark.parametrize("name", sorted(RANGES))
def test_special_values_and_large_arguments_are_the_librarys(name):
    x = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 1e5, -3e7, 1e300, 5e-320])
    if name == "asin":
        x = np.array([0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 2.0, np.nan, 5e-320])
    a, b = _apply(name)(x)
    np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
    finite = ~np.isnan(a)
    assert ulps(a[finite], b[finite]).max() <= 1
    np.testing.assert_array_equal(np.signbit(a[finite]), np.signbit(b[finite]))  # -0.0


def test_a_kernel_compiled_with_vector_maths_uses_them():
    from rpfc._jit import njit

    def f(x):
        return math.sin(x) + math.atan(x)

    ieee, vec = njit(f), njit(f, variant="test_vector", maths="vector")
    vsin, vatan = vector_function("sin"), vector_function("atan")
    xs = np.random.default_rng(3).uniform(-3.0, 3.0, 200)
    x = next(float(v) for v in xs if vsin(v) != math.sin(v))  # a last-bit difference
    assert ieee(x) == math.sin(x) + math.atan(x)
    assert vec(x) == vsin(x) + vatan(x)
    assert vec(x) != ieee(x)
    with pytest.raises(ValueError, match="maths must be one of"):
        njit(f, variant="x", maths="fast")
