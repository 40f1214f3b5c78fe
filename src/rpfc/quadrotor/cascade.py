"""The flight-control cascade (paper §3.3; docs/conventions.md), each stage a pure function.

Within one sample, in this order:

1. ``f_u = translational controller(x_t, zeta_c)``           (PFC or RPFC)
2. ``f = f_u - M g e3``, ``F_z = ||f||``                          (76), (82)
3. ``Phi_c = asin(f_y / F_z)``, ``Theta_c = atan(f_x / f_z)``, ``Psi_c = 0``  (83)-(85)
4. ``M_c = rotational controller(x_r, eta_c)``,  ``x_r = [eta; R_r(eta) Om]``
5. mixer: rotor speed commands from ``F_z`` and ``M_c``          (86)-(89)

Rotor numbering and arm layout (body frame forward-right-down, eq. 62): rotor 1 on +x
(front), 2 on +y (right), 3 on -x (rear), 4 on -y (left); rotors 1 and 3 produce a
counter-torque of ``+C_D O^2`` about ``z_body``, rotors 2 and 4 ``-C_D O^2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc._jit import jitable
from rpfc.control.constraints import law_applied
from rpfc.control.law import LoopDesign, LoopState, initial_state, law_step
from rpfc.control.pfc import check_vector
from rpfc.quadrotor.dynamics import STATE_SIZE, controller_states_into
from rpfc.quadrotor.limits import (
    CascadeLimits,
    gave_up,
    limit_force_into,
    priority_mixer_into,
)
from rpfc.quadrotor.params import P_CD, P_CL, P_G, P_L, P_M, QuadrotorParams

__all__ = [
    "FlightControlOutput",
    "FlightController",
    "FlightControllerDesign",
    "FlightControllerState",
    "attitude_command",
    "attitude_command_into",
    "flight_control_initial_state",
    "flight_control_step",
    "mixer",
    "mixer_into",
    "rotor_forces",
    "rotor_speeds",
    "rotor_squares",
    "split_state",
]

FloatArray = NDArray[np.float64]


def attitude_command_into(f_u: FloatArray, p: FloatArray, eta_c: FloatArray) -> float:
    """Write the Euler-angle command into ``eta_c``; return the thrust F_z (eqs. 76, 82-85).

    The one implementation of the attitude-command generator (the compiled engine runs
    it too); :func:`attitude_command` allocates and calls it.
    """
    fx = f_u[0]
    fy = f_u[1]
    fz = f_u[2] - p[P_M] * p[P_G]  # (76)
    Fz = math.sqrt(fx * fx + fy * fy + fz * fz)  # (82)
    eta_c[0] = 0.0
    eta_c[1] = 0.0
    eta_c[2] = 0.0  # Psi_c = 0 (85)
    if Fz > 0.0:
        s = fy / Fz
        eta_c[0] = math.asin(min(1.0, max(-1.0, s)))  # (83)
    if fz != 0.0:
        eta_c[1] = math.atan(fx / fz)  # (84)
    elif fx != 0.0:
        eta_c[1] = -math.copysign(0.5 * math.pi, fx)
    return Fz


def attitude_command(f_u: FloatArray, p: FloatArray) -> tuple[FloatArray, float]:
    """Euler-angle command and total thrust from the desired force (eqs. 76, 82-85).

    ``f = f_u - M g e3`` is the force the propellers must produce in the inertial
    frame; with ``Psi = 0`` the third column of ``R_t`` gives
    ``f = F_z [-sin(Theta) cos(Phi); sin(Phi); -cos(Theta) cos(Phi)]``.

    Parameters
    ----------
    f_u : ndarray, shape (3,)
        Output of the translational controller, N (inertial frame).
    p : ndarray
        Packed vehicle parameters.

    Returns
    -------
    eta_c : ndarray, shape (3,)
        (Phi_c, Theta_c, Psi_c = 0), rad.
    F_z : float
        Total thrust magnitude, N.

    Examples
    --------
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> eta_c, Fz = attitude_command(np.zeros(3), QuadrotorParams().as_vector())
    >>> eta_c.tolist(), round(Fz, 6)
    ([0.0, 0.0, 0.0], 4.903325)
    """
    eta_c = np.empty(3)
    Fz = attitude_command_into(f_u, p, eta_c)
    return eta_c, Fz


@jitable
def rotor_squares(
    Fz: float, mx: float, my: float, mz: float, cl: float, cd: float, arm: float
) -> tuple[float, float, float, float]:
    """The squared rotor speeds (rad^2/s^2) that give the thrust ``Fz`` (N) and the moment
    ``(mx, my, mz)`` (N m), eqs. 86-89, on a vehicle with lift and drag coefficients
    ``cl``, ``cd`` and arm ``arm`` (m); a negative one cannot be flown (:func:`rotor_speeds`).
    """
    t = Fz / (4.0 * cl)
    a = mx / (2.0 * arm * cl)
    b = my / (2.0 * arm * cl)
    c = mz / (4.0 * cd)
    return t + b + c, t - a - c, t - b + c, t + a - c  # (86)-(89)


@jitable
def _speed(sq: float) -> float:
    return 0.0 if sq < 0.0 else math.sqrt(sq)


@jitable
def rotor_speeds(
    Fz: float, mx: float, my: float, mz: float, cl: float, cd: float, arm: float
) -> tuple[float, float, float, float, bool]:
    """The four rotor speed commands (rad/s) of :func:`rotor_squares`' arguments, each the
    square root of its squared speed or 0 where that is negative, and True if one was (the
    mixer clipped). Branch-free, so a compiled loop of it is vectorised."""
    s0, s1, s2, s3 = rotor_squares(Fz, mx, my, mz, cl, cd, arm)
    clipped = bool((s0 < 0.0) | (s1 < 0.0) | (s2 < 0.0) | (s3 < 0.0))
    return _speed(s0), _speed(s1), _speed(s2), _speed(s3), clipped


def mixer_into(Fz: float, moment: FloatArray, p: FloatArray, omega_c: FloatArray) -> bool:
    """Write the rotor speed commands into ``omega_c`` (eqs. 86-89); return True if clipped.

    The one implementation of the mixer (:func:`rotor_speeds`; the compiled engines run
    it too, across the flights of a block); :func:`mixer` allocates and calls it.
    """
    w0, w1, w2, w3, clipped = rotor_speeds(
        Fz, moment[0], moment[1], moment[2], p[P_CL], p[P_CD], p[P_L]
    )
    omega_c[0], omega_c[1], omega_c[2], omega_c[3] = w0, w1, w2, w3
    return clipped


def mixer(Fz: float, moment: FloatArray, p: FloatArray) -> tuple[FloatArray, bool]:
    """Rotor speed commands, the exact inverse of eqs. 61-62 (eqs. 86-89).

    A negative squared speed is clipped to zero (the rotors cannot reverse);
    the returned flag says when that happened.

    Parameters
    ----------
    Fz : float
        Total thrust, N.
    moment : ndarray, shape (3,)
        Body moment command (M_x, M_y, M_z), N m.
    p : ndarray
        Packed vehicle parameters.

    Returns
    -------
    omega_c : ndarray, shape (4,)
        Rotor speed commands, rad/s.
    clipped : bool

    Examples
    --------
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> par = QuadrotorParams()
    >>> w, clipped = mixer(par.mass * par.gravity, np.zeros(3), par.as_vector())
    >>> w.round(2).tolist(), clipped
    ([495.14, 495.14, 495.14, 495.14], False)
    """
    omega_c = np.empty(4)
    clipped = mixer_into(Fz, moment, p, omega_c)
    return omega_c, clipped


def rotor_forces(omega: ArrayLike, p: FloatArray) -> tuple[float, FloatArray]:
    """Total thrust and body moment of the rotors at speeds ``omega`` (eqs. 61-62).

    Parameters
    ----------
    omega : array_like, shape (4,)
        Rotor speeds O_1..O_4, rad/s.
    p : ndarray
        The vehicle's parameter vector (:meth:`QuadrotorParams.as_vector
        <rpfc.quadrotor.params.QuadrotorParams.as_vector>`).

    Returns
    -------
    thrust : float
        Total thrust T = C_L sum O_i^2, N.
    moment : ndarray, shape (3,)
        Body moment of the rotors, N m.

    Examples
    --------
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> T, M = rotor_forces([100.0, 0.0, 0.0, 0.0], QuadrotorParams().as_vector())
    >>> round(float(T), 6), M.round(6).tolist()
    (0.05, [0.0, 0.01, 0.005])
    """
    o = np.asarray(omega, dtype=float) ** 2
    cl, cd, arm = p[P_CL], p[P_CD], p[P_L]
    thrust = float(cl * o.sum())
    moment = np.array(
        [arm * cl * (o[3] - o[1]), arm * cl * (o[0] - o[2]), cd * (o[0] - o[1] + o[2] - o[3])]
    )
    return thrust, moment


@dataclass(frozen=True, eq=False)
class FlightControllerDesign:
    """The two loop designs and the nominal vehicle they were designed for.

    Attributes
    ----------
    translational : PFCDesign or RPFCDesign
        Position loop on ``x_t = [zeta; zeta_dot]``, output ``f_u`` (N).
    rotational : PFCDesign or RPFCDesign
        Attitude loop on ``x_r = [eta; eta_dot]``, output the body moment (N m).
    params : QuadrotorParams
        Vehicle used by the attitude-command generator and the mixer.
    limits : CascadeLimits or None
        Tilt limit, thrust cap and mixer priority (:mod:`rpfc.quadrotor.limits`);
        None: the paper's cascade.
    """

    translational: LoopDesign
    rotational: LoopDesign
    params: QuadrotorParams
    limits: CascadeLimits | None = None

    @property
    def param_vector(self) -> FloatArray:
        """Packed vehicle parameters."""
        return self.params.as_vector()


@dataclass(frozen=True, eq=False)
class FlightControllerState:
    """States of both loops."""

    translational: LoopState
    rotational: LoopState


@dataclass(frozen=True, eq=False)
class FlightControlOutput:
    """Everything one cascade step computes.

    Attributes
    ----------
    rotor_command : ndarray, shape (4,)
        O_c1..O_c4, rad/s.
    force : ndarray, shape (3,)
        f_u from the translational loop, N (inertial).
    thrust : float
        F_z, N.
    attitude_command : ndarray, shape (3,)
        eta_c, rad.
    moment : ndarray, shape (3,)
        M_c from the rotational loop, N m (body).
    clipped : bool
        True when the mixer clipped a negative squared speed (with cascade limits: when
        the rotors give a moment other than the command, see
        :func:`~rpfc.quadrotor.limits.gave_up`).
    thrust_given_up : float
        Collective thrust the priority mixer gave up, N (0 without cascade limits).

    Examples
    --------
    At hover on the command, the thrust carries the weight and the attitude command is
    level:

    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> from rpfc.quadrotor.models import translational_model, rotational_model
    >>> from rpfc.quadrotor.dynamics import hover_state
    >>> from rpfc import design_pfc
    >>> par = QuadrotorParams()
    >>> fc = FlightController(FlightControllerDesign(
    ...     design_pfc(translational_model(par, 0.01), (80, 90, 150), 0.2),
    ...     design_pfc(rotational_model(par, 0.01), (15, 20, 100), 0.05), par))
    >>> x = hover_state(par)
    >>> fc.reset(x)
    >>> out = fc.step(x, np.zeros(3))
    >>> bool(np.isclose(out.thrust, par.mass * par.gravity)), out.clipped
    (True, False)
    >>> out.rotor_command.shape, bool(np.abs(out.attitude_command).max() < 1e-12)
    ((4,), True)
    """

    rotor_command: FloatArray
    force: FloatArray
    thrust: float
    attitude_command: FloatArray
    moment: FloatArray
    clipped: bool
    thrust_given_up: float = 0.0


def split_state(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Controller states ``x_t = [zeta; zeta_dot]`` and ``x_r = [eta; eta_dot]``
    (:func:`~rpfc.quadrotor.dynamics.controller_states_into`)."""
    x_t = np.empty(6)
    x_r = np.empty(6)
    controller_states_into(x, x_t, x_r)
    return x_t, x_r


def flight_control_initial_state(
    design: FlightControllerDesign, x: ArrayLike
) -> FlightControllerState:
    """Reset both loops at the vehicle state ``x`` (16,)."""
    xv = check_vector(x, STATE_SIZE, "x")
    x_t, x_r = split_state(xv)
    return FlightControllerState(
        translational=initial_state(design.translational, x_t),
        rotational=initial_state(design.rotational, x_r),
    )


def flight_control_step(
    design: FlightControllerDesign,
    state: FlightControllerState,
    x: FloatArray,
    zeta_c: FloatArray,
) -> tuple[FlightControlOutput, FlightControllerState]:
    """One sample of the cascade (steps 1-5 above), a pure function.

    Parameters
    ----------
    design : FlightControllerDesign
    state : FlightControllerState
    x : ndarray, shape (16,)
        Vehicle state.
    zeta_c : ndarray, shape (3,)
        Position command, m (inertial, NED).

    Returns
    -------
    FlightControlOutput, FlightControllerState
    """
    p = design.param_vector
    x_t, x_r = split_state(x)
    f_u, st_t = law_step(design.translational, state.translational, x_t, zeta_c, check=False)
    lim = design.limits
    if lim is None:
        eta_c, Fz = attitude_command(f_u, p)
    else:  # tilt limit and thrust cap; the loop sees the force applied
        f_a = np.empty(3)
        limit_force_into(f_u, p, lim.max_tilt, lim.min_thrust, lim.max_thrust, f_a)
        st_t = law_applied(design.translational, st_t, f_a)
        eta_c, Fz = attitude_command(f_a, p)
    M_c, st_r = law_step(design.rotational, state.rotational, x_r, eta_c, check=False)
    given_up = 0.0
    if lim is None:
        omega_c, clipped = mixer(Fz, M_c, p)
    else:  # thrust and roll/pitch before yaw; the loop sees the moment applied
        omega_c, m_a = np.empty(4), np.empty(3)
        given_up = priority_mixer_into(Fz, M_c, p, lim.omega_min, lim.omega_max, omega_c, m_a)
        clipped = gave_up(M_c, m_a)
        st_r = law_applied(design.rotational, st_r, m_a)
    out = FlightControlOutput(
        rotor_command=omega_c,
        force=f_u,
        thrust=Fz,
        attitude_command=eta_c,
        moment=M_c,
        clipped=bool(clipped),
        thrust_given_up=given_up,
    )
    return out, FlightControllerState(translational=st_t, rotational=st_r)


class FlightController:
    """Stateful wrapper of :func:`flight_control_step`.

    Parameters
    ----------
    design : FlightControllerDesign
        The two loop designs and the nominal vehicle.

    Examples
    --------
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> from rpfc.quadrotor.models import translational_model, rotational_model
    >>> from rpfc.quadrotor.dynamics import hover_state
    >>> from rpfc import design_pfc
    >>> par = QuadrotorParams()
    >>> fc = FlightController(FlightControllerDesign(
    ...     design_pfc(translational_model(par, 0.01), (80, 90, 150), 0.2),
    ...     design_pfc(rotational_model(par, 0.01), (15, 20, 100), 0.05), par))
    >>> x = hover_state(par)
    >>> fc.reset(x)
    >>> fc.step(x, np.zeros(3)).rotor_command.round(2).tolist()
    [495.14, 495.14, 495.14, 495.14]
    """

    def __init__(self, design: FlightControllerDesign) -> None:
        self.design = design
        self._state: FlightControllerState | None = None

    def reset(self, x: ArrayLike) -> None:
        """Reset both loops at the vehicle state ``x``.

        Parameters
        ----------
        x : array_like, shape (16,)
            The vehicle state (:mod:`rpfc.quadrotor.dynamics`; m, m/s, rad, rad/s).
        """
        self._state = flight_control_initial_state(self.design, x)

    @property
    def state(self) -> FlightControllerState:
        """Current loop states."""
        if self._state is None:
            from rpfc.errors import ControllerStateError

            raise ControllerStateError("FlightController.step called before reset(x0)")
        return self._state

    def step(self, x: ArrayLike, zeta_c: ArrayLike) -> FlightControlOutput:
        """Rotor commands (and intermediate signals) for state ``x`` and command ``zeta_c``.

        Parameters
        ----------
        x : array_like, shape (16,)
            The measured vehicle state (m, m/s, rad, rad/s).
        zeta_c : array_like, shape (3,)
            The position command, m (NED).

        Returns
        -------
        FlightControlOutput
            The rotor commands (rad/s), the attitude command (rad), the force f_u (N)
            and the moment M_c (N m) of this step.
        """
        xv = check_vector(x, STATE_SIZE, "x")
        zc = check_vector(zeta_c, 3, "zeta_c")
        out, self._state = flight_control_step(self.design, self.state, xv, zc)
        return out
