"""PID per output axis, with a filtered derivative on the measurement and anti-windup.

    r(k) = r(k-1) + (1 - exp(-dt / T)) (yc(k) - r(k-1))   setpoint prefilter (T of the PFC
                                                         reference trajectory, r(0) = y(0))
    e = r - y,   y = C x
    d(k) = a d(k-1) - (1 - a) Kd y_dot(k),   a = Tf / (Tf + dt)
    (derivative on the measured rate y_dot, filtered; for loops whose state holds
    ``x = [y; y_dot]``, the rate is measured, as a gyro measures body rates; otherwise
    ``y_dot`` is the backward difference ``(y(k) - y(k-1)) / dt``)
    v = Kp e + I + d,   u = clip(v, u_min, u_max)
    I <- I + Ki dt e    only when u is not saturated, or when e drives u back inside
                        (conditional integration anti-windup)

Tuning rule (documented, for double-integrator-like loops ``x = [y; y_dot]``, ``C = [I 0]``
such as the paper's): the PD part is PFC's own state feedback, ``Kp = -diag(Kx[:, :m])``,
``Kd = -diag(Kx[:, m:])`` (the same nominal bandwidth and damping), the integral a decade
slower, ``Ki = Kp omega / 10`` with ``omega = -ln(rho) / dt`` the continuous equivalent
of the PFC closed loop's spectral radius rho, the derivative filter is
``Tf = 0.1 / omega``, and the setpoint is filtered with the PFC design's reference time
constant T (the same exponential reference trajectory, so a step command does not kick
the P term). (Tried and rejected: a triple pole at -omega limit-cycles in the attitude
loop with the rotor lag; ``Ki = Kp omega / 5`` with PID in both loops limit-cycles at
+-30 deg under Dryden turbulence.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.control.pfc import PFCDesign, check_vector
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel

__all__ = ["PIDDesign", "PIDState", "design_pid", "pid_gains_like"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PIDState:
    """Integral term, filtered derivative and the previous output."""

    integral: FloatArray
    derivative: FloatArray
    y_prev: FloatArray
    setpoint: FloatArray


def pid_gains_like(pfc: PFCDesign) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(Kp, Ki, Kd, Tf) by the rule above, from a PFC design of a double-integrator loop.

    Parameters
    ----------
    pfc : PFCDesign
        The PFC design of the loop.

    Returns
    -------
    tuple of 4 ndarray, shape (m,)
        Kp, Ki, Kd and the derivative filter time constant Tf (s).

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_pfc(m, (80, 90, 150), 0.2)
    >>> Kp, Ki, Kd, Tf = pid_gains_like(d)
    >>> bool(np.isclose(Kp[0], -d.Kx[0, 0])), bool(np.isclose(Kd[0], -d.Kx[0, 1]))
    (True, True)
    """
    model = pfc.model
    m, n = model.m, model.n
    if n != 2 * m or not np.allclose(model.C, np.hstack([np.eye(m), np.zeros((m, m))])):
        raise DesignError(
            "the PID tuning rule needs a loop with x = [y; y_dot] and "
            "C = [I 0]; give the gains explicitly"
        )
    rho = float(np.max(np.abs(np.linalg.eigvals(model.A + model.B @ pfc.Kx))))
    if not 0 < rho < 1:
        raise DesignError("the PFC design must be stable to tune a PID like it")
    omega = -math.log(rho) / model.dt
    Kp = -np.diag(pfc.Kx[:, :m]).copy()
    Kd = -np.diag(pfc.Kx[:, m:]).copy()
    if np.any(Kp <= 0) or np.any(Kd < 0):
        raise DesignError("the PFC gains do not give a positive PD; give the PID gains")
    return Kp, Kp * omega / 10.0, Kd, np.full(m, 0.1 / omega)


@dataclass(frozen=True, eq=False)
class PIDDesign:
    """A PID per output axis.

    Attributes
    ----------
    model : DiscreteModel
    Kp, Ki, Kd, Tf : ndarray, shape (m,)
        Gains and derivative filter time constant (s).
    u_min, u_max : ndarray, shape (m,)
    setpoint_time_constant : float
        T of the setpoint prefilter, s (0: none).
    rate_measured : bool
        The state holds ``x = [y; y_dot]``: the derivative uses the measured rate.

    Examples
    --------
    A unit error asks for ``Kp e = 2``; the bound clips it to 1, and the integral is
    frozen while the error pushes further into saturation (anti-windup):

    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_pid(m, 2.0, 1.0, 0.0, 0.01, u_min=-1.0, u_max=1.0)
    >>> d.rate_measured
    True
    >>> u, s = d.step(d.initial_state([0.0, 0.0]), [0.0, 0.0], [1.0])
    >>> u.tolist(), s.integral.tolist()
    ([1.0], [0.0])
    """

    model: DiscreteModel
    Kp: FloatArray
    Ki: FloatArray
    Kd: FloatArray
    Tf: FloatArray
    u_min: FloatArray
    u_max: FloatArray
    setpoint_time_constant: float = 0.0
    rate_measured: bool = False

    #: No sliding part (see :class:`~rpfc.control.law.LoopLaw`).
    records_sliding: ClassVar[bool] = False

    @property
    def Kx(self) -> FloatArray:
        """Proportional state gain (for reports): -Kp C."""
        return -(self.Kp[:, None] * self.model.C)

    @property
    def Kc(self) -> FloatArray:
        """Proportional command gain (for reports)."""
        return np.diag(self.Kp)

    def initial_state(self, x0: ArrayLike) -> PIDState:
        """Zero integral and derivative, y_prev = C x0.

        Parameters
        ----------
        x0 : array_like, shape (n,)
            The measured state at the reset, in the model's units.

        Returns
        -------
        PIDState
            The state the first :meth:`step` takes.
        """
        x = check_vector(x0, self.model.n, "x0")
        m = self.model.m
        y = self.model.C @ x
        return PIDState(np.zeros(m), np.zeros(m), y, y.copy())

    def step(
        self, state: PIDState, x: ArrayLike, yc: ArrayLike, *, check: bool = True
    ) -> tuple[FloatArray, PIDState]:
        """One PID step (pure: returns the new state).

        Parameters
        ----------
        state : PIDState
            What the last step (or :meth:`initial_state`) returned.
        x : array_like, shape (n,)
            The measured state x(k).
        yc : array_like, shape (m,)
            The command yc(k).
        check : bool, optional
            False skips validating the shapes and finiteness of ``x`` and ``yc``.

        Returns
        -------
        u : ndarray, shape (m,)
            The input u(k), in the model's input units.
        state : PIDState
            The new state.
        """
        if check:
            x = check_vector(x, self.model.n, "x")
            yc = check_vector(yc, self.model.m, "yc")
        dt = self.model.dt
        y = self.model.C @ np.asarray(x, dtype=float)
        ycv = np.asarray(yc, dtype=float)
        if self.setpoint_time_constant > 0:
            lam = 1.0 - math.exp(-dt / self.setpoint_time_constant)
            r = state.setpoint + lam * (ycv - state.setpoint)
        else:
            r = ycv
        e = r - y
        a = self.Tf / (self.Tf + dt)
        m = self.model.m
        xv = np.asarray(x, dtype=float)
        ydot = xv[m : 2 * m] if self.rate_measured else (y - state.y_prev) / dt
        d = a * state.derivative - (1.0 - a) * self.Kd * ydot
        v = self.Kp * e + state.integral + d
        u = np.clip(v, self.u_min, self.u_max)
        free = (u == v) | (np.sign(e) != np.sign(v - u))
        integral = state.integral + np.where(free, self.Ki * dt * e, 0.0)
        return u, PIDState(integral, d, y, r)


def design_pid(
    model: DiscreteModel,
    Kp: ArrayLike | None = None,
    Ki: ArrayLike | None = None,
    Kd: ArrayLike | None = None,
    Tf: ArrayLike | None = None,
    *,
    like: PFCDesign | None = None,
    u_min: ArrayLike | float = -math.inf,
    u_max: ArrayLike | float = math.inf,
) -> PIDDesign:
    """Build a PID design: explicit gains, or the triple-pole rule matched to ``like``.

    Parameters
    ----------
    model : DiscreteModel
        The loop's model (its outputs are the controlled variables).
    Kp, Ki, Kd : array_like, optional
        Proportional, integral and derivative gains per channel (with ``Tf``, or ``like``).
    Tf : array_like, optional
        Derivative filter time constant per channel, s.
    like : PFCDesign, optional
        A PFC design of the loop whose speed the gains match (:func:`pid_gains_like`).
    u_min, u_max : float or array_like, optional
        Input bounds (anti-windup by clamping).

    Returns
    -------
    PIDDesign
        The controller.

    Raises
    ------
    DesignError
        Neither all four gains nor ``like`` are given, or ``Tf`` is not positive.

    Examples
    --------
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_pid(m, 1.0, 0.1, 0.5, 0.01)
    >>> d.Kp.tolist(), d.Tf.tolist()
    ([1.0], [0.01])
    """
    m = model.m
    T = 0.0
    if like is not None:
        T = like.time_constant
    gains: tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike]
    if like is not None and Kp is None:
        gains = pid_gains_like(like)
    else:
        if Kp is None or Ki is None or Kd is None or Tf is None:
            raise DesignError("give Kp, Ki, Kd and Tf, or like=<a PFC design>")
        gains = (Kp, Ki, Kd, Tf)
    arr = [np.broadcast_to(np.asarray(g, float), (m,)).copy() for g in gains]
    if np.any(arr[3] <= 0):
        raise DesignError("Tf must be positive")
    lo = np.broadcast_to(np.asarray(u_min, float), (m,)).copy()
    hi = np.broadcast_to(np.asarray(u_max, float), (m,)).copy()
    rate = model.n == 2 * m and np.allclose(model.C, np.hstack([np.eye(m), np.zeros((m, m))]))
    return PIDDesign(
        model,
        Kp=arr[0],
        Ki=arr[1],
        Kd=arr[2],
        Tf=arr[3],
        u_min=lo,
        u_max=hi,
        setpoint_time_constant=T,
        rate_measured=bool(rate),
    )
