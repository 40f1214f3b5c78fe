"""Hypothesis strategies shared by the test modules (random square plants for PFC/RPFC)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from rpfc import SIGMA_REFERENCES


@st.composite
def rpfc_problems(draw):
    """(A, B, C, S, dt, points, T, sigma points, T_sigma, reading, rng) of a random plant:
    n in 2..5, m in 1..2, up to 3 points each, A scaled to spectral radius 0.3..1.05."""
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(2, 5))
    m = draw(st.integers(1, 2))
    N = draw(st.integers(1, 3))
    Ns = draw(st.integers(1, 3))
    points = sorted(draw(st.lists(st.integers(1, 25), min_size=N, max_size=N, unique=True)))
    spoints = sorted(draw(st.lists(st.integers(1, 25), min_size=Ns, max_size=Ns, unique=True)))
    reading = draw(st.sampled_from(SIGMA_REFERENCES))
    dt = draw(st.sampled_from([0.01, 0.05, 0.1]))
    T = draw(st.floats(0.02, 2.0))
    Ts = draw(st.floats(0.02, 2.0))
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    A *= rng.uniform(0.3, 1.05) / max(np.max(np.abs(np.linalg.eigvals(A))), 1e-9)
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(m, n))
    S = rng.normal(size=(m, n))
    return A, B, C, S, dt, tuple(points), T, tuple(spoints), Ts, reading, rng
