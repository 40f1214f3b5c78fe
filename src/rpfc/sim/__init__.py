"""Flight simulation: commands, disturbances, scenarios, the runner, results and metrics."""

from rpfc.sim.commands import AsPrintedCommand, Command, HoverCommand, PaperCommand, StepCommand
from rpfc.sim.disturbances import (
    ConstantDisturbance,
    Disturbance,
    NoDisturbance,
    PeriodicDisturbance,
)
from rpfc.sim.metrics import ISE_KEYS, MSV_KEYS, ise, msv
from rpfc.sim.result import FlightResult, FlightStatus
from rpfc.sim.runner import simulate
from rpfc.sim.scenario import (
    CommandSpec,
    ControllerSpec,
    DisturbanceSpec,
    LoopSettings,
    Scenario,
    SimulationSettings,
    load_scenario,
    paper_scenario,
    scenario_to_toml,
)

__all__ = [
    "ISE_KEYS",
    "MSV_KEYS",
    "AsPrintedCommand",
    "Command",
    "CommandSpec",
    "ConstantDisturbance",
    "ControllerSpec",
    "Disturbance",
    "DisturbanceSpec",
    "FlightResult",
    "FlightStatus",
    "HoverCommand",
    "LoopSettings",
    "NoDisturbance",
    "PaperCommand",
    "PeriodicDisturbance",
    "Scenario",
    "SimulationSettings",
    "StepCommand",
    "ise",
    "load_scenario",
    "msv",
    "paper_scenario",
    "scenario_to_toml",
    "simulate",
]
