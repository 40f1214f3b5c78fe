"""The compiled flight engine (numba): a whole flight in one kernel, no Python per step.

It runs the same functions as the readable Python engine, compiled: the dynamics
(:func:`~rpfc.quadrotor.dynamics.quadrotor_derivative_into`), the attitude-command
generator and the mixer (:mod:`rpfc.quadrotor.cascade`) and the PFC/RPFC law in gain
form (:func:`~rpfc.control.kernel.gain_law_into`, proven equal to eqs. 21/48 by the
tests). The integrators are the same RK4 / Euler formulas with preallocated stages.

Compilation is cached on disk (``cache=True``; every jitted function here is a
module-level function, never a closure, so cache entries cannot be confused).
"""

from __future__ import annotations

import math
import os
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.control.kernel import gain_law_into, gain_law_reset, gain_pack
from rpfc.quadrotor.cascade import attitude_command_into, mixer_into
from rpfc.quadrotor.dynamics import INPUT_SIZE, STATE_SIZE, hover_state, quadrotor_derivative_into

__all__ = ["STATUS_CODES", "available", "fly_compiled", "unsupported_reason"]

FloatArray = NDArray[np.float64]

try:  # numba is a core dependency, but keep the package importable without it
    import numba
except ImportError:  # pragma: no cover - depends on the environment
    _HAVE_NUMBA = False
else:
    _HAVE_NUMBA = True

#: Kernel status codes -> FlightStatus values.
STATUS_CODES = ("ok", "non_finite", "attitude_singular", "position_diverged", "tilt_exceeded")
INTEGRATOR_CODES = {"rk4": 0, "euler": 1}
#: Columns of one recorded sample (see :func:`_fly_py`).
RECORD_WIDTH = 47


def available() -> bool:
    """True if numba can be imported (the compiled engine can run)."""
    return _HAVE_NUMBA and os.environ.get("RPFC_DISABLE_NUMBA", "") != "1"


def unsupported_reason(scenario: Any) -> str | None:
    """Why the compiled engine cannot fly ``scenario``, or None if it can."""
    if not available():
        return "numba is not installed (pip install numba) or RPFC_DISABLE_NUMBA=1"
    if scenario.simulation.integrator not in INTEGRATOR_CODES:
        return f"integrator {scenario.simulation.integrator!r} has no compiled version"
    c = scenario.controller
    for loop in ("translational", "rotational"):
        kind = getattr(c, loop).kind or c.kind
        if kind not in ("pfc", "rpfc"):
            return f"controller kind {kind!r} ({loop} loop) has no compiled version"
    return None


def _jit(f: Any, inline: bool = False) -> Any:
    # Small helpers are inlined at the numba IR level: a call with many array arguments
    # otherwise costs ~200 ns in reference counting, more than the arithmetic.
    if not _HAVE_NUMBA:
        return f
    return numba.njit(cache=True, nogil=True, error_model="numpy",
                      inline="always" if inline else "never")(f)


_deriv = _jit(quadrotor_derivative_into, inline=True)
_attitude = _jit(attitude_command_into, inline=True)
_mixer = _jit(mixer_into, inline=True)
_law = _jit(gain_law_into, inline=True)
_law_reset = _jit(gain_law_reset, inline=True)


def _step_py(x: FloatArray, w: FloatArray, p: FloatArray, dt: float, integrator: int,
             k1: FloatArray, k2: FloatArray, k3: FloatArray, k4: FloatArray,
             tmp: FloatArray) -> None:
    """Advance ``x`` in place by one RK4 (0) or Euler (1) step, inputs held."""
    n = x.shape[0]
    if integrator == 1:
        _deriv(x, w, p, k1)
        for i in range(n):
            x[i] = x[i] + dt * k1[i]
        return
    _deriv(x, w, p, k1)
    for i in range(n):
        tmp[i] = x[i] + 0.5 * dt * k1[i]
    _deriv(tmp, w, p, k2)
    for i in range(n):
        tmp[i] = x[i] + 0.5 * dt * k2[i]
    _deriv(tmp, w, p, k3)
    for i in range(n):
        tmp[i] = x[i] + dt * k3[i]
    _deriv(tmp, w, p, k4)
    for i in range(n):
        x[i] = x[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


_step = _jit(_step_py, inline=True)


def _controller_states(x: FloatArray, xt: FloatArray, xr: FloatArray) -> float:
    """x_t = [zeta; zeta_dot], x_r = [eta; R_r(eta) Om] (as cascade.split_state).

    Returns cos(Phi) cos(Theta), the cosine of the tilt (for the max-tilt metric).
    """
    for i in range(6):
        xt[i] = x[i]
    phi, th = x[6], x[7]
    cph, sph = math.cos(phi), math.sin(phi)
    cth, tth = math.cos(th), math.tan(th)
    p, q, r = x[9], x[10], x[11]
    xr[0] = x[6]
    xr[1] = x[7]
    xr[2] = x[8]
    xr[3] = p + sph * tth * q + cph * tth * r
    xr[4] = cph * q - sph * r
    xr[5] = (sph * q + cph * r) / cth
    return cph * cth


_split = _jit(_controller_states, inline=True)


def _check_code(x: FloatArray, opts: FloatArray, tilt_count: int) -> int:
    """Status code after a step (same order of checks as the Python engine)."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return 1
    if abs(x[7]) >= opts[6]:
        return 2
    if tilt_count >= opts[4]:
        return 4
    if math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) > opts[5]:
        return 3
    return 0


_check = _jit(_check_code, inline=True)


def _fly_py(x0: FloatArray, zc: FloatArray, D: FloatArray, p_plant: FloatArray,
            p_ctrl: FloatArray, dt: float, integrator: int, LT: Any, LR: Any,
            opts: FloatArray, noise: FloatArray, has_noise: bool, record: bool,
            REC: FloatArray, metrics: FloatArray, sat: FloatArray
            ) -> tuple[int, int, int, int]:
    """One flight. Returns (status code, status step, clipped samples, samples recorded).

    ``opts`` = [omega_min, omega_max, delay steps, tilt (rad), tilt steps, position (m),
    attitude singular (rad)]; ``noise`` (K, 16) is added to the state fed to the
    controllers when ``has_noise``. ``metrics`` (12) receives ISE x..psi (6), sum of
    O_i^2 (4), max tilt (rad), max rotor speed (rad/s); ``sat`` (4) the saturated samples
    per rotor. With ``record`` True each sample is written as one row of ``REC``
    (K, 47): state (16), eta_c (3), omega_c (4), f_u (3), M_c (3), translational u0, u1,
    sigma (9), rotational u0, u1, sigma (9); otherwise only the metrics are produced.
    """
    K = zc.shape[0]
    x = x0.copy()
    xm = x0.copy()
    xt = np.empty(6)
    xr = np.empty(6)
    w = np.zeros(D.shape[1] + 4)
    k1 = np.empty(x.shape[0])
    k2 = np.empty(x.shape[0])
    k3 = np.empty(x.shape[0])
    k4 = np.empty(x.shape[0])
    tmp = np.empty(x.shape[0])
    st = np.zeros(3)  # sigma of each loop
    sr = np.zeros(3)
    xpt = np.empty(3)  # S x(k-1) of each loop
    xpr = np.empty(3)
    rt = np.empty(3)  # q(k-1) = z(k) - z(k-1) of each loop
    rr = np.empty(3)
    ct = np.empty(3)  # Kahan compensation of each loop's sigma sum
    cr = np.empty(3)
    ut = np.empty(3)
    u0t = np.empty(3)
    u1t = np.empty(3)
    ur = np.empty(3)
    u0r = np.empty(3)
    u1r = np.empty(3)
    eta_c = np.empty(3)
    oc = np.empty(4)
    yc = np.empty(3)
    omin, omax = opts[0], opts[1]
    delay = int(opts[2])
    queue = np.empty((delay + 1, 4))  # ring buffer of commands in flight
    for j in range(delay + 1):
        for i in range(4):
            queue[j, i] = x0[12 + i]
    for i in range(metrics.shape[0]):
        metrics[i] = 0.0
    for i in range(4):
        sat[i] = 0.0
    if has_noise:
        for i in range(x.shape[0]):
            xm[i] = x[i] + noise[0, i]
    ctilt = _split(xm, xt, xr)
    min_ctilt = 1.0
    # z(0) = S x(0) (eq. 26), i.e. sigma(0) = 0
    _law_reset(LT[3], xt, st, xpt, rt, ct)
    _law_reset(LR[3], xr, sr, xpr, rr, cr)
    status = 0
    status_step = -1
    clipped = 0
    tilt_count = 0
    n = K
    for k in range(K):
        if k > 0:
            if has_noise:
                for i in range(x.shape[0]):
                    xm[i] = x[i] + noise[k, i]
                ctilt = _split(xm, xt, xr)
            else:
                ctilt = _split(x, xt, xr)
        if has_noise:
            ctilt = math.cos(x[6]) * math.cos(x[7])  # the metric uses the true state
        for i in range(3):
            yc[i] = zc[k, i]
        _law(LT[0], LT[1], LT[2], LT[3], LT[4], LT[5], LT[6], st, xpt, rt, ct, xt, yc, u0t, u1t,
             ut)
        Fz = _attitude(ut, p_ctrl, eta_c)
        _law(LR[0], LR[1], LR[2], LR[3], LR[4], LR[5], LR[6], sr, xpr, rr, cr, xr, eta_c, u0r,
             u1r, ur)
        if _mixer(Fz, ur, p_ctrl, oc):
            clipped += 1
        # metrics of sample k
        for i in range(3):
            e = zc[k, i] - x[i]
            metrics[i] += e * e
            e = eta_c[i] - x[6 + i]
            metrics[3 + i] += e * e
        for i in range(4):
            o = x[12 + i]
            metrics[6 + i] += o * o
            if abs(o) > metrics[11]:
                metrics[11] = abs(o)
        if ctilt < min_ctilt:
            min_ctilt = ctilt
        if record:
            for i in range(16):
                REC[k, i] = x[i]
            for i in range(3):
                REC[k, 16 + i] = eta_c[i]
                REC[k, 23 + i] = ut[i]
                REC[k, 26 + i] = ur[i]
                REC[k, 29 + i] = u0t[i]
                REC[k, 32 + i] = u1t[i]
                REC[k, 35 + i] = st[i]
                REC[k, 38 + i] = u0r[i]
                REC[k, 41 + i] = u1r[i]
                REC[k, 44 + i] = sr[i]
            for i in range(4):
                REC[k, 19 + i] = oc[i]
        # actuator delay and saturation in the plant
        slot = k % (delay + 1)
        for i in range(4):
            queue[slot, i] = oc[i]
        old = (k + 1) % (delay + 1) if delay > 0 else slot
        for i in range(4):
            a = queue[old, i]
            if a < omin:
                a = omin
                sat[i] += 1.0
            elif a > omax:
                a = omax
                sat[i] += 1.0
            w[i] = a
        if k == K - 1:
            break
        for i in range(D.shape[1]):
            w[4 + i] = D[k, i]
        _step(x, w, p_plant, dt, integrator, k1, k2, k3, k4, tmp)
        if abs(x[6]) > opts[3] or abs(x[7]) > opts[3]:
            tilt_count += 1
        else:
            tilt_count = 0
        code = _check(x, opts, tilt_count)
        if code != 0:
            status = code
            status_step = k + 1
            n = k + 1
            break
    metrics[10] = math.acos(min(1.0, max(-1.0, min_ctilt)))
    return status, status_step, clipped, n


_fly = _jit(_fly_py)


def _fly_rk4_py(x0: FloatArray, zc: FloatArray, D: FloatArray, p_plant: FloatArray,
                p_ctrl: FloatArray, dt: float, LT: Any, LR: Any, opts: FloatArray,
                noise: FloatArray, has_noise: bool, record: bool, REC: FloatArray,
                metrics: FloatArray, sat: FloatArray) -> tuple[int, int, int, int]:
    """:func:`_fly_py` with the integrator fixed to RK4: a constant integrator lets LLVM
    specialise the inner step (measured about 15 % faster than a runtime choice)."""
    return _fly(x0, zc, D, p_plant, p_ctrl, dt, 0, LT, LR, opts, noise, has_noise, record,
                REC, metrics, sat)


def _fly_euler_py(x0: FloatArray, zc: FloatArray, D: FloatArray, p_plant: FloatArray,
                  p_ctrl: FloatArray, dt: float, LT: Any, LR: Any, opts: FloatArray,
                  noise: FloatArray, has_noise: bool, record: bool, REC: FloatArray,
                  metrics: FloatArray, sat: FloatArray) -> tuple[int, int, int, int]:
    """:func:`_fly_py` with the integrator fixed to explicit Euler."""
    return _fly(x0, zc, D, p_plant, p_ctrl, dt, 1, LT, LR, opts, noise, has_noise, record,
                REC, metrics, sat)


_fly_by_integrator = {0: _jit(_fly_rk4_py), 1: _jit(_fly_euler_py)}


def fly_compiled(scenario: Any, limits: Any, record: bool = True) -> dict[str, Any]:
    """Run the compiled kernel for a validated scenario.

    Returns a dict with the recorded arrays (trimmed), ``metrics``, ``status``,
    ``status_step``, ``clipped``, ``sat`` and ``elapsed``.
    """
    from rpfc.sim.runner import measurement_noise, plant_options, signals_of

    t, zc, D = signals_of(scenario)
    K = t.size
    design = scenario.flight_controller()
    LT, LR = gain_pack(design.translational), gain_pack(design.rotational)
    p_plant = scenario.plant_vehicle.as_vector()
    p_ctrl = scenario.vehicle.as_vector()
    x0 = hover_state(scenario.plant_vehicle)
    opts = plant_options(scenario, limits)
    noise = measurement_noise(scenario)
    has_noise = noise is not None
    REC = np.empty((K if record else 1, RECORD_WIDTH))
    metrics = np.zeros(12)
    sat = np.zeros(4)
    assert D.shape[1] + 4 == INPUT_SIZE
    kernel = _fly_by_integrator[INTEGRATOR_CODES[scenario.simulation.integrator]]
    start = time.perf_counter()
    status, step, clipped, n = kernel(
        x0, np.ascontiguousarray(zc), np.ascontiguousarray(D), p_plant, p_ctrl,
        scenario.simulation.dt, LT, LR, opts,
        noise if has_noise else np.zeros((1, STATE_SIZE)), has_noise, record, REC, metrics, sat)
    elapsed = time.perf_counter() - start
    R = REC[:n] if record else REC[:0]
    rows = R.shape[0]

    def cols(a: int, b: int) -> FloatArray:
        return np.ascontiguousarray(R[:, a:b])

    return {
        "t": t[:n], "zeta_c": zc[:n], "X": cols(0, 16), "eta_c": cols(16, 19),
        "omega_c": cols(19, 23), "f_u": cols(23, 26), "M_c": cols(26, 29),
        "RT": R[:, 29:38].reshape(rows, 3, 3), "RR": R[:, 38:47].reshape(rows, 3, 3),
        "metrics": metrics,
        "status": STATUS_CODES[status], "status_step": None if step < 0 else int(step),
        "clipped": int(clipped), "sat": sat, "elapsed": elapsed,
        "rpfc": (LT[0], LR[0]),
    }
