"""The PFC/RPFC keys of the files, declared once: each key's meaning, units, type and
bounds.

Two declarations take these keys: a design file's ``[controller]``
(:mod:`rpfc.schema.design`, a plant of any size) and a scenario's
``[controller.<loop>]`` (:mod:`rpfc.sim.loops`, a quadrotor loop). Both build their
fields from this module, ``key(*TIME_CONSTANT, default=...)`` with the type
:data:`TimeConstant`, so that a bound or a description changed here changes both schemas
and docs/files.md. Defaults stay with each declaration: a scenario loop defaults to the
paper's Tables 2-3, a design file requires its values.
"""

from __future__ import annotations

from typing import Annotated, NamedTuple

from pydantic import Field, Strict

from rpfc.control.constraints import ANTI_WINDUP_MODES
from rpfc.control.rpfc import SIGMA_REFERENCES
from rpfc.fields import OneOf

__all__ = [
    "ANTI_WINDUP",
    "COINCIDENCE_POINTS",
    "INPUT_LIMITS",
    "SHARED_KEYS",
    "SIGMA_COINCIDENCE_POINTS",
    "SIGMA_REFERENCE",
    "SIGMA_TIME_CONSTANT",
    "SWITCHING_MATRIX",
    "TIME_CONSTANT",
    "AntiWindup",
    "KeyText",
    "SamplePoints",
    "SecondPoints",
    "SigmaReference",
    "TimeConstant",
]


class KeyText(NamedTuple):
    """A key's one-line meaning and units: ``key(*KEY, default=...)``."""

    meaning: str
    units: str = ""


#: Coincidence points in samples: positive integers, at least one (their order is checked
#: by the design).
SamplePoints = Annotated[tuple[Annotated[int, Strict(), Field(ge=1)], ...], Field(min_length=1)]
#: Coincidence points in seconds (a design file's ``*_times``; each a multiple of dt).
SecondPoints = Annotated[
    tuple[Annotated[float, Strict(), Field(gt=0, allow_inf_nan=False)], ...], Field(min_length=1)
]
#: A time constant: a finite positive number of seconds.
TimeConstant = Annotated[float, Strict(), Field(gt=0, allow_inf_nan=False)]
#: The reading of sigma's reference (eq. 44).
SigmaReference = Annotated[str, OneOf(SIGMA_REFERENCES)]
#: The RPFC anti-windup mode under input saturation.
AntiWindup = Annotated[str, OneOf(ANTI_WINDUP_MODES)]

COINCIDENCE_POINTS = KeyText(
    "coincidence points of the PFC law; their number is the number of basis functions",
    "samples",
)
TIME_CONSTANT = KeyText("T, the reference trajectory's time constant", "s")
SWITCHING_MATRIX = KeyText(
    "S, the switching matrix of the sliding surface sigma = S x (RPFC, ISMC): m x n as a "
    "list of rows (3 x 6 in a quadrotor loop; a design file also takes "
    '{method = "place", poles = [...]} or {method = "lq"})'
)
SIGMA_COINCIDENCE_POINTS = KeyText("coincidence points of the sigma law (RPFC)", "samples")
SIGMA_TIME_CONSTANT = KeyText("T_sigma, the time constant of sigma's reference (RPFC)", "s")
SIGMA_REFERENCE = KeyText(
    "reading of sigma's reference (eq. 44): decay, printed or zero (docs/readings.md)"
)
INPUT_LIMITS = KeyText(
    "[lower, upper] bounds of the PFC/RPFC input per channel (omitted: none)", "N or N m"
)
ANTI_WINDUP = KeyText(
    "RPFC anti-windup under saturation: none (the paper), applied, conditional or backcalc"
)

#: The keys a design file's ``[controller]`` and a scenario's ``[controller.<loop>]``
#: share (``kind`` is not one: the loop's kinds include the baselines and "").
SHARED_KEYS: dict[str, KeyText] = {
    "coincidence_points": COINCIDENCE_POINTS,
    "time_constant": TIME_CONSTANT,
    "switching_matrix": SWITCHING_MATRIX,
    "sigma_coincidence_points": SIGMA_COINCIDENCE_POINTS,
    "sigma_time_constant": SIGMA_TIME_CONSTANT,
    "sigma_reference": SIGMA_REFERENCE,
}
