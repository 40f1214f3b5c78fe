"""Input constraints of a loop law and the anti-windup of RPFC (docs/guide/saturation.md).

A law with :class:`InputLimits` returns the constrained input

    u_c(k) = clip(u(k), lo'(k), hi'(k)),
    lo'(k) = max(lower, u_c(k-1) - rate dt),  hi'(k) = min(upper, u_c(k-1) + rate dt)

(the rate window applies from the second step: there is no previous input at a reset)
and flags the channels where ``u_c != u`` as *active*.

RPFC winds up under saturation because its switching function integrates what the
plant did differently from the nominal model driven by ``u0`` (eqs. 25, 37): with the
input clipped, ``sigma(k+1) = sigma(k) + S B (u_c - u0) + S d`` no longer converges and
``u1 = Ksigma sigma`` grows without bound. The anti-windup modes of
:data:`ANTI_WINDUP_MODES` change the z update (37):

``"none"``
    ``z(k+1) = z(k) + S (A - I) x(k) + S B u0(k)`` (the paper; bit-identical to an
    unconstrained design when the bounds are inactive).
``"applied"``
    ``z(k+1) = z(k) + S (A - I) x(k) + S B (u_c(k) - u1(k))`` (computed as
    ``u0 + (u_c - u)``, exactly u0 where no bound acts): the internal model is fed
    the input actually applied less the sliding correction, so sigma only measures what
    the plant did differently from the model under the applied input (the PFC practice
    of an independent internal model fed with the applied input, Richalet & O'Donovan,
    *Predictive Functional Control*, Springer 2009, ch. 7; the back-calculation of
    Åström & Hägglund, *Advanced PID Control*, ISA 2006, §3.5, with unit tracking gain).
    Unconstrained, ``u_c - u1 = u0``: identical to ``"none"``.
``"conditional"``
    ``sigma_i(k+1) = sigma_i(k)`` on every channel i active at step k, else (25), (37):
    the integration of sigma is held while its channel saturates (conditional
    integration, Åström & Hägglund 2006 §3.5; Hippe, *Windup in Control*, Springer 2006,
    ch. 1).
``"backcalc"``
    ``z(k+1) = z(k) + S (A - I) x(k) + S B (u0(k) + g (u_c(k) - u(k)))`` with the tracking
    gain ``g =`` :data:`BACKCALC_GAIN` (3): back-calculation, the integrator corrected by
    the saturation excess ``u_c - u`` (Åström & Murray, *Feedback Systems*, Princeton
    2008, §10.4; Åström & Hägglund 2006 §3.5). In sigma,
    ``sigma(k+1) = sigma(k) + S B u1(k) - (g - 1) S B (u(k) - u_c(k)) + S d(k)``: ``g = 1`` is
    ``"applied"``; with ``g > 1`` the excess drives u1 back, and under a lasting
    saturation it settles at ``u1 = ((g - 1)(u_c - u0) - (S B)^-1 S d) / g``, i.e. towards
    the authority ``u_c - u0`` that u0 leaves. The excess is relaxed per sample by
    ``I + g Ksigma S B`` (stable for ``g (1 - lambda) < 2`` over the eigenvalues lambda
    of ``I + Ksigma S B``; the paper's loops: g < 84 translational, g < 16 rotational),
    a tracking time constant ``T_t`` of about T_sigma / g (0.14 s and 0.022 s in the
    paper's loops with g = 3). Unconstrained ``u_c - u = 0``: identical to ``"none"``.

A cascade that clips further downstream (the tilt limit, the mixer) reports the input it
really applied with :func:`law_applied`, so the anti-windup acts on that input.

The stability verdict of :func:`~rpfc.control.stability.closed_loop` is a linear one: it
holds in the unconstrained region only.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.errors import DesignError

if TYPE_CHECKING:
    from rpfc.control.law import LoopLaw

__all__ = [
    "ANTI_WINDUP_MODES",
    "BACKCALC_GAIN",
    "InputLimits",
    "InputLimitsLike",
    "backcalc_radius",
    "check_anti_windup",
    "check_backcalc",
    "check_input_limits",
    "constrain",
    "law_applied",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Names of the RPFC anti-windup modes (module docstring; docs/guide/saturation.md).
ANTI_WINDUP_MODES = ("none", "applied", "conditional", "backcalc")

#: Tracking gain g of the ``"backcalc"`` mode: z is fed ``u0 + g (u_c - u)`` (module
#: docstring). g = 1 would be ``"applied"``; 3 measured best of 1.5, 2, 3 and 5 on the
#: realistic limits (docs/guide/saturation.md).
BACKCALC_GAIN = 3.0


def _frozen_vector(value: ArrayLike, m: int, name: str) -> FloatArray:
    try:
        v = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"{name} must be a number or a vector of {m} numbers") from exc
    if v.ndim == 0:
        v = np.full(m, float(v))
    if v.shape != (m,):
        raise DesignError(f"{name} must have {m} entries (one per input), got shape {v.shape}")
    if np.any(np.isnan(v)):
        raise DesignError(f"{name} has NaN entries: {v.tolist()}")
    v.setflags(write=False)
    return v


@dataclass(frozen=True, eq=False)
class InputLimits:
    """Per-channel box bounds and optional rate bounds of a law's input.

    Attributes
    ----------
    lower, upper : ndarray, shape (m,)
        ``lower <= u <= upper`` in the input's units (``-inf`` / ``inf``: unbounded).
    rate : ndarray, shape (m,) or None
        ``|u(k) - u(k-1)| <= rate dt`` (input units per second; ``inf``: unbounded).

    Examples
    --------
    >>> lim = InputLimits.of(2, lower=-1.0, upper=[1.0, 2.0])
    >>> lim.lower.tolist(), lim.upper.tolist(), lim.rate is None
    ([-1.0, -1.0], [1.0, 2.0], True)
    >>> InputLimits.of(1, lower=1.0, upper=0.0)
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: input_limits: lower (1.0) must be below upper (0.0) on channel 0
    """

    lower: FloatArray
    upper: FloatArray
    rate: FloatArray | None = None

    @classmethod
    def of(
        cls,
        m: int,
        lower: ArrayLike = -np.inf,
        upper: ArrayLike = np.inf,
        rate: ArrayLike | None = None,
        name: str = "input_limits",
    ) -> InputLimits:
        """Validated limits for an ``m``-input law (scalars broadcast to every channel).

        Parameters
        ----------
        m : int
            The number of inputs.
        lower, upper : array_like, optional
            The bounds of each input, in its units (default unbounded).
        rate : array_like, optional
            The largest change of each input per second (units/s; default none).
        name : str, optional
            The key the messages name.

        Returns
        -------
        InputLimits
            The frozen, validated limits.

        Raises
        ------
        DesignError
            A bound of the wrong size, not finite where it must be, or lower >= upper.
        """
        lo = _frozen_vector(lower, m, f"{name}.lower")
        hi = _frozen_vector(upper, m, f"{name}.upper")
        for i in range(m):
            if not lo[i] < hi[i]:
                raise DesignError(
                    f"{name}: lower ({lo[i]}) must be below upper ({hi[i]}) on channel {i}"
                )
        r = None
        if rate is not None:
            r = _frozen_vector(rate, m, f"{name}.rate")
            if np.any(r <= 0):
                raise DesignError(f"{name}.rate must be > 0 on every channel, got {r.tolist()}")
        return cls(lower=lo, upper=hi, rate=r)

    @property
    def m(self) -> int:
        """Number of inputs."""
        return int(self.lower.shape[0])


#: What a design's ``input_limits`` accepts (:func:`check_input_limits`): None (unbounded),
#: an :class:`InputLimits`, a ``(lower, upper)`` pair, or a mapping with ``lower``,
#: ``upper`` and ``rate`` (any of them).
InputLimitsLike = InputLimits | Sequence[ArrayLike] | Mapping[str, ArrayLike] | None


def check_input_limits(
    value: InputLimitsLike, m: int, name: str = "input_limits"
) -> InputLimits | None:
    """``value`` as :class:`InputLimits` for ``m`` inputs: None, an InputLimits, a
    ``(lower, upper)`` pair or a mapping with ``lower``, ``upper`` and ``rate``.

    Examples
    --------
    >>> check_input_limits(([-1.0], [1.0]), 1).upper.tolist()
    [1.0]
    >>> check_input_limits(None, 3) is None
    True
    """
    if value is None or isinstance(value, InputLimits):
        if value is not None and value.m != m:
            raise DesignError(f"{name} has {value.m} channels, the plant has {m} inputs")
        return value
    if isinstance(value, dict):
        unknown = set(value) - {"lower", "upper", "rate"}
        if unknown:
            raise DesignError(f"{name} has unknown keys {sorted(unknown)} (lower, upper, rate)")
        return InputLimits.of(m, name=name, **value)
    if isinstance(value, Sequence) and len(value) == 2:
        return InputLimits.of(m, value[0], value[1], name=name)
    raise DesignError(
        f"{name} must be None, InputLimits, (lower, upper) or a mapping, got {type(value).__name__}"
    )


def check_anti_windup(mode: str) -> str:
    """``mode`` if it is one of :data:`ANTI_WINDUP_MODES`, else DesignError.

    Examples
    --------
    >>> check_anti_windup("applied")
    'applied'
    """
    if mode not in ANTI_WINDUP_MODES:
        raise DesignError(
            f"anti_windup must be one of {', '.join(map(repr, ANTI_WINDUP_MODES))}, got {mode!r}"
        )
    return mode


def backcalc_radius(Ksigma: ArrayLike, SB: ArrayLike, gain: float = BACKCALC_GAIN) -> float:
    """Spectral radius of ``I + g Ksigma S B``: how the ``"backcalc"`` mode relaxes the
    excess with every channel saturated (module docstring); it needs a radius below 1.

    Examples
    --------
    A deadbeat sigma loop (``Ksigma S B = -1``) overshoots with g = 3:

    >>> backcalc_radius([[-1.0]], [[1.0]])
    2.0
    >>> backcalc_radius([[-0.25]], [[1.0]])
    0.25
    """
    ks = np.asarray(Ksigma, dtype=np.float64)
    sb = np.asarray(SB, dtype=np.float64)
    ev = np.linalg.eigvals(np.eye(ks.shape[0]) + gain * (ks @ sb))
    return float(np.max(np.abs(ev)))


def check_backcalc(Ksigma: ArrayLike, SB: ArrayLike) -> None:
    """DesignError unless :func:`backcalc_radius` is below 1 (the ``"backcalc"`` mode
    would make the saturated sigma loop unstable).

    Examples
    --------
    >>> check_backcalc([[-1.0]], [[1.0]])
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: anti_windup='backcalc' needs the spectral radius of ...
    """
    rho = backcalc_radius(Ksigma, SB)
    if not rho < 1.0:
        raise DesignError(
            "anti_windup='backcalc' needs the spectral radius of I + g Ksigma S B "
            f"(g = {BACKCALC_GAIN:g}) below 1, got {rho:.4g}: the sigma loop is too fast for "
            "the tracking gain (slow it with later sigma coincidence points or use 'applied')"
        )


def constrain(
    limits: InputLimits, u: FloatArray, u_prev: FloatArray | None, dt: float
) -> tuple[FloatArray, BoolArray]:
    """The constrained input and the active channels (module docstring).

    Examples
    --------
    >>> lim = InputLimits.of(2, lower=-1.0, upper=1.0, rate=10.0)
    >>> u, active = constrain(lim, np.array([3.0, 0.5]), None, 0.01)
    >>> u.tolist(), active.tolist()
    ([1.0, 0.5], [True, False])
    >>> u, active = constrain(lim, np.array([-1.0, 0.5]), np.array([1.0, 0.5]), 0.01)
    >>> u.round(12).tolist(), active.tolist()  # at most 10 * 0.01 per step
    ([0.9, 0.5], [True, False])
    """
    lo, hi = limits.lower, limits.upper
    if limits.rate is not None and u_prev is not None:
        step = limits.rate * dt
        lo = np.minimum(np.maximum(lo, u_prev - step), hi)
        hi = np.maximum(np.minimum(hi, u_prev + step), lo)
    uc = np.minimum(np.maximum(u, lo), hi)
    return uc, uc != u


class _LimitedState(Protocol):
    """The fields of a state under input limits (a :class:`~rpfc.PFCState` or
    :class:`~rpfc.RPFCState`) that :func:`law_applied` reads."""

    u: FloatArray | None
    active: BoolArray | None


StateT = TypeVar("StateT")


def law_applied(design: LoopLaw[StateT], state: StateT, u_applied: ArrayLike) -> StateT:
    """The state after the step, told the input really applied downstream (a cascade's
    tilt limit or mixer): what the anti-windup and the rate bound then act on.

    For laws without input limits, or other laws, ``state`` is returned unchanged.

    Parameters
    ----------
    design : LoopLaw
        The loop's law; a PFC or RPFC design with ``input_limits`` acts on the state.
    state : state of ``design``
        The state its last step returned.
    u_applied : array_like, shape (m,)
        The input the plant really received, in the loop's input units.

    Returns
    -------
    state of ``design``
        The same type as ``state``.
    """
    limited = cast("_LimitedState", state)
    if getattr(design, "input_limits", None) is None or getattr(state, "u", None) is None:
        return state
    assert limited.u is not None
    ua = np.asarray(u_applied, dtype=np.float64)
    extra = ua != limited.u
    active = extra if limited.active is None else limited.active | extra
    changes: dict[str, Any] = {"u": ua.copy(), "active": active}
    mode = getattr(design, "anti_windup", "none")
    st: Any = state  # an RPFC state and design below (z and S B)
    rpfc: Any = design
    if mode == "applied":  # an RPFC state: correct z
        changes["z"] = st.z + rpfc.SB @ (ua - limited.u)
    elif mode == "backcalc":
        changes["z"] = st.z + BACKCALC_GAIN * (rpfc.SB @ (ua - limited.u))
    return cast("StateT", dataclasses.replace(st, **changes))
