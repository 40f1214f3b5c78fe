"""Analysis of a PFC/RPFC controller on a linear plant: closed-loop simulation, step
metrics, robustness margins and the python-control round trip (docs/guide/own-plant.md).
"""

from rpfc.analysis.loop import ClosedLoopMatrices, closed_loop_matrices, to_statespace
from rpfc.analysis.margins import ChannelMargins
from rpfc.analysis.metrics import StepMetrics, step_metrics
from rpfc.analysis.result import LinearResult
from rpfc.analysis.robustness import RobustnessReport, robustness
from rpfc.analysis.signals import Ramp, Sine, Step
from rpfc.analysis.simulation import simulate_linear
from rpfc.analysis.transfer import LoopTransfer, loop_transfer

__all__ = [
    "ChannelMargins",
    "ClosedLoopMatrices",
    "LinearResult",
    "LoopTransfer",
    "Ramp",
    "RobustnessReport",
    "Sine",
    "Step",
    "StepMetrics",
    "closed_loop_matrices",
    "loop_transfer",
    "robustness",
    "simulate_linear",
    "step_metrics",
    "to_statespace",
]
