"""Shared by the benchmark scripts: the cost of the gain-form law inside compiled code."""

from __future__ import annotations

import time

import numpy as np

from rpfc._jit import jitted
from rpfc.control.kernel import gain_law_into, gain_pack
from rpfc.sim import compiled


def compiled_law_ns(design, reps: int = 2_000_000) -> float | None:
    """Nanoseconds per call of the RPFC/PFC law inside a numba loop (None without numba)."""
    if not compiled.available():
        return None
    import numba

    law = jitted(gain_law_into)
    pk = gain_pack(design)
    m, n = design.Kx.shape

    @numba.njit
    def loop(pk, reps):
        s, sxp, q, c = np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m)
        hold = np.zeros(m)  # no channel held (no input limits)
        x = np.full(n, 0.1)
        y = np.ones(m)
        u0, u1, u = np.empty(m), np.empty(m), np.empty(m)
        acc = 0.0
        for i in range(reps):
            x[0] = i * 1e-9
            law(
                pk.is_rpfc,
                pk.Kx,
                pk.Kc,
                pk.S,
                pk.Ksigma,
                pk.SAmI,
                pk.SB,
                s,
                sxp,
                q,
                c,
                hold,
                x,
                y,
                u0,
                u1,
                u,
            )
            acc += u[0]
        return acc

    loop(pk, 10)
    t0 = time.perf_counter()
    loop(pk, reps)
    return (time.perf_counter() - t0) / reps * 1e9
