"""Scenarios: the declared file schema, the paper presets and the TOML files.

Every key is optional; the defaults are the paper's Tables 1-4 (fitted readings)::

    name = "..."                 description = "..."        condition = 1 | 2 | 3 (optional)
    [simulation]  duration (s), dt (s), integrator ("rk4" | "euler"),
                  engine ("auto" | "compiled" | "python")
    [vehicle]     mass, arm_length, inertia (3), lift_coefficient, drag_coefficient,
                  rotor_time_constant, gravity
    [command]     kind ("paper" | "as-printed" | "hover" | "step"), amplitude (3, m),
                  angular_frequency (rad/s), start (s, step only)
    [disturbance] kind ("none" | "constant" | "periodic"), force (3, N), moment (3, N m),
                  angular_frequency (rad/s), frame ("body" | "inertial": of the force)
    [mismatch]    mass, inertia, lift_coefficient, drag_coefficient, rotor_time_constant:
                  scale factors of the simulated plant the controllers do not know about
    [actuators] [sensors] [limits] [wind]   see :mod:`rpfc.sim.conditions`
    [controller]  kind ("pfc" | "rpfc" | "mpc" | "pid" | "ismc" | "ismc-bl")
    [controller.translational] / [controller.rotational]
                  coincidence_points, time_constant, switching_matrix,
                  sigma_coincidence_points, sigma_time_constant, sigma_reference, ...

An unknown key, a wrong type or a wrong shape raises :class:`~rpfc.ScenarioError`
naming the key and the allowed values. Every key, with its units, is in docs/files.md.

This module gathers the names of :mod:`rpfc.sim.specs` (the declaration),
:mod:`rpfc.sim.loops`, :mod:`rpfc.sim.presets` and :mod:`rpfc.sim.scenario_file`.
"""

from __future__ import annotations

from rpfc.quadrotor.params import QuadrotorParams
from rpfc.sim.conditions import ActuatorSpec, LimitsSpec, SensorSpec
from rpfc.sim.kinds import (
    COMMAND_KINDS,
    CONTROLLER_KINDS,
    DISTURBANCE_KINDS,
    ENGINE_NAMES,
    FRAMES,
    TURBULENCE_KINDS,
)
from rpfc.sim.loops import ControllerSpec, LoopSettings
from rpfc.sim.presets import (
    PAPER_DISTURBANCE_FREQUENCY,
    PAPER_FORCE,
    PAPER_MOMENT,
    PAPER_VARIANTS,
    PRINTED_DISTURBANCE_FREQUENCY,
    paper_scenario,
    parse_preset_name,
)
from rpfc.sim.scenario_file import (
    load_scenario,
    read_keys_only,
    scenario_to_toml,
    validate_scenario,
)
from rpfc.sim.specs import (
    CommandSpec,
    DisturbanceSpec,
    MismatchSpec,
    Scenario,
    SimulationSettings,
)
from rpfc.sim.wind import Gust, WindSpec

TURBULENCE = TURBULENCE_KINDS  # the former name

__all__ = [
    "COMMAND_KINDS",
    "CONTROLLER_KINDS",
    "DISTURBANCE_KINDS",
    "ENGINE_NAMES",
    "FRAMES",
    "PAPER_DISTURBANCE_FREQUENCY",
    "PAPER_FORCE",
    "PAPER_MOMENT",
    "PAPER_VARIANTS",
    "PRINTED_DISTURBANCE_FREQUENCY",
    "TURBULENCE",
    "ActuatorSpec",
    "CommandSpec",
    "ControllerSpec",
    "DisturbanceSpec",
    "Gust",
    "LimitsSpec",
    "LoopSettings",
    "MismatchSpec",
    "QuadrotorParams",
    "Scenario",
    "SensorSpec",
    "SimulationSettings",
    "WindSpec",
    "load_scenario",
    "paper_scenario",
    "parse_preset_name",
    "read_keys_only",
    "scenario_to_toml",
    "validate_scenario",
]
