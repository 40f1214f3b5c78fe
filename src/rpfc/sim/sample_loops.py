"""The loops' part of a sample: a loop's block of a flight's work row, and what the parts
of :mod:`rpfc.sim.sample` do with it.

Each of a flight's two loops (translational, rotational) keeps its state in a block of the
flight's row (:data:`~rpfc.sim.layout.LOOP_BLOCK`, at :data:`TRANSLATIONAL` and
:data:`ROTATIONAL`): the loop's states ``x``, the RPFC states (sigma, S x(k - 1), q and the
compensation of the compensated sum), the hold flags of the anti-windup, the inputs
``u0``, ``u1``, ``u`` and the input applied and the one before. The functions below are
:func:`~rpfc._jit.jitable`: compiled, they are inlined into the parts; the Python engine
runs them as they are.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable
from rpfc.control.kernel import (
    gain_applied_into,
    gain_law_into,
    gain_law_reset,
    gain_limit_into,
    gain_windup_into,
)
from rpfc.sim.layout import LOOP_START, WORK_START
from rpfc.sim.packing import RunInputs

__all__ = ["ROTATIONAL", "TRANSLATIONAL", "loop_applied", "loop_law", "loop_limit", "reset_loop"]

FloatArray = NDArray[np.float64]

_HELPERS = (gain_law_into, gain_law_reset, gain_limit_into, gain_applied_into, gain_windup_into)
for _helper in _HELPERS:
    jitable(_helper)  # inlined into the compiled parts

#: Where each loop's block starts in a flight's row (module-level integers: numba reads
#: them as constants).
TRANSLATIONAL, ROTATIONAL = WORK_START["translational"], WORK_START["rotational"]
_LX, _SIG, _SXP, _Q, _COMP = (LOOP_START[n] for n in ("x", "sigma", "Sx_prev", "q", "comp"))
_HOLD, _UPREV, _APPL = LOOP_START["hold"], LOOP_START["u_prev"], LOOP_START["applied"]
_U, _U0, _U1 = LOOP_START["u"], LOOP_START["u0"], LOOP_START["u1"]


@jitable
def reset_loop(v: FloatArray, b: int, S: FloatArray) -> None:
    """z(0) = S x(0) (eq. 26), i.e. sigma(0) = 0, for the loop whose block starts at b."""
    gain_law_reset(
        S,
        v[b + _LX : b + _LX + 6],
        v[b + _SIG : b + _SIG + 3],
        v[b + _SXP : b + _SXP + 3],
        v[b + _Q : b + _Q + 3],
        v[b + _COMP : b + _COMP + 3],
    )


@jitable
def loop_law(v: FloatArray, b: int, yc: int, ins: RunInputs, r: int, j: int, axes: bool) -> None:
    """The law of loop ``j`` (block at ``b``) on its reference at ``yc`` in the row
    (``axes``: its matrices couple only the same axis)."""
    gain_law_into(
        ins.rp[r, j],
        ins.Kx[r, j],
        ins.Kc[r, j],
        ins.S[r, j],
        ins.Ks[r, j],
        ins.AmI[r, j],
        ins.Bm[r, j],
        v[b + _SIG : b + _SIG + 3],
        v[b + _SXP : b + _SXP + 3],
        v[b + _Q : b + _Q + 3],
        v[b + _COMP : b + _COMP + 3],
        v[b + _HOLD : b + _HOLD + 3],
        v[b + _LX : b + _LX + 6],
        v[yc : yc + 3],
        v[b + _U0 : b + _U0 + 3],
        v[b + _U1 : b + _U1 + 3],
        v[b + _U : b + _U + 3],
        axes,
    )


@jitable
def loop_limit(v: FloatArray, b: int, ins: RunInputs, r: int, j: int, k: int) -> None:
    """Input limits and anti-windup of loop ``j`` (block at ``b``), if it has them."""
    if ins.lim[r, j]:
        gain_limit_into(
            ins.mode[r, j],
            ins.lower[r, j],
            ins.upper[r, j],
            ins.rate_dt[r, j],
            k > 0,
            v[b + _UPREV : b + _UPREV + 3],
            ins.Bm[r, j],
            v[b + _U : b + _U + 3],
            v[b + _Q : b + _Q + 3],
            v[b + _HOLD : b + _HOLD + 3],
        )


@jitable
def loop_applied(v: FloatArray, b: int, ins: RunInputs, r: int, j: int) -> None:
    """Tell limited loop ``j`` the input the cascade really applied (in its block)."""
    if ins.lim[r, j]:
        gain_applied_into(
            ins.mode[r, j],
            ins.Bm[r, j],
            v[b + _U : b + _U + 3],
            v[b + _APPL : b + _APPL + 3],
            v[b + _UPREV : b + _UPREV + 3],
            v[b + _Q : b + _Q + 3],
            v[b + _HOLD : b + _HOLD + 3],
        )
