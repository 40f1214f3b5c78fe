"""rpfc — Robust Predictive Functional Control (Masuda & Uchiyama, Drones 2025, 9(7), 506).

The public API is re-exported here; see the docs (docs/index.md) for a tour. The names are
imported on first use (PEP 562), so that ``import rpfc`` and ``rpfc --version`` load
neither numba, scipy nor pydantic; ``from rpfc import simulate`` loads what it needs.
"""

from __future__ import annotations

from importlib.metadata import version as _metadata_version
from typing import TYPE_CHECKING

from rpfc._lazy import lazy_names
from rpfc.errors import (
    CampaignError,
    ControllerStateError,
    DesignError,
    RpfcError,
    ScenarioError,
    SimulationError,
    TuneError,
    UnstableDesignWarning,
)

if TYPE_CHECKING:
    from rpfc.analysis import LinearResult, simulate_linear
    from rpfc.control import (
        ANTI_WINDUP_MODES,
        PFC,
        RPFC,
        SIGMA_REFERENCES,
        ClosedLoopReport,
        InputLimits,
        LoopLaw,
        PFCDesign,
        PFCState,
        RPFCDesign,
        RPFCState,
        closed_loop,
        design_pfc,
        design_rpfc,
        paper_switching_matrix,
        pfc_step,
        rpfc_initial_state,
        rpfc_step,
        sliding_dynamics,
        switching_matrix_lq,
        switching_matrix_place,
    )
    from rpfc.linear import DiscreteModel
    from rpfc.quadrotor import QuadrotorParams
    from rpfc.sim import (
        FlightResult,
        FlightStatus,
        Scenario,
        load_scenario,
        paper_scenario,
        simulate,
    )
    # not rpfc.tuning: the tuner sits above the layers that import this package, so even
    # a type-only import of it would be a cycle (rpfc.tune is typed ``object``)

__version__ = _metadata_version("rpfc")  # pyproject.toml is the one place that says it

#: Where each lazily imported name lives (the ``if TYPE_CHECKING`` block above says the
#: same for the type checkers, ``tune`` aside; tests/unit/test_imports.py checks that they
#: agree).
_LAZY: dict[str, str] = {
    **dict.fromkeys(("LinearResult", "simulate_linear"), "rpfc.analysis"),
    **dict.fromkeys(
        (
            "ANTI_WINDUP_MODES",
            "PFC",
            "RPFC",
            "SIGMA_REFERENCES",
            "ClosedLoopReport",
            "InputLimits",
            "LoopLaw",
            "PFCDesign",
            "PFCState",
            "RPFCDesign",
            "RPFCState",
            "closed_loop",
            "design_pfc",
            "design_rpfc",
            "paper_switching_matrix",
            "pfc_step",
            "rpfc_initial_state",
            "rpfc_step",
            "sliding_dynamics",
            "switching_matrix_lq",
            "switching_matrix_place",
        ),
        "rpfc.control",
    ),
    "DiscreteModel": "rpfc.linear",
    "QuadrotorParams": "rpfc.quadrotor",
    **dict.fromkeys(
        ("FlightResult", "FlightStatus", "Scenario", "load_scenario", "paper_scenario", "simulate"),
        "rpfc.sim",
    ),
    "tune": "rpfc.tuning",  # the tuner sits above the campaign layer
}

__all__ = [
    "ANTI_WINDUP_MODES",
    "PFC",
    "RPFC",
    "SIGMA_REFERENCES",
    "CampaignError",
    "ClosedLoopReport",
    "ControllerStateError",
    "DesignError",
    "DiscreteModel",
    "FlightResult",
    "FlightStatus",
    "InputLimits",
    "LinearResult",
    "LoopLaw",
    "PFCDesign",
    "PFCState",
    "QuadrotorParams",
    "RPFCDesign",
    "RPFCState",
    "RpfcError",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "TuneError",
    "UnstableDesignWarning",
    "__version__",
    "closed_loop",
    "design_pfc",
    "design_rpfc",
    "load_scenario",
    "paper_scenario",
    "paper_switching_matrix",
    "pfc_step",
    "rpfc_initial_state",
    "rpfc_step",
    "simulate",
    "simulate_linear",
    "sliding_dynamics",
    "switching_matrix_lq",
    "switching_matrix_place",
    "tune",
]


__getattr__, __dir__ = lazy_names(__name__, _LAZY, __all__)
