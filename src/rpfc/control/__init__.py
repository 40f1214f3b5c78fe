"""PFC and RPFC: offline design, online step, stability and switching-surface design.

The names are imported on first use (PEP 562), so that a declaration naming one list of
this package (e.g. ``ANTI_WINDUP_MODES``) does not load the designs and scipy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rpfc._lazy import lazy_names

if TYPE_CHECKING:
    from rpfc.control.constraints import ANTI_WINDUP_MODES, InputLimits
    from rpfc.control.controllers import PFC, RPFC
    from rpfc.control.hypersurface import (
        paper_switching_matrix,
        sliding_dynamics,
        switching_matrix_lq,
        switching_matrix_place,
    )
    from rpfc.control.law import LoopLaw, SlidingState
    from rpfc.control.pfc import PFCDesign, PFCState, design_pfc, pfc_step
    from rpfc.control.rpfc import (
        SIGMA_REFERENCES,
        RPFCDesign,
        RPFCState,
        design_rpfc,
        rpfc_initial_state,
        rpfc_step,
    )
    from rpfc.control.stability import ClosedLoopReport, closed_loop

#: Where each name lives (the ``if TYPE_CHECKING`` block says the same for the type
#: checkers; tests/unit/test_imports.py checks that they agree).
_LAZY: dict[str, str] = {
    **dict.fromkeys(("ANTI_WINDUP_MODES", "InputLimits"), "rpfc.control.constraints"),
    **dict.fromkeys(("PFC", "RPFC"), "rpfc.control.controllers"),
    **dict.fromkeys(
        (
            "paper_switching_matrix",
            "sliding_dynamics",
            "switching_matrix_lq",
            "switching_matrix_place",
        ),
        "rpfc.control.hypersurface",
    ),
    **dict.fromkeys(("LoopLaw", "SlidingState"), "rpfc.control.law"),
    **dict.fromkeys(("PFCDesign", "PFCState", "design_pfc", "pfc_step"), "rpfc.control.pfc"),
    **dict.fromkeys(
        (
            "SIGMA_REFERENCES",
            "RPFCDesign",
            "RPFCState",
            "design_rpfc",
            "rpfc_initial_state",
            "rpfc_step",
        ),
        "rpfc.control.rpfc",
    ),
    **dict.fromkeys(("ClosedLoopReport", "closed_loop"), "rpfc.control.stability"),
}

__all__ = [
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
    "SlidingState",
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
]


__getattr__, __dir__ = lazy_names(__name__, _LAZY, __all__)
