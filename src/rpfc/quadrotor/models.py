"""Linearised translational and rotational models (paper §3.2; docs/conventions.md).

    translational  x_t = [zeta; zeta_dot],  A = [0 I; 0 0],  B = [0; I/M],   C = [I 0],  u = f_u
    rotational     x_r = [eta; eta_dot],    A = [0 I; 0 0],  B = [0; J^-1],  C = [I 0],  u = M

both discretised by zero-order hold at dt.
"""

from __future__ import annotations

import numpy as np

from rpfc.linear import DiscreteModel
from rpfc.quadrotor.params import QuadrotorParams

__all__ = ["rotational_model", "translational_model"]


def _double_integrator(gain: np.ndarray, dt: float) -> DiscreteModel:
    Z, I3 = np.zeros((3, 3)), np.eye(3)
    A = np.block([[Z, I3], [Z, Z]])
    B = np.vstack([Z, gain])
    C = np.hstack([I3, Z])
    return DiscreteModel.from_continuous(A, B, C, dt)


def translational_model(params: QuadrotorParams, dt: float) -> DiscreteModel:
    """ZOH model of ``zeta_dd = f_u / M`` (input: the desired inertial force f_u, N).

    Parameters
    ----------
    params : QuadrotorParams
        The vehicle (its mass M, kg).
    dt : float
        The sample time, s.

    Returns
    -------
    DiscreteModel
        States [zeta; zeta_dot] (m, m/s), input f_u (N), output zeta.

    Examples
    --------
    >>> m = translational_model(QuadrotorParams(), 0.01)
    >>> round(float(m.B[3, 0]), 6)  # dt / M
    0.02
    """
    return _double_integrator(np.eye(3) / params.mass, dt)


def rotational_model(params: QuadrotorParams, dt: float) -> DiscreteModel:
    """ZOH model of ``eta_dd = J^-1 M`` (input: the body moment M, N m).

    Parameters
    ----------
    params : QuadrotorParams
        The vehicle (its inertia J, kg m^2).
    dt : float
        The sample time, s.

    Returns
    -------
    DiscreteModel
        States [eta; eta_dot] (rad, rad/s), input M (N m), output eta.

    Examples
    --------
    >>> m = rotational_model(QuadrotorParams(), 0.01)
    >>> round(float(m.B[3, 0]), 6)  # dt / Jxx
    1.25
    """
    return _double_integrator(np.diag(1.0 / np.asarray(params.inertia)), dt)
