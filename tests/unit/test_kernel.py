"""The gain-form law (compiled engine, C export) equals the paper-form steps (eqs. 21, 48)."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import rpfc
from rpfc.control.kernel import gain_law_into, gain_law_reset, gain_pack
from rpfc.control.law import initial_state, law_step


@st.composite
def designs(draw):
    n = draw(st.integers(2, 5))
    m = draw(st.integers(1, min(2, n)))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    A = np.eye(n) + 0.05 * rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(m, n))
    model = rpfc.DiscreteModel(A, B, C, 0.05)
    p1 = draw(st.integers(1, 4))
    pts = (p1, p1 + draw(st.integers(1, 5)))
    S = rng.normal(size=(m, n))
    kind = draw(st.sampled_from(["pfc", "decay", "printed", "zero"]))
    try:
        with np.errstate(all="ignore"):
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if kind == "pfc":
                    d = rpfc.design_pfc(model, pts, 0.2, max_condition=1e8)
                else:
                    d = rpfc.design_rpfc(
                        model, pts, 0.2, S, (p1, p1 + 3), 0.3, kind, max_condition=1e8
                    )
    except rpfc.DesignError:
        assume(False)
    return d, seed


@given(designs())
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_gain_form_equals_paper_form(case):
    d, seed = case
    rng = np.random.default_rng(seed + 1)
    n, m = d.model.n, d.model.m
    x0 = rng.normal(size=n)
    pk = gain_pack(d)
    sig, sxp, q, comp = np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m)
    gain_law_reset(pk.S, x0, sig, sxp, q, comp)
    state = initial_state(d, x0)
    u0, u1, u = np.zeros(m), np.zeros(m), np.zeros(m)
    scale = 1.0 + np.abs(d.Kx).sum() + np.abs(d.Kc).sum()
    for _ in range(25):
        x, yc = rng.normal(size=n), rng.normal(size=m)
        gain_law_into(*pk, sig, sxp, q, comp, np.zeros(m), x, yc, u0, u1, u)
        ref, state = law_step(d, state, x, yc)
        assert_allclose(u, ref, rtol=1e-9, atol=1e-9 * scale)
        if isinstance(d, rpfc.RPFCDesign):
            assert_allclose(u0, state.u0, rtol=1e-9, atol=1e-9 * scale)
            assert_allclose(sig, state.sigma, rtol=1e-9, atol=1e-9 * (1 + np.abs(state.z).max()))
            # z(k+1) = S x(k) - sigma(k) + q(k)
            assert_allclose(
                sxp - sig + q, state.z, rtol=1e-9, atol=1e-9 * (1 + np.abs(state.z).max())
            )
