"""Accurate special functions that compile to straight-line, vectorisable code.

The compiled campaign kernels can be built with these in place of the IEEE library's
``sin``, ``cos``, ``asin`` and ``atan`` (:func:`rpfc._jit.njit` with ``maths="vector"``
puts :data:`FUNCTIONS` in place of the ``math`` module's; each is compiled once and
called by the kernels, its helpers inlined into it). A library call costs 9-11 ns and
stops LLVM from vectorising the loop around it; these are polynomial code (in a loop
over an array without the library fallback, about 1 ns a value).

- ``sin``, ``cos``: the argument is reduced to ``[-pi/4, pi/4]`` without
  branches by a three-part Cody-Waite reduction for ``|x| < 1e5`` (the reduced argument
  as a double-double, fdlibm's ``__ieee754_rem_pio2`` medium case with all three steps
  always taken), then fdlibm's kernels ``__kernel_sin`` / ``__kernel_cos`` (the FreeBSD
  msun versions); other arguments (large, inf, NaN) go to the library function, lane by
  lane. (``tan``, once per sample, stays the library's: the ratio of the kernels is
  2 ulp off.)
- ``atan``: fdlibm's ``s_atan`` with its five argument ranges chosen by selects.
- ``asin``: fdlibm's ``e_asin`` rational approximation for ``|x| < 0.5``; the library
  function beyond.

Measured error against the IEEE library over the ranges the flights use
(``python benchmarks/vector_maths_ulp.py``; docs/guide/performance.md): at most 1 ulp.

The polynomial coefficients and the reduction constants are those of fdlibm:

    Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
    Developed at SunPro, a Sun Microsystems, Inc. business.
    Permission to use, copy, modify, and distribute this software is freely granted,
    provided that this notice is preserved.
"""

from __future__ import annotations

import math as _m

__all__ = [
    "FUNCTIONS",
    "HELPERS",
    "asin",
    "atan",
    "beyond_sincos",
    "cos",
    "sin",
    "sincos",
    "sincos_any",
    "tan_of",
    "times_reciprocal",
]

# Cody-Waite pieces of pi/2 (33 bits each, so n * piece is exact for |n| < 2^20)
_INVPIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_2T = 2.02226624879595063154e-21
_PIO2_3 = 2.02226624871116645580e-21
_PIO2_3T = 8.47842766036889956997e-32
_ROUND = 6755399441055744.0  # 1.5 * 2^52: (y + _ROUND) - _ROUND rounds y to an integer
_REDUCED_BELOW = 1e5
_PIO4 = 7.85398163397448278999e-01  # below it the kernels take x itself
# the library functions (names that are not those of this module's functions)
_LIB_SIN, _LIB_COS, _LIB_ASIN, _COPYSIGN = _m.sin, _m.cos, _m.asin, _m.copysign

_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11

_ATANHI = (
    4.63647609000806093515e-01,  # atan(0.5)
    7.85398163397448278999e-01,  # atan(1)
    9.82793723247329054082e-01,  # atan(1.5)
    1.57079632679489655800e00,  # atan(inf)
)
_ATANLO = (
    2.26987774529616870924e-17,
    3.06161699786838301793e-17,
    1.39033110312309984516e-17,
    6.12323399573676603587e-17,
)
_AT = (
    3.33333333333329318027e-01,
    -1.99999999998764832476e-01,
    1.42857142725034663711e-01,
    -1.11111104054623557880e-01,
    9.09088713343650656196e-02,
    -7.69187620504482999495e-02,
    6.66107313738753120669e-02,
    -5.83357013379057348645e-02,
    4.97687799461593236017e-02,
    -3.65315727442169155270e-02,
    1.62858201153657823623e-02,
)

_PS0 = 1.66666666666666657415e-01
_PS1 = -3.25565818622400915405e-01
_PS2 = 2.01212532134862925881e-01
_PS3 = -4.00555345006794114027e-02
_PS4 = 7.91534994289814532176e-04
_PS5 = 3.47933107596021167570e-05
_QS1 = -2.40339491173441421878e00
_QS2 = 2.02094576023350569471e00
_QS3 = -6.88283971605453293030e-01
_QS4 = 7.70381505559019352791e-02


def _reduce(x: float) -> tuple[float, float, int]:
    """x = n pi/2 + (y0 + y1), |y0 + y1| <= pi/4 (about), for |x| < 1e5."""
    fn = (x * _INVPIO2 + _ROUND) - _ROUND
    t = x - fn * _PIO2_1  # exact
    w = fn * _PIO2_2
    r = t - w
    w = fn * _PIO2_2T - ((t - r) - w)
    t = r
    w = fn * _PIO2_3
    r = t - w
    w = fn * _PIO2_3T - ((t - r) - w)
    y0 = r - w
    y1 = (r - y0) - w
    return y0, y1, int(fn)


def _ksin(x: float, y: float) -> float:
    """sin(x + y) on [-pi/4, pi/4], y the tail of x (fdlibm __kernel_sin)."""
    z = x * x
    w = z * z
    r = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    v = z * x
    return x - ((z * (0.5 * y - v * r) - y) - v * _S1)


def _kcos(x: float, y: float) -> float:
    """cos(x + y) on [-pi/4, pi/4], y the tail of x (fdlibm __kernel_cos)."""
    z = x * x
    w = z * z
    r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


def sin(x: float) -> float:
    """sin(x), at most 1 ulp from the IEEE library's."""
    ax = abs(x)
    if ax <= _PIO4:  # no reduction (fdlibm)
        return _ksin(x, 0.0)
    if not ax < _REDUCED_BELOW:  # large, inf or NaN: the library
        return _LIB_SIN(x)
    y0, y1, n = _reduce(x)
    a = _kcos(y0, y1) if n & 1 else _ksin(y0, y1)
    return -a if n & 2 else a


def cos(x: float) -> float:
    """cos(x), at most 1 ulp from the IEEE library's."""
    ax = abs(x)
    if ax <= _PIO4:
        return _kcos(x, 0.0)
    if not ax < _REDUCED_BELOW:
        return _LIB_COS(x)
    y0, y1, n = _reduce(x)
    a = _ksin(y0, y1) if n & 1 else _kcos(y0, y1)
    return -a if (n + 1) & 2 else a


def sincos(x: float) -> tuple[float, float]:
    """``(sin x, cos x)`` from one reduction, branch-free (LLVM vectorises a loop of it),
    equal to :func:`sin` and :func:`cos` for ``|x| < 1e5``; beyond, the caller uses those."""
    y0, y1, n = _reduce(x)  # n = 0, y0 = x, y1 = 0 for |x| <= pi/4: their kernels' input
    ks, kc = _ksin(y0, y1), _kcos(y0, y1)
    s = kc if n & 1 else ks
    c = ks if n & 1 else kc
    return -s if n & 2 else s, -c if (n + 1) & 2 else c


def beyond_sincos(x: float) -> bool:
    """True where :func:`sincos` does not reduce ``x`` (``|x| >= 1e5``, inf, NaN): there
    the caller takes the library's sin and cos."""
    return not abs(x) < _REDUCED_BELOW


def sincos_any(x: float) -> tuple[float, float]:
    """``(sin x, cos x)`` for any ``x``: :func:`sincos` below 1e5, else the library's."""
    ax = abs(x)
    if ax <= _PIO4:  # no reduction (the kernels' input as it is)
        return _ksin(x, 0.0), _kcos(x, 0.0)
    if ax < _REDUCED_BELOW:
        return sincos(x)
    return _LIB_SIN(x), _LIB_COS(x)


def tan_of(x: float, s: float, c: float) -> float:
    """``tan x`` as ``s / c`` from ``s, c = sin x, cos x`` (no third evaluation)."""
    return s / c


def times_reciprocal(a: float, b: float, inv_b: float) -> float:
    """``a / b`` as ``a * (1 / b)`` with the reciprocal computed once (at most 2 ulp from a / b)."""
    return a * inv_b


def atan(x: float) -> float:
    """atan(x), at most 1 ulp from the IEEE library's (fdlibm s_atan, the argument
    ranges chosen by selects)."""
    ax = abs(x)
    # ranges [0, 7/16), [7/16, 11/16), [11/16, 19/16), [19/16, 39/16), [39/16, inf]
    i = (ax >= 0.4375) + (ax >= 0.6875) + (ax >= 1.1875) + (ax >= 2.4375) - 1
    if i < 0:
        t = ax
    elif i == 0:
        t = (2.0 * ax - 1.0) / (2.0 + ax)
    elif i == 1:
        t = (ax - 1.0) / (ax + 1.0)
    elif i == 2:
        t = (ax - 1.5) / (1.0 + 1.5 * ax)
    else:
        t = -1.0 / ax
    z = t * t
    w = z * z
    a = _AT
    s1 = z * (a[0] + w * (a[2] + w * (a[4] + w * (a[6] + w * (a[8] + w * a[10])))))
    s2 = w * (a[1] + w * (a[3] + w * (a[5] + w * (a[7] + w * a[9]))))
    r = ax - ax * (s1 + s2) if i < 0 else _ATANHI[i] - ((t * (s1 + s2) - _ATANLO[i]) - t)
    return _COPYSIGN(r, x) if ax == ax else x + x  # NaN stays NaN


def asin(x: float) -> float:
    """asin(x), at most 1 ulp from the IEEE library's: fdlibm's rational approximation
    for |x| < 0.5, the library beyond."""
    if not abs(x) < 0.5:
        return _LIB_ASIN(x)
    t = x * x
    p = t * (_PS0 + t * (_PS1 + t * (_PS2 + t * (_PS3 + t * (_PS4 + t * _PS5)))))
    q = 1.0 + t * (_QS1 + t * (_QS2 + t * (_QS3 + t * _QS4)))
    return x + x * (p / q)


#: The helpers the four functions call (inlined into them when compiled).
HELPERS = (_reduce, _ksin, _kcos, sincos)
#: The functions that replace the library's in a kernel compiled with ``maths="vector"``.
FUNCTIONS = (sin, cos, atan, asin)
