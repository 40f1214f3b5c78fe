"""The special-function calls of one paper-flight sample alone, flown for a block of
flights: a lower bound of any kernel that keeps the IEEE library functions.

One RK4 sample of a paper flight calls, per flight: sin and cos of Phi, Theta and Psi in
each of the four derivatives (12 ``sincos``; LLVM fuses each pair; the loops' states read
the first stage's), tan of Theta for the loops' states, sin and cos of ``w t`` for the
command (once per block in the lockstep kernel when its flights share the command; counted
here per flight), ``sqrt``, ``asin`` and ``atan`` for the attitude command, four ``sqrt``
in the mixer and one in the position check. These are glibc calls (numba does not
vectorise them), so a kernel that does all its arithmetic for free still spends this time
per flight-step.
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np


@numba.njit(nogil=True, error_model="numpy")
def _calls(angles: np.ndarray, steps: int, out: np.ndarray) -> None:
    N = angles.shape[0]
    for k in range(steps):
        for f in range(N):  # angles drift a little per step and stage, as in a flight
            a = angles[f, 0] + 1e-6 * k
            b = angles[f, 1] - 1e-6 * k
            c = angles[f, 2] + 1e-6 * k
            s = 0.0
            for stage in range(4):  # the four RK4 derivatives
                h = 1e-7 * stage
                s += math.cos(a + h) + math.sin(a + h)
                s += math.cos(b + h) + math.sin(b + h)
                s += math.cos(c + h) + math.sin(c + h)
            s += math.tan(b)  # the loops' states (their sin and cos: the plant's)
            wt = 1e-3 * k
            s += math.sin(wt) + math.cos(wt)  # the command
            q = math.sqrt(96.0 + a * a)  # the attitude command
            s += math.asin(0.1 * a / q) + math.atan(b / -9.8)
            for i in range(4):  # the mixer
                s += math.sqrt(245_000.0 + 1_000.0 * a * i)
            s += math.sqrt(a * a + b * b + c * c)  # the position check
            out[f] += s


def special_functions_ns(flights: int = 256, steps: int = 10_001, repeats: int = 5) -> float:
    """Median CPU ns per flight-step of the calls alone (one thread)."""
    rng = np.random.default_rng(1)
    angles = rng.uniform(-0.2, 0.2, (flights, 3))
    out = np.zeros(flights)
    _calls(angles, 10, out)  # compile
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        _calls(angles, steps, out)
        times.append(time.process_time() - t0)
    return float(np.median(times)) / (flights * steps) * 1e9
