"""The gains and bounds of one loop as template data: C literals, the columns each product
reads (all of them, or only the non-zero gains), the inputs the law uses, a design hash.

Structural-zero elimination (``eliminate_zeros``) drops every product with an exactly
zero gain. ``0 * v`` adds ``+0`` to a sum, which leaves a finite sum unchanged bit for
bit, so the eliminated step equals the dense one for every finite input; it reads fewer
inputs (those with a zero column are not used, and not checked).
"""

from __future__ import annotations

import hashlib
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign
from rpfc.errors import DesignError

__all__ = ["c_literal", "c_real", "design_hash", "loop_data", "matrix_kind", "multiplications"]

PRODUCTS_PFC = ("Kx", "Kc")
PRODUCTS_RPFC = ("Kx", "Kc", "S", "Ksigma", "SAmI", "SB")
#: Smallest positive float (subnormal): a non-zero value below half of it rounds to 0.
FLOAT_TINY = np.float32(np.finfo(np.float32).smallest_subnormal)


def c_literal(value: float, precision: str, key: str = "value") -> str:
    """A C literal that round-trips ``value`` in the chosen precision.

    A value that is not finite, overflows float or rounds to 0 in float although it is not
    0 is refused, naming ``key`` (the matrix entry or constant).

    Parameters
    ----------
    value : float
        A finite number.
    precision : {"double", "float"}
        The C type the literal is read as.
    key : str, optional
        The name of the value in the messages (a matrix entry or a constant).

    Returns
    -------
    str
        The literal (with an ``f`` suffix for float).

    Raises
    ------
    DesignError
        ``value`` is not finite, overflows float, or rounds to 0 in float.

    Examples
    --------
    >>> c_literal(2.0, "double"), c_literal(0.1, "float"), c_literal(-1e-20, "double")
    ('2.0', '0.100000001f', '-9.9999999999999995e-21')
    >>> c_literal(1e39, "float", "T_Kx[0][0]")
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: T_Kx[0][0] = 1e+39 overflows float (largest 3.40282e+38); ...
    """
    v = float(value)
    if not math.isfinite(v):
        raise DesignError(f"{key}: cannot export a non-finite value {v!r}")
    if precision == "float":
        with np.errstate(over="ignore", under="ignore"):
            f = np.float32(v)
        if not math.isfinite(float(f)):
            raise DesignError(
                f"{key} = {v:g} overflows float (largest {float(np.finfo(np.float32).max):g}); "
                "export with precision double"
            )
        if f == 0.0 and v != 0.0:
            raise DesignError(
                f"{key} = {v:g} rounds to 0 in float (smallest {float(FLOAT_TINY):g}); "
                "export with precision double"
            )
        text = f"{float(f):.9g}"
    else:
        text = f"{v:.17g}"
        if float(text) != v:  # pragma: no cover - .17g always round-trips
            text = repr(v)
    if not any(c in text for c in ".e"):
        text += ".0"
    return text + ("f" if precision == "float" else "")


def c_real(value: float, precision: str, key: str = "value") -> str:
    """Like :func:`c_literal`, with ``+-inf`` as ``HUGE_VAL`` / ``HUGE_VALF`` (math.h).

    Examples
    --------
    >>> c_real(float("inf"), "float"), c_real(-float("inf"), "double"), c_real(1.0, "double")
    ('HUGE_VALF', '-HUGE_VAL', '1.0')
    """
    v = float(value)
    if math.isinf(v):
        return ("-" if v < 0 else "") + ("HUGE_VALF" if precision == "float" else "HUGE_VAL")
    return c_literal(v, precision, key)


def matrix_kind(name: str) -> str:
    """What an exported table holds: ``"lower"``, ``"upper"``, ``"rate"`` (the input
    limits) or ``"gain"`` (any other table), from its name.

    Examples
    --------
    >>> [matrix_kind(n) for n in ("T_Kx", "R_lower", "upper", "T_rate_dt")]
    ['gain', 'lower', 'upper', 'rate']
    """
    for kind, suffix in (("lower", "lower"), ("upper", "upper"), ("rate", "rate_dt")):
        if name == suffix or name.endswith("_" + suffix):
            return kind
    return "gain"


def _matrix(name: str, arr: NDArray[np.float64], doc: str, precision: str) -> dict[str, Any]:
    a = np.atleast_2d(np.asarray(arr, dtype=float))
    conv = c_literal if matrix_kind(name) == "gain" else c_real  # bounds may be +-inf
    return {
        "name": name,
        "doc": doc,
        "rows": a.shape[0],
        "cols": a.shape[1],
        "entries": [
            [conv(v, precision, f"{name}[{i}][{j}]") for j, v in enumerate(row)]
            for i, row in enumerate(a)
        ],
        "kind": matrix_kind(name),
        "values": a,
    }


def _gains(d: PFCDesign | RPFCDesign) -> dict[str, tuple[NDArray[np.float64], str]]:
    out = {"Kx": (d.Kx, "state gain of u0"), "Kc": (d.Kc, "command gain of u0")}
    if isinstance(d, RPFCDesign):
        out.update(
            S=(d.switching_matrix, "switching matrix S"),
            Ksigma=(d.Ksigma, "u1 = Ksigma sigma"),
            SAmI=(d.SAmI, "S (A - I), z update"),
            SB=(d.SB, "S B, z update"),
        )
    return out


def _bounds(
    d: PFCDesign | RPFCDesign, precision: str
) -> dict[str, tuple[NDArray[np.float64], str]]:
    """The input bounds as 1 x m rows (+-inf stays infinite: HUGE_VAL in C, so that the
    clip of an overflowing demand is the one Python makes)."""
    del precision
    lim = d.input_limits
    if lim is None:
        return {}
    out = {
        "lower": (np.asarray(lim.lower, dtype=float).reshape(1, -1), "lower bounds of u"),
        "upper": (np.asarray(lim.upper, dtype=float).reshape(1, -1), "upper bounds of u"),
    }
    if lim.rate is not None:
        rate = (np.asarray(lim.rate, dtype=float) * d.model.dt).reshape(1, -1)
        out["rate_dt"] = (rate, "rate bounds times dt, per step")
    return out


def loop_data(
    d: PFCDesign | RPFCDesign,
    *,
    pre: str,
    fn: str,
    lst: str,
    title: str,
    precision: str,
    eliminate_zeros: bool,
    downstream: bool,
) -> dict[str, Any]:
    """Everything ``_law.c.j2`` needs to generate one loop's step.

    ``cols[product][i]`` lists the columns row i of that product reads; ``x_used`` and
    ``yc_used`` the inputs the law reads (the ones the step checks).
    """
    rp = isinstance(d, RPFCDesign)
    m, n = d.Kx.shape
    gains = _gains(d)
    mats = [_matrix(pre + k, v, doc, precision) for k, (v, doc) in gains.items()]
    mats += [_matrix(pre + k, v, doc, precision) for k, (v, doc) in _bounds(d, precision).items()]
    cols: dict[str, list[list[int]]] = {}
    for key in PRODUCTS_RPFC:
        if key not in gains:
            cols[key] = [[] for _ in range(m)]
            continue
        a = np.asarray(gains[key][0], dtype=float)
        if eliminate_zeros:  # zero in the exported precision: the product is exactly +0
            lit = (a.astype(np.float32) if precision == "float" else a) != 0.0
            cols[key] = [[int(j) for j in np.flatnonzero(row)] for row in lit]
        else:
            cols[key] = [list(range(a.shape[1])) for _ in range(a.shape[0])]
    x_used = sorted({j for key in ("Kx", "S", "SAmI") for row in cols[key] for j in row})
    yc_used = sorted({j for row in cols["Kc"] for j in row})
    lim = d.input_limits
    return {
        "fn": fn,
        "lst": lst,
        "pre": pre,
        "title": title,
        "nx": n,
        "nu": m,
        "rpfc": rp,
        "limited": lim is not None,
        "rated": lim is not None and lim.rate is not None,
        "aw": d.anti_windup if isinstance(d, RPFCDesign) else "none",
        "downstream": downstream,
        "cols": cols,
        "x_used": x_used,
        "yc_used": yc_used,
        "matrices": mats,
        "multiplications": multiplications(cols, rp, lim is not None, d, downstream),
    }


def multiplications(
    cols: dict[str, list[list[int]]],
    rp: bool,
    limited: bool,
    d: PFCDesign | RPFCDesign,
    downstream: bool = False,
) -> int:
    """Multiplications by a gain in one step of the loop (the products of the law; with
    ``downstream``, a limited loop is also told the input applied downstream every step,
    which feeds z once more)."""
    keys = PRODUCTS_RPFC if rp else PRODUCTS_PFC
    count = sum(len(row) for k in keys for row in cols[k])
    if rp and limited and isinstance(d, RPFCDesign) and d.anti_windup in ("applied", "backcalc"):
        feeds = 2 if downstream else 1  # q += S B (u_c - u); downstream: q += S B (applied - u)
        count += feeds * sum(len(row) for row in cols["SB"])
        if d.anti_windup == "backcalc":
            count += feeds * len(cols["SB"])  # times the tracking gain g, per channel
    return count


def design_hash(*parts: Any) -> str:
    """First 16 hex digits of the SHA-256 of the design's numbers (and names), so that a
    header can be matched to the design it came from, whatever the precision.

    Examples
    --------
    >>> design_hash("PFC", np.eye(2)) == design_hash("PFC", np.eye(2))
    True
    >>> design_hash("PFC", np.eye(2)) == design_hash("PFC", 2 * np.eye(2))
    False
    """
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, np.ndarray):
            a = np.ascontiguousarray(part, dtype="<f8")
            h.update(repr(a.shape).encode() + a.tobytes())
        else:
            h.update(repr(part).encode("utf-8", "surrogatepass"))
        h.update(b"\x00")
    return h.hexdigest()[:16]
