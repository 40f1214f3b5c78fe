"""Flight simulation: commands, disturbances, scenarios, the runner, results and metrics.

The names are imported on first use (PEP 562): the declarations
(:mod:`rpfc.sim.specs`, :mod:`rpfc.sim.kinds`, ...) import without the engines.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rpfc._lazy import lazy_names

if TYPE_CHECKING:
    from rpfc.sim.commands import (
        AsPrintedCommand,
        Command,
        HoverCommand,
        PaperCommand,
        StepCommand,
    )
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

#: Where each name lives (the ``if TYPE_CHECKING`` block says the same for the type
#: checkers; tests/unit/test_imports.py checks that they agree).
_LAZY: dict[str, str] = {
    **dict.fromkeys(
        ("AsPrintedCommand", "Command", "HoverCommand", "PaperCommand", "StepCommand"),
        "rpfc.sim.commands",
    ),
    **dict.fromkeys(
        ("ConstantDisturbance", "Disturbance", "NoDisturbance", "PeriodicDisturbance"),
        "rpfc.sim.disturbances",
    ),
    **dict.fromkeys(("ISE_KEYS", "MSV_KEYS", "ise", "msv"), "rpfc.sim.metrics"),
    **dict.fromkeys(("FlightResult", "FlightStatus"), "rpfc.sim.result"),
    "simulate": "rpfc.sim.runner",
    **dict.fromkeys(
        (
            "CommandSpec",
            "ControllerSpec",
            "DisturbanceSpec",
            "LoopSettings",
            "Scenario",
            "SimulationSettings",
            "load_scenario",
            "paper_scenario",
            "scenario_to_toml",
        ),
        "rpfc.sim.scenario",
    ),
}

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


__getattr__, __dir__ = lazy_names(__name__, _LAZY, __all__)
