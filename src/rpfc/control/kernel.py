"""The online PFC/RPFC law in gain form, written with plain loops.

Because both laws are linear, the eq. 21 / eq. 48 step equals

    u0    = Kx x + Kc yc                      (PFC, and RPFC's nominal part)
    sigma = S x - z                           (25)
    u1    = Ksigma sigma                      (48)-(49), Ksigma = I_u gamma^-1 [c_j I]_j
    z    <- z + S (A - I) x + S B u0          (37)
    u     = u0 + u1                           (23)

:func:`gain_law_into` is the one implementation of this form: the compiled flight engine
runs it under numba and the C export generates the same loops. Its equality with
:func:`~rpfc.control.pfc.pfc_step` / :func:`~rpfc.control.rpfc.rpfc_step` is a tested
property.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign

__all__ = ["GainPack", "gain_law_into", "gain_pack"]

FloatArray = NDArray[np.float64]

#: (is_rpfc, Kx, Kc, S, Ksigma, S(A-I), S B) — every array C-contiguous float64.
GainPack = tuple[bool, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]


def gain_pack(design: PFCDesign | RPFCDesign) -> GainPack:
    """The gain-form matrices of a design as a tuple the compiled kernels take.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> d = design_pfc(DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0), [1], 1.0)
    >>> pack = gain_pack(d)
    >>> pack[0], pack[1].shape, pack[3].shape
    (False, (1, 1), (1, 1))
    """
    def c(a: FloatArray) -> FloatArray:  # writable C-contiguous copy: one numba type
        return np.array(a, dtype=np.float64, order="C", copy=True)

    if isinstance(design, RPFCDesign):
        return (True, c(design.Kx), c(design.Kc), c(design.switching_matrix), c(design.Ksigma),
                c(design.SAmI), c(design.SB))
    m, n = design.Kx.shape
    return (False, c(design.Kx), c(design.Kc), np.zeros((m, n)), np.zeros((m, m)),
            np.zeros((m, n)), np.zeros((m, m)))


def gain_law_into(
    is_rpfc: bool,
    Kx: FloatArray,
    Kc: FloatArray,
    S: FloatArray,
    Ks: FloatArray,
    SAmI: FloatArray,
    SB: FloatArray,
    z: FloatArray,
    x: FloatArray,
    yc: FloatArray,
    u0: FloatArray,
    u1: FloatArray,
    sigma: FloatArray,
    u: FloatArray,
) -> None:
    """One step of the law in gain form; writes u0, u1, sigma, u and updates z in place.

    For PFC (``is_rpfc`` False) u1 and sigma are set to zero and z is untouched.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> d = design_pfc(DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0), [1], 1.0)
    >>> pk = gain_pack(d)
    >>> z, u0, u1, s, u = (np.zeros(1) for _ in range(5))
    >>> gain_law_into(*pk, z, np.zeros(1), np.ones(1), u0, u1, s, u)
    >>> u.round(4).tolist()
    [0.6321]
    """
    m, n = Kx.shape
    for i in range(m):
        a = 0.0
        for j in range(n):
            a += Kx[i, j] * x[j]
        for j in range(m):
            a += Kc[i, j] * yc[j]
        u0[i] = a
    if is_rpfc:
        for i in range(m):
            a = -z[i]
            for j in range(n):
                a += S[i, j] * x[j]
            sigma[i] = a
        for i in range(m):
            a = 0.0
            for j in range(m):
                a += Ks[i, j] * sigma[j]
            u1[i] = a
        for i in range(m):
            a = z[i]
            for j in range(n):
                a += SAmI[i, j] * x[j]
            for j in range(m):
                a += SB[i, j] * u0[j]
            z[i] = a
    else:
        for i in range(m):
            u1[i] = 0.0
            sigma[i] = 0.0
    for i in range(m):
        u[i] = u0[i] + u1[i]
