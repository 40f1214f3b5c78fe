"""The paper's quadrotor (paper §3; conventions in docs/conventions.md).

Parameters, dynamics, integrators, linear models and the control cascade. The names are
imported on first use (PEP 562), so that the declarations (``QuadrotorParams``) import
without the cascade and its controllers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rpfc._lazy import lazy_names

if TYPE_CHECKING:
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

#: Where each name lives (the ``if TYPE_CHECKING`` block says the same for the type
#: checkers; tests/unit/test_imports.py checks that they agree).
_LAZY: dict[str, str] = {
    **dict.fromkeys(
        ("FlightController", "FlightControlOutput", "attitude_command", "mixer", "rotor_forces"),
        "rpfc.quadrotor.cascade",
    ),
    **dict.fromkeys(
        (
            "STATE_SIZE",
            "euler_rates",
            "hover_state",
            "quadrotor_derivative",
            "rotation_body_to_inertial",
        ),
        "rpfc.quadrotor.dynamics",
    ),
    **dict.fromkeys(("INTEGRATORS", "euler_step", "rk4_step"), "rpfc.quadrotor.integrators"),
    **dict.fromkeys(("rotational_model", "translational_model"), "rpfc.quadrotor.models"),
    "QuadrotorParams": "rpfc.quadrotor.params",
}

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


__getattr__, __dir__ = lazy_names(__name__, _LAZY, __all__)
