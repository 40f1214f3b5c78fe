"""Baseline controllers for comparison, pluggable into either loop of the cascade:
linear MPC (OSQP), PID, and integral sliding-mode control (sign / boundary layer)."""

from rpfc.baselines.ismc import ISMCDesign, design_ismc
from rpfc.baselines.mpc import MPCDesign, design_mpc, lq_weight_like
from rpfc.baselines.pid import PIDDesign, design_pid, pid_gains_like

__all__ = [
    "ISMCDesign",
    "MPCDesign",
    "PIDDesign",
    "design_ismc",
    "design_mpc",
    "design_pid",
    "lq_weight_like",
    "pid_gains_like",
]
