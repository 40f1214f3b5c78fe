"""The design file declaration (``rpfc design FILE``): a linear plant and one PFC/RPFC.

Example (``examples/double_integrator.toml``)::

    [plant]
    form = "continuous"        # "continuous" (ZOH at dt) or "discrete"
    A = [[0.0, 1.0], [0.0, 0.0]]
    B = [[0.0], [1.0]]
    C = [[1.0, 0.0]]
    dt = 0.01                  # s

    [controller]
    kind = "rpfc"              # "pfc" or "rpfc"
    coincidence_points = [80, 90, 150]   # samples; or coincidence_times = [0.8, 0.9, 1.5] (s)
    time_constant = 0.2        # s
    switching_matrix = [[1.0, 10.0]]   # or {method = "place", poles = [...]} / {method = "lq"}
    sigma_coincidence_points = [100, 110, 200]
    sigma_time_constant = 0.5  # s
    sigma_reference = "decay"  # "decay" | "printed" | "zero"
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import pydantic
from pydantic import BaseModel, ConfigDict, Discriminator, Field, Strict, Tag
from pydantic_core import PydanticCustomError

from rpfc.control import keys
from rpfc.control.keys import SamplePoints, SecondPoints, SigmaReference, TimeConstant
from rpfc.fields import Finite, Matrix, Number, OneOf, key

__all__ = ["DESIGN_TAGS", "DesignFile", "PFCTable", "RPFCTable", "SimulationTable"]

_CONFIG = ConfigDict(extra="forbid", frozen=True)


class Plant(BaseModel):
    """``[plant]``: x(k+1) = A x(k) + B u(k), y = C x (or the continuous form, ZOH at dt)."""

    model_config = _CONFIG

    form: Annotated[str, OneOf(("continuous", "discrete"))] = key(
        "continuous: A, B are the continuous-time matrices (zero-order hold at "
        "dt); discrete: as given",
        default="discrete",
    )
    A: Matrix = key(meaning="state matrix, n x n (a list of rows)")
    B: Matrix = key(meaning="input matrix, n x m")
    C: Matrix = key(meaning="output matrix, m x n (square plant: as many outputs as inputs)")
    dt: Number = key(meaning="sampling time", units="s", gt=0, allow_inf_nan=False)


class PlaceMethod(BaseModel):
    """S by pole placement of the sliding dynamics."""

    model_config = _CONFIG
    method: Literal["place"] = key(meaning="place the sliding poles")
    poles: Annotated[
        list[Pole],
        key(meaning="discrete-time poles of the sliding dynamics (n - m of them, |z| < 1)"),
    ]


class LQMethod(BaseModel):
    """S from an LQ design."""

    model_config = _CONFIG
    method: Literal["lq"] = key(meaning="LQ-optimal sliding surface")
    Q: Matrix | None = key("state weight, n x n (default identity)", default=None)
    R: Matrix | None = key("input weight, m x m (default identity)", default=None)


def _switching_tag(value: Any) -> str:
    if isinstance(value, dict):
        return str(value.get("method", "?"))
    return "matrix"


Switching = Annotated[
    Annotated[Matrix, Tag("matrix")]
    | Annotated[PlaceMethod, Tag("place")]
    | Annotated[LQMethod, Tag("lq")],
    Discriminator(
        _switching_tag,
        custom_error_type="switching_method",
        custom_error_message="@.method must be one of 'place', 'lq' (or S as a matrix)",
    ),
]


#: A sliding pole: real, inside the unit circle.
Pole = Annotated[float, Strict(), Field(gt=-1, lt=1, allow_inf_nan=False)]


def _one_of(table: Any, points: str) -> None:
    times = points.replace("points", "times")
    given = (getattr(table, points) is not None, getattr(table, times) is not None)
    if given == (True, True):
        raise PydanticCustomError(
            "points_or_times",
            "@: give {points} (samples) or {times} (s), not both",
            {"points": points, "times": times},
        )
    if given == (False, False):
        raise PydanticCustomError(
            "points_or_times",
            "@: missing key {points} (samples) or {times} (s)",
            {"points": points, "times": times},
        )


def _either(*points: str) -> dict[str, Any]:
    """JSON Schema: each of ``points`` or its ``_times`` twin is required."""
    return {
        "allOf": [
            {"anyOf": [{"required": [p]}, {"required": [p.replace("points", "times")]}]}
            for p in points
        ]
    }


class PFCTable(BaseModel):
    """``[controller]`` of kind pfc."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, json_schema_extra=_either("coincidence_points")
    )
    kind: Literal["pfc"] = key("the controller: pfc or rpfc", default="pfc")
    coincidence_points: SamplePoints | None = key(*keys.COINCIDENCE_POINTS, default=None)
    coincidence_times: SecondPoints | None = key(
        "the coincidence points in seconds instead of coincidence_points (give one of the "
        "two), each a multiple of plant.dt",
        units="s",
        default=None,
    )
    time_constant: TimeConstant = key(*keys.TIME_CONSTANT)

    @pydantic.model_validator(mode="after")
    def _points_or_times(self) -> Any:
        _one_of(self, "coincidence_points")
        if isinstance(self, RPFCTable):
            _one_of(self, "sigma_coincidence_points")
        return self


class RPFCTable(PFCTable):
    """``[controller]`` of kind rpfc."""

    model_config = ConfigDict(
        extra="forbid",
        frozen=True,
        json_schema_extra=_either("coincidence_points", "sigma_coincidence_points"),
    )
    kind: Literal["rpfc"] = key(meaning="the controller: pfc or rpfc")  # type: ignore[assignment]
    switching_matrix: Switching = key(*keys.SWITCHING_MATRIX)
    sigma_coincidence_points: SamplePoints | None = key(
        *keys.SIGMA_COINCIDENCE_POINTS, default=None
    )
    sigma_coincidence_times: SecondPoints | None = key(
        "the sigma coincidence points in seconds instead of sigma_coincidence_points (give "
        "one of the two), each a multiple of plant.dt",
        units="s",
        default=None,
    )
    sigma_time_constant: TimeConstant = key(*keys.SIGMA_TIME_CONSTANT)
    sigma_reference: SigmaReference = key(*keys.SIGMA_REFERENCE, default="decay")


def _kind_tag(value: Any) -> str:
    if isinstance(value, dict):
        return str(value.get("kind", "pfc"))
    return "pfc"


#: Union tags that appear in error locations (left out of the dotted key).
DESIGN_TAGS = frozenset({"pfc", "rpfc", "matrix", "place", "lq"})


class SimulationTable(BaseModel):
    """``[simulation]``: the linear closed loop ``rpfc design`` and ``rpfc simulate`` fly.

    A step command and an optional input-matched step disturbance on the design model
    (:func:`rpfc.analysis.simulate_linear`).
    """

    model_config = _CONFIG
    duration: Number = key(meaning="simulated time", units="s", gt=0, allow_inf_nan=False)
    command: Annotated[list[Finite], Field(min_length=1)] = key(
        "step command, one value per output (one value: every output)",
        units="output units",
        factory=lambda: [1.0],
    )
    command_at: Finite = key("time of the command step", units="s", default=0.0, ge=0)
    disturbance: Annotated[list[Finite], Field(min_length=1)] = key(
        "input-matched step disturbance added to the plant input, one value per input "
        "(one value: every input)",
        units="input units",
        factory=lambda: [0.0],
    )
    disturbance_at: Finite = key("time of the disturbance step", units="s", default=0.0, ge=0)


class DesignFile(BaseModel):
    """A design file: ``[plant]``, ``[controller]`` and optionally ``[simulation]``."""

    model_config = ConfigDict(extra="forbid", frozen=True, title="Design")

    plant: Plant = key(meaning="the linear plant")
    controller: Annotated[
        Annotated[PFCTable, Tag("pfc")] | Annotated[RPFCTable, Tag("rpfc")],
        Discriminator(
            _kind_tag,
            custom_error_type="controller_kind",
            custom_error_message="@.kind must be one of 'pfc', 'rpfc'",
        ),
    ] = key(meaning="the controller and its parameters")
    simulation: SimulationTable | None = key(
        "a linear closed-loop simulation (step metrics in rpfc design, rpfc simulate)",
        default=None,
    )
