"""Setpoint and disturbance metrics of one channel of a linear simulation.

**Setpoint (step) metrics** are those of ``control.step_info`` applied to the response to
the last change of the command, on the samples (no interpolation). With ``k0`` the sample
of that change, ``y0 = y(k0)``, the response ``s(t) = y(k0 + t) - y0`` and its *final
value* ``s_f = s`` at the last sample (the output's own final value, not the command):

* rise time: first time ``sign(s_f) (s - 0.9 s_f) >= 0`` minus first time
  ``sign(s_f) (s - 0.1 s_f) >= 0``;
* settling time (2 %): time, from the step, of the first sample after the last one with
  ``|s / s_f - 1| >= 0.02``;
* overshoot: ``100 (max(sign(s_f) s) - |s_f|) / |s_f|`` when positive, else 0 (%);
* undershoot: ``-100 min(sign(s_f) s) / |s_f|`` when the response first moves the wrong
  way (a non-minimum-phase plant), else 0 (%);
* peak ``max |s|`` and peak time (from the step); final value ``s_f + y0``.

When the run has a disturbance, these are measured on a run without it (the *setpoint
response*, :func:`~rpfc.analysis.simulate_linear`), so that a load step does not count as
overshoot. The **disturbance response** is the run minus that setpoint response,
``dy = y - y_setpoint``, from the first sample ``kd`` where a disturbance is non-zero:

* peak deviation: the ``dy`` of largest magnitude (signed, output units) and its time
  from ``kd``;
* recovery time: time from ``kd`` of the first sample after the last one with
  ``|dy - dy_f| > 0.02 |peak|`` (``dy_f`` its final value; the band is 2 % of the peak
  deviation around where the output ends);
* offset ``dy_f`` (what the disturbance leaves; 0 for RPFC on a matched constant load);
* ``IAE = sum |dy| dt`` from ``kd``.

The costs run over the whole simulation (``e = yc - y``): ``ISE = sum e^2 dt``,
``IAE = sum |e| dt``, control effort ``sum u^2 dt``, peak input ``max |u|`` and the total
variation ``sum |u(k+1) - u(k)|`` of the input.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "RECOVERY_BAND",
    "RISE_LIMITS",
    "SETTLING_BAND",
    "DisturbanceMetrics",
    "StepMetrics",
    "disturbance_metrics",
    "step_metrics",
]

FloatArray = NDArray[np.float64]

#: Settling band, a fraction of the final value of the step response (control.step_info).
SETTLING_BAND = 0.02
#: Rise-time limits, fractions of the final value (control.step_info).
RISE_LIMITS = (0.1, 0.9)
#: Recovery band, a fraction of the peak deviation of the disturbance response.
RECOVERY_BAND = 0.02


def _finite(v: Any) -> Any:
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v


@dataclass(frozen=True)
class StepMetrics:
    """Setpoint metrics and costs of output channel ``i`` and input channel ``i``.

    Attributes
    ----------
    rise_time : float or None
        10-90 % rise time, s (None: no step in the command, or not reached).
    settling_time : float or None
        2 % settling time after the step, s (None: no step, or not settled).
    overshoot : float or None
        Percent of the final value of the step response (None: no step).
    undershoot : float or None
        Percent of it the response first moves the wrong way (None: no step).
    peak : float or None
        ``max |y - y0|`` after the step, output units.
    peak_time : float or None
        Its time from the step, s.
    final_value : float or None
        The output at the last sample of the setpoint response, output units.
    steady_state_error : float
        ``yc - y`` at the last sample of the run, output units.
    ise : float
        Integral of the squared error over the run, unit^2 s.
    iae : float
        Integral of the absolute error over the run, unit s.
    control_effort : float
        ``sum u^2 dt``, input-unit^2 s.
    total_variation : float
        ``sum |u(k+1) - u(k)|``, input units.
    peak_input : float
        ``max |u|`` over the run, input units.
    """

    rise_time: float | None
    settling_time: float | None
    overshoot: float | None
    steady_state_error: float
    ise: float
    iae: float
    control_effort: float
    total_variation: float
    undershoot: float | None = None
    peak: float | None = None
    peak_time: float | None = None
    final_value: float | None = None
    peak_input: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (None for a metric that does not apply or overflowed).

        Returns
        -------
        dict
            Each attribute by name, in the units listed above; a non-finite value
            (a diverging loop) becomes None.
        """
        return {k: _finite(v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class DisturbanceMetrics:
    """Disturbance rejection of output channel ``i`` (module docstring).

    Attributes
    ----------
    onset : float
        Time of the first non-zero disturbance, s.
    peak_deviation : float
        Signed largest ``y - y_setpoint`` after it, output units.
    peak_time : float
        Its time from the onset, s.
    recovery_time : float or None
        Time from the onset to stay within 2 % of the peak deviation around the final
        deviation, s (None: not recovered within the run).
    offset : float
        Final deviation, output units.
    iae : float
        ``sum |y - y_setpoint| dt`` from the onset, unit s.
    """

    onset: float
    peak_deviation: float
    peak_time: float
    recovery_time: float | None
    offset: float
    iae: float

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary."""
        return {k: _finite(v) for k, v in asdict(self).items()}


def _first(mask: NDArray[np.bool_]) -> int | None:
    idx = np.flatnonzero(mask)
    return int(idx[0]) if idx.size else None


def step_metrics(
    t: FloatArray,
    y: FloatArray,
    yc: FloatArray,
    u: FloatArray,
    setpoint_y: FloatArray | None = None,
) -> StepMetrics:
    """Setpoint metrics and costs of one channel of a run (module docstring).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times, s (evenly spaced; ``dt = t[1] - t[0]``).
    y : ndarray, shape (N,)
        The output, output units.
    yc : ndarray, shape (N,)
        The command, output units; the step measured is its last change.
    u : ndarray, shape (N,)
        The controller input of the same channel, input units.
    setpoint_y : ndarray, shape (N,), or None, optional
        The output of the same run without disturbances, on which the step metrics are
        measured; None: ``y``.

    Returns
    -------
    StepMetrics
        Rise and settling times (s), overshoot and undershoot (%), peak, final value and
        steady-state error (output units), and the costs over the whole run.

    Examples
    --------
    ``y(k) = 1 - 0.5^k`` after a unit step:

    >>> k = np.arange(12.0)
    >>> s = step_metrics(k, 1 - 0.5**k, np.ones(12), 0.5**k)
    >>> s.rise_time, s.settling_time, s.overshoot, s.undershoot
    (3.0, 6.0, 0.0, 0.0)
    """
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    e = yc - y
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging loop gives inf
        ise = float(np.sum(e**2) * dt)
        iae = float(np.sum(np.abs(e)) * dt)
        effort = float(np.sum(u**2) * dt)
        tv = float(np.sum(np.abs(np.diff(u))))
        peak_u = float(np.max(np.abs(u), initial=0.0))
    ys = y if setpoint_y is None else setpoint_y
    r = float(yc[-1])
    changed = np.flatnonzero(yc != r)
    k0 = int(changed[-1]) + 1 if changed.size else 0
    rise = settle = over = under = peak = peak_t = final = None
    if k0 < t.size - 1 and (changed.size or r != 0.0):
        y0 = float(ys[k0]) if changed.size else float(ys[0])
        s = ys[k0:] - y0
        ts = t[k0:] - t[k0]
        inf = float(s[-1])
        if np.isfinite(inf) and inf != 0.0:
            sg = float(np.sign(inf))
            lo = _first(sg * (s - RISE_LIMITS[0] * inf) >= 0)
            hi = _first(sg * (s - RISE_LIMITS[1] * inf) >= 0)
            if lo is not None and hi is not None:
                rise = float(ts[hi] - ts[lo])
            outside = np.flatnonzero(np.abs(s / inf - 1.0) >= SETTLING_BAND)
            settled = 0 if outside.size == 0 else int(outside[-1]) + 1
            if settled < ts.size:
                settle = float(ts[settled])
            d_os = float(np.max(sg * s)) - abs(inf)
            over = float(abs(100.0 * d_os / inf)) if d_os > 0 else 0.0
            y_us = float(s[int(np.argmin(sg * s))])
            under = float(-100.0 * y_us / inf) if sg * y_us < 0 else 0.0
            kp = int(np.argmax(np.abs(s)))
            peak, peak_t = float(abs(s[kp])), float(ts[kp])
            final = inf + y0
    return StepMetrics(
        rise_time=rise,
        settling_time=settle,
        overshoot=over,
        undershoot=under,
        peak=peak,
        peak_time=peak_t,
        final_value=final,
        steady_state_error=float(e[-1]),
        ise=ise,
        iae=iae,
        control_effort=effort,
        total_variation=tv,
        peak_input=peak_u,
    )


def disturbance_metrics(
    t: FloatArray, y: FloatArray, setpoint_y: FloatArray, active: NDArray[np.bool_]
) -> DisturbanceMetrics | None:
    """Disturbance rejection from ``dy = y - setpoint_y``; ``active`` marks the samples
    where a disturbance is non-zero (None if there are none).

    Examples
    --------
    A deviation ``0.5^k`` from sample 2 on:

    >>> t = np.arange(10.0)
    >>> dy = np.where(t >= 2, 0.5 ** (t - 2), 0.0)
    >>> d = disturbance_metrics(t, dy, np.zeros(10), t >= 2)
    >>> d.peak_deviation, d.recovery_time, d.offset
    (1.0, 6.0, 0.0078125)
    """
    kd = _first(active)
    if kd is None:
        return None
    with np.errstate(over="ignore", invalid="ignore"):
        dy = (y - setpoint_y)[kd:]
    ts = t[kd:] - t[kd]
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    kp = int(np.argmax(np.abs(dy)))
    peak = float(dy[kp])
    off = float(dy[-1])
    outside = np.flatnonzero(np.abs(dy - off) > RECOVERY_BAND * abs(peak))
    if outside.size == 0:
        rec: float | None = 0.0
    elif int(outside[-1]) + 1 < ts.size:
        rec = float(ts[int(outside[-1]) + 1])
    else:
        rec = None
    with np.errstate(over="ignore", invalid="ignore"):
        iae = float(np.sum(np.abs(dy)) * dt)
    return DisturbanceMetrics(
        onset=float(t[kd]),
        peak_deviation=peak,
        peak_time=float(ts[kp]),
        recovery_time=rec,
        offset=off,
        iae=iae,
    )
