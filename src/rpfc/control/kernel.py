"""The online PFC/RPFC law in gain form, written with plain loops.

Because both laws are linear, the eq. 21 / eq. 48 step equals

    u0    = Kx x + Kc yc                      (PFC, and RPFC's nominal part)
    sigma = S x - z                           (25)
    u1    = Ksigma sigma                      (48)-(49), Ksigma = I_u gamma^-1 [c_j I]_j
    z    <- z + S (A - I) x + S B u0          (37)
    u     = u0 + u1                           (23)

Here sigma is carried instead of z, by the algebraically identical recursion

    sigma(k) = sigma(k-1) + (S x(k) - S x(k-1)) - q(k-1),
    q(k)     = S (A - I) x(k) + S B u0(k),     sigma(0) = 0 (z(0) = S x(0)),  q(-1) = 0

with ``S x(k-1)`` kept from the previous step (``z(k) = S x(k) - sigma(k)``), and the
increments summed with Kahan compensation. Under a constant disturbance sigma settles at
``-Ksigma^-1 d`` (several units in the paper's loops) while its increments are tiny, so
plain accumulation, of z or of sigma, rounds every step the same way: an exported
single-precision flight controller drifted by 3e-3 in sigma (4e-5 relative in the rotor
commands) in 20 s. With the rounding of ``S x`` telescoping and the sum compensated the
drift stays at the rounding of one step.

:func:`gain_law_into` is the one implementation of this form: the compiled flight engine
runs it under numba and the C export generates the same loops. Its equality with
:func:`~rpfc.control.pfc.pfc_step` / :func:`~rpfc.control.rpfc.rpfc_step` is a tested
property.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from rpfc.control.constraints import ANTI_WINDUP_MODES, BACKCALC_GAIN
from rpfc.control.law import LoopLaw
from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign
from rpfc.errors import DesignError

__all__ = [
    "ANTI_WINDUP_CODES",
    "GainPack",
    "LimitPack",
    "axes_decoupled",
    "gain_applied_into",
    "gain_law_into",
    "gain_law_reset",
    "gain_limit_into",
    "gain_pack",
    "gain_windup_into",
    "limit_pack",
]

#: Integer code of each anti-windup mode in the kernels (rpfc.control.constraints).
ANTI_WINDUP_CODES = {name: i for i, name in enumerate(ANTI_WINDUP_MODES)}
AW_APPLIED = ANTI_WINDUP_CODES["applied"]
AW_CONDITIONAL = ANTI_WINDUP_CODES["conditional"]
AW_BACKCALC = ANTI_WINDUP_CODES["backcalc"]

FloatArray = NDArray[np.float64]


class GainPack(NamedTuple):
    """The gain-form matrices of one loop, as the compiled kernels take them (numba
    accepts this named tuple). Every array is C-contiguous float64; for PFC the RPFC
    matrices are zeros of their shapes.

    Attributes
    ----------
    is_rpfc : bool
    Kx : ndarray (m, n)
    Kc : ndarray (m, m)
    S : ndarray (m, n)
        Switching matrix (25).
    Ksigma : ndarray (m, m)
        (48)-(49).
    SAmI : ndarray (m, n)
        S (A - I).
    SB : ndarray (m, m)
        S B.
    """

    is_rpfc: bool
    Kx: FloatArray
    Kc: FloatArray
    S: FloatArray
    Ksigma: FloatArray
    SAmI: FloatArray
    SB: FloatArray


def gain_pack(design: LoopLaw[Any]) -> GainPack:
    """The gain-form matrices of a design as the :class:`GainPack` the compiled kernels take.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> d = design_pfc(DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0), [1], 1.0)
    >>> pack = gain_pack(d)
    >>> pack.is_rpfc, pack.Kx.shape, pack.S.shape
    (False, (1, 1), (1, 1))
    """

    def c(a: FloatArray) -> FloatArray:  # writable C-contiguous copy: one numba type
        return np.array(a, dtype=np.float64, order="C", copy=True)

    if not isinstance(design, (PFCDesign, RPFCDesign)):
        raise DesignError(
            f"the gain form exists for PFC and RPFC designs, not {type(design).__name__}"
        )
    if isinstance(design, RPFCDesign):
        return GainPack(
            True,
            c(design.Kx),
            c(design.Kc),
            c(design.switching_matrix),
            c(design.Ksigma),
            c(design.SAmI),
            c(design.SB),
        )
    m, n = design.Kx.shape
    return GainPack(
        False,
        c(design.Kx),
        c(design.Kc),
        np.zeros((m, n)),
        np.zeros((m, m)),
        np.zeros((m, n)),
        np.zeros((m, m)),
    )


def gain_law_reset(
    S: FloatArray,
    x0: FloatArray,
    sigma: FloatArray,
    Sx_prev: FloatArray,
    q: FloatArray,
    comp: FloatArray,
) -> None:
    """Reset the carried state at x0: sigma = 0 (z = S x0), S x(-1) = S x0, q(-1) = 0.

    Every output array is written in place (the Kahan compensation ``comp`` too).

    Examples
    --------
    >>> S = np.array([[1.0, 10.0]])
    >>> sigma, Sx_prev, q, comp = np.ones(1), np.zeros(1), np.ones(1), np.ones(1)
    >>> gain_law_reset(S, np.array([1.0, 2.0]), sigma, Sx_prev, q, comp)
    >>> Sx_prev.tolist(), sigma.tolist(), q.tolist(), comp.tolist()
    ([21.0], [0.0], [0.0], [0.0])
    """
    m, n = S.shape
    for i in range(m):
        a = 0.0
        for j in range(n):
            a += S[i, j] * x0[j]
        Sx_prev[i] = a
        sigma[i] = 0.0
        q[i] = 0.0
        comp[i] = 0.0


def gain_law_into(
    is_rpfc: bool,
    Kx: FloatArray,
    Kc: FloatArray,
    S: FloatArray,
    Ks: FloatArray,
    SAmI: FloatArray,
    SB: FloatArray,
    sigma: FloatArray,
    Sx_prev: FloatArray,
    q: FloatArray,
    comp: FloatArray,
    hold: FloatArray,
    x: FloatArray,
    yc: FloatArray,
    u0: FloatArray,
    u1: FloatArray,
    u: FloatArray,
    axes: bool = False,
) -> None:
    """One step of the law in gain form; writes u0, u1, u and updates sigma, Sx_prev, q
    and the Kahan compensation ``comp``.

    For PFC (``is_rpfc`` False) u1 and sigma are zero. On channels with ``hold[i]``
    nonzero (the "conditional" anti-windup, :func:`gain_limit_into`) sigma keeps its
    value. ``axes`` True says that every matrix couples only the same axis (entry
    ``(i, j)`` is zero unless ``j % m == i``, :func:`axes_decoupled`; the paper's loops):
    the products of the zero entries are then skipped, with the same result bit for bit
    while ``x``, ``yc``, ``sigma`` and ``u0`` are finite (such a product is a signed
    zero, and a sum that starts at +0 is never -0, so adding it changes nothing).

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> d = design_pfc(DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0), [1], 1.0)
    >>> pk = gain_pack(d)
    >>> s, sxp, q, c, h, u0, u1, u = (np.zeros(1) for _ in range(8))
    >>> gain_law_into(*pk, s, sxp, q, c, h, np.zeros(1), np.ones(1), u0, u1, u)
    >>> u.round(4).tolist()
    [0.6321]
    """
    m, n = Kx.shape
    for i in range(m):
        j0, dj = (i, m) if axes else (0, 1)  # the columns that may be nonzero in row i
        a = 0.0
        for j in range(j0, n, dj):
            a += Kx[i, j] * x[j]
        for j in range(j0, m, dj):
            a += Kc[i, j] * yc[j]
        u0[i] = a
    if is_rpfc:
        for i in range(m):
            j0, dj = (i, m) if axes else (0, 1)
            sx = 0.0
            for j in range(j0, n, dj):
                sx += S[i, j] * x[j]
            if hold[i] == 0.0:
                # sigma += (S x(k) - S x(k-1)) - q(k-1), compensated   (25) with (37)
                y = ((sx - Sx_prev[i]) - q[i]) - comp[i]
                t = sigma[i] + y
                comp[i] = (t - sigma[i]) - y
                sigma[i] = t
            Sx_prev[i] = sx
        for i in range(m):
            j0, dj = (i, m) if axes else (0, 1)
            a = 0.0
            for j in range(j0, m, dj):
                a += Ks[i, j] * sigma[j]
            u1[i] = a  # (48)-(49)
        for i in range(m):
            j0, dj = (i, m) if axes else (0, 1)
            a = 0.0
            for j in range(j0, n, dj):
                a += SAmI[i, j] * x[j]
            for j in range(j0, m, dj):
                a += SB[i, j] * u0[j]
            q[i] = a  # z(k+1) - z(k), eq. (37)
    else:
        for i in range(m):
            u1[i] = 0.0
            sigma[i] = 0.0
    for i in range(m):
        u[i] = u0[i] + u1[i]


def axes_decoupled(*matrices: FloatArray) -> NDArray[np.bool_]:
    """Which leading-index rows of ``matrices`` (each (..., m, n), the same m) couple
    only the same axis: every entry ``(i, j)`` with ``j % m != i`` is zero, so that
    :func:`gain_law_into` may take ``axes=True``.

    Examples
    --------
    >>> diag = np.zeros((2, 3, 6)); diag[:, [0, 1, 2], [0, 1, 2]] = 1.0; diag[:, 0, 3] = 2.0
    >>> coupled = diag.copy(); coupled[1, 0, 1] = 1e-300
    >>> axes_decoupled(diag, coupled).tolist()
    [True, False]
    """
    R = matrices[0].shape[0]
    bad = np.zeros(R, dtype=bool)
    for a in matrices:
        nonzero_off = np.logical_and(a != 0.0, _off_axes(*a.shape[-2:]))
        bad |= nonzero_off.reshape(R, -1).any(axis=1)
    return ~bad


@functools.cache
def _off_axes(m: int, n: int) -> NDArray[np.bool_]:
    """The entries (i, j) of an (m, n) matrix with ``j % m != i`` (read-only)."""
    off = (np.arange(n)[None, :] % m) != np.arange(m)[:, None]
    off.setflags(write=False)
    return off


class LimitPack(NamedTuple):
    """The input limits of one loop as the compiled kernels take them.

    Attributes
    ----------
    limited : bool
        False: no limits (the law as published).
    mode : int
        :data:`ANTI_WINDUP_CODES` of the anti-windup mode.
    lower, upper : ndarray (m,)
        Box bounds (+-inf: none).
    rate_dt : ndarray (m,)
        Rate bound times dt, per step (inf: none).
    """

    limited: bool
    mode: int
    lower: FloatArray
    upper: FloatArray
    rate_dt: FloatArray


def limit_pack(design: LoopLaw[Any]) -> LimitPack:
    """The :class:`LimitPack` of a PFC or RPFC design.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> d = design_pfc(DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0), [1], 1.0,
    ...                input_limits=([-1.0], [1.0]))
    >>> lp = limit_pack(d)
    >>> lp.limited, lp.upper.tolist(), lp.rate_dt.tolist()
    (True, [1.0], [inf])
    """
    lim = getattr(design, "input_limits", None)
    m = design.Kx.shape[0]
    mode = ANTI_WINDUP_CODES[getattr(design, "anti_windup", "none")]
    if lim is None:
        inf = np.full(m, np.inf)
        return LimitPack(False, mode, -inf, inf.copy(), inf.copy())
    rate = np.full(m, np.inf) if lim.rate is None else lim.rate * design.model.dt
    return LimitPack(
        True,
        mode,
        np.array(lim.lower, dtype=np.float64),
        np.array(lim.upper, dtype=np.float64),
        np.array(rate, dtype=np.float64),
    )


def gain_limit_into(
    mode: int,
    lower: FloatArray,
    upper: FloatArray,
    rate_dt: FloatArray,
    have_prev: bool,
    u_prev: FloatArray,
    SB: FloatArray,
    u: FloatArray,
    q: FloatArray,
    hold: FloatArray,
) -> None:
    """Constrain ``u`` in place (box, and the rate window around ``u_prev`` when
    ``have_prev``; :func:`~rpfc.control.constraints.constrain`), store it in ``u_prev``
    and apply the anti-windup: "applied" adds ``S B (u_c - u)`` to q (the z increment),
    "backcalc" adds ``g S B (u_c - u)`` (g = :data:`~rpfc.control.constraints.BACKCALC_GAIN`),
    "conditional" sets ``hold`` on the active channels (sigma held at the next step).
    """
    m = u.shape[0]
    # the constrained input goes to u_prev first (each channel's rate window reads its
    # own u_prev before), so u keeps the demand until u_c - u is used: no work array
    for i in range(m):
        lo = lower[i]
        hi = upper[i]
        if have_prev:
            lo = min(max(lo, u_prev[i] - rate_dt[i]), hi)
            hi = max(min(hi, u_prev[i] + rate_dt[i]), lo)
        uc = min(max(u[i], lo), hi)
        if mode == AW_CONDITIONAL:
            hold[i] = 1.0 if uc != u[i] else 0.0
        u_prev[i] = uc
    gain_windup_into(mode, SB, u_prev, u, q)
    for i in range(m):
        u[i] = u_prev[i]


def gain_applied_into(
    mode: int,
    SB: FloatArray,
    u: FloatArray,
    applied: FloatArray,
    u_prev: FloatArray,
    q: FloatArray,
    hold: FloatArray,
) -> None:
    """Tell a limited loop the input really applied downstream
    (:func:`~rpfc.control.constraints.law_applied` in gain form)."""
    m = u.shape[0]
    for i in range(m):
        if mode == AW_CONDITIONAL and applied[i] != u[i]:
            hold[i] = 1.0
        u_prev[i] = applied[i]
    gain_windup_into(mode, SB, applied, u, q)


def gain_windup_into(
    mode: int, SB: FloatArray, applied: FloatArray, u: FloatArray, q: FloatArray
) -> None:
    """The anti-windup's z correction: "applied" adds ``S B (applied - u)`` to q (the z
    increment), "backcalc" ``g S B (applied - u)``
    (g = :data:`~rpfc.control.constraints.BACKCALC_GAIN`); other modes nothing."""
    m = u.shape[0]
    if mode in (AW_APPLIED, AW_BACKCALC):
        for i in range(m):
            a = 0.0
            for j in range(m):
                a += SB[i, j] * (applied[j] - u[j])
            q[i] += a if mode == AW_APPLIED else BACKCALC_GAIN * a
