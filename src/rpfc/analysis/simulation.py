"""Fly a PFC or RPFC controller in a linear closed loop: :func:`simulate_linear`.

Each sample ``k`` (``t = k dt``):

    x_meas = x(k) + noise(k)                      (seeded Gaussian, per state)
    u(k)   = the controller's law at (x_meas, yc(k))   (pfc_step / rpfc_step)
    u_plant = clip(u(k), input_bounds) + d(k)     (input-matched disturbance d)
    x(k+1) = Ap x(k) + Bp u_plant,   y(k) = C x(k) + d_y(k)

``input_bounds`` clip what the plant receives; the controller is not told (any
anti-windup is the controller's own setting).

The run stops, like a flight (docs/failures.md), at the first sample whose state is not
finite, or whose input's square would overflow the metrics (status ``non_finite``), or
whose output or state leaves ``|y_i|, |x_j| <= divergence_limit`` (status ``diverged``:
the state too, so that a mode the output does not show cannot grow unseen); the record
keeps the samples before it. Signals so large that the metrics of a run within the limit
would overflow (their squares summed over the run) are refused.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.analysis.loop import check_plant, design_of
from rpfc.analysis.result import LinearResult
from rpfc.analysis.signals import SignalLike, signal_values
from rpfc.control.rpfc import RPFCDesign
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel

__all__ = ["DIVERGENCE_FACTOR", "simulate_linear"]

FloatArray = NDArray[np.float64]

#: Default divergence limit: this many times the largest of 1 and the magnitudes of the
#: command, the disturbances and the initial state (output and state units).
DIVERGENCE_FACTOR = 1e6
_FLOAT_MAX = float(np.finfo(np.float64).max)


def _square_cap(T: float) -> float:
    """The largest magnitude whose square summed over ``T`` seconds stays finite (the
    integral metrics: ISE, the control effort)."""
    return float(np.sqrt(_FLOAT_MAX / max(T, 1.0)) / 4.0)


def _bounds(value: Any, m: int) -> tuple[FloatArray, FloatArray] | None:
    if value is None:
        return None
    try:
        b = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"input_bounds must be (low, high) numbers, got {value!r}") from exc
    if b.shape == (2,):
        b = np.repeat(b.reshape(2, 1), m, axis=1)
    if b.shape != (2, m) or np.any(np.isnan(b)):
        raise DesignError(
            f"input_bounds must be (low, high) or ([low] * m, [high] * m) with m = {m}, "
            f"got {value!r}"
        )
    if np.any(b[0] >= b[1]):
        raise DesignError(f"input_bounds: every low must be below its high, got {b.tolist()}")
    return b[0], b[1]


def _noise_std(value: Any, n: int) -> FloatArray:
    try:
        s = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"noise_std must be a number or {n} numbers, got {value!r}") from exc
    if s.size == 1:
        s = np.full(n, s[0])
    if s.shape != (n,) or not np.all(np.isfinite(s)) or np.any(s < 0):
        raise DesignError(f"noise_std must be one or {n} finite numbers >= 0, got {value!r}")
    return s


def simulate_linear(
    controller: object,
    duration: float,
    *,
    command: SignalLike = 1.0,
    plant: DiscreteModel | None = None,
    x0: ArrayLike | None = None,
    disturbance: SignalLike | None = None,
    output_disturbance: SignalLike | None = None,
    input_bounds: ArrayLike | None = None,
    noise_std: float | ArrayLike = 0.0,
    seed: int | None = None,
    divergence_limit: float | None = None,
) -> LinearResult:
    """Simulate a PFC/RPFC controller on a square linear plant.

    Parameters
    ----------
    controller : PFC, RPFC, PFCDesign or RPFCDesign
        The controller; its state is not touched (the simulation resets its own copy).
    duration : float
        Simulated time, s; the record holds ``round(duration / dt) + 1`` samples.
    command : SignalLike, optional
        Output command ``yc``, output units: a number or ``m`` numbers (a step at 0,
        default 1), :class:`~rpfc.analysis.Step`, :class:`~rpfc.analysis.Ramp`,
        :class:`~rpfc.analysis.Sine` or an array of shape (samples, m).
    plant : DiscreteModel, optional
        The plant flown; default the controller's model. A different plant (same n, m,
        dt) is a model mismatch.
    x0 : array_like, shape (n,), optional
        Initial state (default zero).
    disturbance : SignalLike, optional
        Input-matched disturbance, added to the input the plant receives (input units).
    output_disturbance : SignalLike, optional
        Added to the recorded output ``y`` (output units). The law feeds back the
        state, so it does not see it: it offsets ``y`` and the error metrics.
    input_bounds : array_like, optional
        ``(low, high)`` or ``([low_i], [high_i])``: the plant receives the controller's
        input clipped to these bounds (input units).
    noise_std : float or array_like, optional
        Standard deviation of Gaussian noise added to the measured state (state units).
    seed : int, optional
        Seed of the noise generator (:func:`numpy.random.default_rng`).
    divergence_limit : float, optional
        An output or a state beyond ``|y_i|, |x_j| > divergence_limit`` stops the run
        with status ``diverged`` (output and state units, > 0). Default
        ``DIVERGENCE_FACTOR`` times the largest of 1 and the magnitudes of ``command``,
        ``disturbance``, ``output_disturbance`` and ``x0``; ``inf``: no limit (the run
        stops only where the state or the input's square is no longer finite).

    Returns
    -------
    LinearResult

    Raises
    ------
    DesignError
        A parameter of the wrong type, shape or value, naming it.

    Examples
    --------
    >>> from rpfc import DiscreteModel, PFC
    >>> c = PFC(DiscreteModel([[0.5]], [[1.0]], [[1.0]], 0.1), [1], 0.1)
    >>> res = simulate_linear(c, 1.0)
    >>> res.status, res.column("y[0]")[:3].round(4).tolist()
    ('ok', [0.0, 0.6321, 0.8647])

    On a plant with the opposite input sign and 10 times the gain, the loop runs away:

    >>> bad = DiscreteModel([[0.5]], [[-10.0]], [[1.0]], 0.1)
    >>> res = simulate_linear(c, 60.0, plant=bad)
    >>> res.status, res.message
    ('diverged', '|y[0]| exceeded 1e+06 at t = ... s')
    """
    design = design_of(controller)
    p = check_plant(design, plant)
    n, m, dt = p.n, p.m, p.dt
    try:
        T = float(duration)
    except (TypeError, ValueError) as exc:
        raise DesignError(
            f"duration must be a positive number of seconds, got {duration!r}"
        ) from exc
    if not np.isfinite(T) or T <= 0.0 or isinstance(duration, bool):
        raise DesignError(f"duration must be a positive number of seconds, got {duration!r}")
    q = T / dt
    if not np.isfinite(q) or q >= 10_000_000:  # an inf ratio would not round to an int
        raise DesignError(f"duration / dt gives {q:.6g} samples; at most 10 000 000")
    K = round(q) + 1
    from rpfc.budget import check_linear

    check_linear(K, n, m)  # the record below, before it is allocated
    t = np.arange(K, dtype=np.float64) * dt
    yc = signal_values(command, t, m, "command")
    d = np.zeros((K, m)) if disturbance is None else signal_values(disturbance, t, m, "disturbance")
    dy = (
        np.zeros((K, m))
        if output_disturbance is None
        else signal_values(output_disturbance, t, m, "output_disturbance")
    )
    bounds = _bounds(input_bounds, m)
    std = _noise_std(noise_std, n)
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal((K, n)) * std if np.any(std > 0) else np.zeros((K, n))
    x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=np.float64).reshape(-1)
    if x.shape != (n,) or not np.all(np.isfinite(x)):
        raise DesignError(f"x0 must be {n} finite numbers, got {x0!r}")
    cap = _square_cap(T)
    if divergence_limit is None:
        sizes = {
            name: float(np.max(np.abs(a), initial=0.0))
            for name, a in (("command", yc), ("disturbance", d), ("output_disturbance", dy),
                            ("x0", x))
        }  # fmt: skip
        largest = max(sizes, key=lambda name: sizes[name])
        if not sizes[largest] * DIVERGENCE_FACTOR <= cap:  # the metrics would overflow
            raise DesignError(
                f"{largest} reaches {sizes[largest]:.3g}: at most "
                f"{cap / DIVERGENCE_FACTOR:.3g} in magnitude for a {T:g} s run (its "
                "divergence limit and the integral metrics, sums of squares, must stay finite)"
            )
        limit = DIVERGENCE_FACTOR * max(1.0, *sizes.values())
    else:
        try:
            limit = float(divergence_limit)
        except (TypeError, ValueError) as exc:
            raise DesignError(
                f"divergence_limit must be a number > 0 (output units), got {divergence_limit!r}"
            ) from exc
        if isinstance(divergence_limit, bool) or not (0.0 < limit <= cap or limit == np.inf):
            raise DesignError(
                f"divergence_limit must be a number > 0 and at most {cap:.3g} for a {T:g} s "
                f"run (output and state units; the integral metrics sum its square), or inf "
                f"(no limit), got {divergence_limit!r}"
            )
    sliding = isinstance(design, RPFCDesign)
    X, U_law, U = np.zeros((K, n)), np.zeros((K, m)), np.zeros((K, m))
    U0, U1, SIG = np.zeros((K, m)), np.zeros((K, m)), np.zeros((K, m))
    state: Any = design.initial_state(x)
    Ap, Bp = p.A, p.B
    status, last, message = "ok", K, ""
    C = p.C
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(K):
            if not np.all(np.isfinite(x)):
                status, last = "non_finite", k
                message = f"the state became non-finite at t = {k * dt:g} s"
                break
            y_k = np.abs(C @ x + dy[k])
            if np.any(y_k > limit):
                i = int(np.argmax(y_k))
                status, last = "diverged", k
                message = f"|y[{i}]| exceeded {limit:g} at t = {k * dt:g} s"
                break
            if np.any(np.abs(x) > limit):  # a mode the output does not show
                j = int(np.argmax(np.abs(x)))
                status, last = "diverged", k
                message = (
                    f"|x[{j}]| exceeded {limit:g} at t = {k * dt:g} s (the outputs stayed "
                    "within it: a mode they do not show)"
                )
                break
            u, state = design.step(state, x + noise[k], yc[k], check=False)
            if not np.all(np.abs(u) <= cap):
                status, last = "non_finite", k
                message = f"the input reached {np.max(np.abs(u)):.3g} at t = {k * dt:g} s: " + (
                    f"beyond {cap:.3g}, its square over the run overflows the metrics"
                )
                break
            X[k] = x
            U_law[k] = u
            ua = np.clip(u, bounds[0], bounds[1]) if bounds is not None else u
            U[k] = ua
            if sliding:
                U0[k], U1[k], SIG[k] = state.u0, state.u1, state.sigma
            x = Ap @ x + Bp @ (ua + d[k])
    cols: dict[str, FloatArray] = {"t": t}
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging loop
        Y = X @ p.C.T + dy
    groups = [("yc", yc), ("y", Y), ("u", U), ("u_law", U_law), ("disturbance", d)]
    if sliding:
        groups += [("u0", U0), ("u1", U1), ("sigma", SIG)]
    for name, arr in groups:
        for i in range(m):
            cols[f"{name}[{i}]"] = arr[:, i]
    for i in range(n):
        cols[f"x[{i}]"] = X[:, i]
    cols = {k: v[:last].copy() for k, v in cols.items()}
    active = np.any(d != 0.0, axis=1) | np.any(dy != 0.0, axis=1)
    ref: FloatArray | None = None
    if np.any(active[:last]):  # the setpoint response: the same run without disturbances
        base = simulate_linear(
            controller, duration, command=yc, plant=plant, x0=x0,
            input_bounds=input_bounds, noise_std=noise_std, seed=seed,
            divergence_limit=limit,
        )  # fmt: skip
        ref = np.full((last, m), np.nan)
        k = min(last, base.t.size)
        ref[:k] = base.group("y")[:k]
    return LinearResult(
        kind="rpfc" if sliding else "pfc",
        dt=dt,
        m=m,
        columns=cols,
        status=status,
        message=message,
        setpoint_output=ref,
        disturbance_active=None if ref is None else active[:last],
    )
