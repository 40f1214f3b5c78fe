"""PFC and RPFC: offline design, online step, stability and switching-surface design."""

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
