"""Step-response and cost metrics of one channel of a linear simulation.

The step metrics follow python-control's ``step_info`` conventions, on the samples (no
interpolation): with ``y0`` the output at the last change of the command, ``r`` its final
value and ``A = r - y0`` the step,

* rise time: first time ``(y - y0) / A >= 0.9`` minus first time it is ``>= 0.1``;
* settling time (2 %): time, from the step, of the first sample after the last one with
  ``|y - r| > 0.02 |A|``;
* overshoot: ``max(0, max (y - y0) / A - 1)``, in percent.

The costs run over the whole simulation (``e = yc - y``): ``ISE = sum e^2 dt``,
``IAE = sum |e| dt``, control effort ``sum u^2 dt`` and the total variation
``sum |u(k+1) - u(k)|`` of the input.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["SETTLING_BAND", "StepMetrics", "step_metrics"]

FloatArray = NDArray[np.float64]

#: Settling band, a fraction of the step.
SETTLING_BAND = 0.02


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of output channel ``i`` and input channel ``i``.

    Attributes
    ----------
    rise_time : float or None
        10-90 % rise time, s (None: no step in the command, or not reached).
    settling_time : float or None
        2 % settling time after the step, s (None: no step, or not settled).
    overshoot : float or None
        Percent of the step (None: no step).
    steady_state_error : float
        ``yc - y`` at the last sample, in output units.
    ise : float
        Integral of the squared error, unit^2 s.
    iae : float
        Integral of the absolute error, unit s.
    control_effort : float
        ``sum u^2 dt``, input-unit^2 s.
    total_variation : float
        ``sum |u(k+1) - u(k)|``, input units.
    """

    rise_time: float | None
    settling_time: float | None
    overshoot: float | None
    steady_state_error: float
    ise: float
    iae: float
    control_effort: float
    total_variation: float

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (None for a metric that does not apply or overflowed)."""
        return {k: (v if v is None or np.isfinite(v) else None) for k, v in asdict(self).items()}


def _first(mask: NDArray[np.bool_]) -> int | None:
    idx = np.flatnonzero(mask)
    return int(idx[0]) if idx.size else None


def step_metrics(t: FloatArray, y: FloatArray, yc: FloatArray, u: FloatArray) -> StepMetrics:
    """Metrics of one channel: sample times ``t`` (s), output ``y``, command ``yc``, input ``u``.

    Examples
    --------
    ``y(k) = 1 - 0.5^k`` after a unit step:

    >>> k = np.arange(12.0)
    >>> s = step_metrics(k, 1 - 0.5**k, np.ones(12), 0.5**k)
    >>> s.rise_time, s.settling_time, s.overshoot
    (3.0, 6.0, 0.0)
    """
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    e = yc - y
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging loop gives inf
        ise = float(np.sum(e**2) * dt)
        iae = float(np.sum(np.abs(e)) * dt)
        effort = float(np.sum(u**2) * dt)
        tv = float(np.sum(np.abs(np.diff(u))))
    r = float(yc[-1])
    changed = np.flatnonzero(yc != r)
    k0 = int(changed[-1]) + 1 if changed.size else 0
    rise = settle = over = None
    if k0 < t.size - 1:
        y0 = float(y[k0]) if changed.size else float(y[0])
        amp = r - y0
        if amp != 0.0:
            frac = (y[k0:] - y0) / amp
            lo, hi = _first(frac >= 0.1), _first(frac >= 0.9)
            if lo is not None and hi is not None:
                rise = float(t[k0 + hi] - t[k0 + lo])
            outside = np.flatnonzero(np.abs(y[k0:] - r) > SETTLING_BAND * abs(amp))
            if outside.size == 0:
                settle = 0.0
            elif k0 + int(outside[-1]) + 1 < t.size:
                settle = float(t[k0 + int(outside[-1]) + 1] - t[k0])
            over = float(max(0.0, float(np.max(frac)) - 1.0) * 100.0)
    return StepMetrics(
        rise_time=rise,
        settling_time=settle,
        overshoot=over,
        steady_state_error=float(e[-1]),
        ise=ise,
        iae=iae,
        control_effort=effort,
        total_variation=tv,
    )
