"""The Crazyflie's derivative, under its former name: its home is
:mod:`rpfc.quadrotor.cf_plant` (below :mod:`rpfc.sim`, so the flight engines integrate it)."""

from rpfc.quadrotor.cf_plant import (
    PARAMETER_SIZE,
    crazyflie_derivative,
    crazyflie_derivative_into,
    crazyflie_hover_state,
    crazyflie_parameters,
)

__all__ = [
    "PARAMETER_SIZE",
    "crazyflie_derivative",
    "crazyflie_derivative_into",
    "crazyflie_hover_state",
    "crazyflie_parameters",
]
