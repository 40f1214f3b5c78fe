"""The paper's quadrotor (paper §3; conventions in docs/conventions.md).

Parameters, dynamics, integrators, linear models and the control cascade.
"""

from rpfc.quadrotor.cascade import (
    FlightController,
    FlightControlOutput,
    attitude_command,
    mixer,
    rotor_forces,
)
from rpfc.quadrotor.dynamics import (
    STATE_SIZE,
    euler_rates,
    hover_state,
    quadrotor_derivative,
    rotation_body_to_inertial,
)
from rpfc.quadrotor.integrators import INTEGRATORS, euler_step, rk4_step
from rpfc.quadrotor.models import rotational_model, translational_model
from rpfc.quadrotor.params import QuadrotorParams

__all__ = [
    "INTEGRATORS",
    "STATE_SIZE",
    "FlightControlOutput",
    "FlightController",
    "QuadrotorParams",
    "attitude_command",
    "euler_rates",
    "euler_step",
    "hover_state",
    "mixer",
    "quadrotor_derivative",
    "rk4_step",
    "rotation_body_to_inertial",
    "rotational_model",
    "rotor_forces",
    "translational_model",
]
