"""Scenarios: TOML files (or dicts) validated into frozen dataclasses, and the paper presets.

Schema (every key optional; defaults are the paper's Tables 1-4, fitted readings)::

    name = "..."                 description = "..."        condition = 1 | 2 | 3 (optional)
    [simulation]  duration (s), dt (s), integrator ("rk4" | "euler"),
                  engine ("auto" | "compiled" | "python")
    [vehicle]     mass, arm_length, inertia (3), lift_coefficient, drag_coefficient,
                  rotor_time_constant, gravity
    [command]     kind ("paper" | "as-printed" | "hover" | "step"), amplitude (3, m),
                  angular_frequency (rad/s), start (s, step only)
    [disturbance] kind ("none" | "constant" | "periodic"), force (3, N, body),
                  moment (3, N m, body), angular_frequency (rad/s),
                  frame ("body" | "inertial": frame of the force)
    [mismatch]    mass, inertia, lift_coefficient, drag_coefficient, rotor_time_constant:
                  scale factors of the simulated plant the controllers do not know about
    [actuators] [sensors] [limits] [wind]   see :mod:`rpfc.sim.conditions`
    [controller]  kind ("pfc" | "rpfc")
    [controller.translational] / [controller.rotational]
                  coincidence_points, time_constant, switching_matrix,
                  sigma_coincidence_points, sigma_time_constant, sigma_reference

An unknown key, a wrong type or a wrong shape raises :class:`~rpfc.ScenarioError`
naming the key and the allowed values.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, cast

import numpy as np

from rpfc.control.hypersurface import paper_switching_matrix
from rpfc.control.law import LoopDesign
from rpfc.control.pfc import design_pfc
from rpfc.control.rpfc import SIGMA_REFERENCES, design_rpfc
from rpfc.errors import DesignError, ScenarioError
from rpfc.io import read_toml
from rpfc.linear import DiscreteModel
from rpfc.quadrotor.cascade import FlightControllerDesign
from rpfc.quadrotor.integrators import INTEGRATORS
from rpfc.quadrotor.models import rotational_model, translational_model
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.sim.commands import AsPrintedCommand, Command, HoverCommand, PaperCommand, StepCommand
from rpfc.sim.conditions import ActuatorSpec, LimitsSpec, SensorSpec, parse_simple
from rpfc.sim.disturbances import (
    ConstantDisturbance,
    Disturbance,
    NoDisturbance,
    PeriodicDisturbance,
)
from rpfc.sim.wind import Gust, WindSpec

__all__ = [
    "PAPER_VARIANTS",
    "CommandSpec",
    "ControllerSpec",
    "DisturbanceSpec",
    "LoopSettings",
    "MismatchSpec",
    "Scenario",
    "SimulationSettings",
    "load_scenario",
    "paper_scenario",
    "scenario_to_toml",
]

Vec3 = tuple[float, float, float]

COMMAND_KINDS = ("paper", "as-printed", "hover", "step")
DISTURBANCE_KINDS = ("none", "constant", "periodic")
FRAMES = ("body", "inertial")
ENGINE_NAMES = ("auto", "compiled", "python")
CONTROLLER_KINDS: tuple[str, ...] = ("pfc", "rpfc", "mpc", "pid", "ismc", "ismc-bl")

#: Paper-scenario variants: the fitted reading, and the printed Table 1/4 and eq. 90.
PAPER_VARIANTS = ("paper", "as-printed-disturbance", "as-printed-command", "as-printed")

# Table 1 disturbance magnitudes and the fitted frequency (SPEC.md §7).
PAPER_FORCE = 0.5  # N per axis
PAPER_MOMENT = 0.07  # N m per axis
PAPER_DISTURBANCE_FREQUENCY = 2.0 * math.pi / 10.0  # rad/s (fitted; Table 1 prints 2 pi / 3)
PRINTED_DISTURBANCE_FREQUENCY = 2.0 * math.pi / 3.0


# ----------------------------------------------------------------------------- dataclasses


@dataclass(frozen=True)
class SimulationSettings:
    """Time grid and integrator.

    Attributes
    ----------
    duration : float
        Flight length, s (samples ``k = 0 .. duration/dt``; 100 s -> 10,001 samples).
    dt : float
        Control and integration period, s.
    integrator : str
        "rk4" (default) or "euler".
    engine : str
        "auto" (compiled wherever supported), "compiled" or "python".

    Examples
    --------
    >>> SimulationSettings(duration=0.5).samples
    51
    >>> SimulationSettings(duration=0.505)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: simulation.duration (0.505) must be a whole number of dt (0.01)
    """

    duration: float = 100.0
    dt: float = 0.01
    integrator: str = "rk4"
    engine: str = "auto"

    def __post_init__(self) -> None:
        for key in ("duration", "dt"):
            v = getattr(self, key)
            if not math.isfinite(v) or v <= 0:
                raise ScenarioError(f"simulation.{key} must be positive (s), got {v!r}")
        if self.integrator not in INTEGRATORS:
            raise ScenarioError(
                f"simulation.integrator must be one of {', '.join(map(repr, INTEGRATORS))}, "
                f"got {self.integrator!r}"
            )
        if self.engine not in ENGINE_NAMES:
            raise ScenarioError(
                f"simulation.engine must be one of {', '.join(map(repr, ENGINE_NAMES))}, "
                f"got {self.engine!r}"
            )
        steps = self.duration / self.dt
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            raise ScenarioError(
                f"simulation.duration ({self.duration}) must be a whole number of dt ({self.dt})"
            )

    @property
    def samples(self) -> int:
        """Number of samples, ``duration / dt + 1``."""
        return round(self.duration / self.dt) + 1


@dataclass(frozen=True)
class CommandSpec:
    """Position command.

    Attributes
    ----------
    kind : str
        "paper" (eq. 90 fitted), "as-printed" (eq. 90 as printed), "hover", "step".
    amplitude : tuple of 3 float
        (c_x, c_y, c_z), m; for "step" the target position (NED); ignored by
        "hover", which holds the start position (the origin).
    angular_frequency : float
        w_c, rad/s.
    start : float
        Step time, s ("step" only).

    Examples
    --------
    >>> c = CommandSpec(kind="step", amplitude=(1.0, 0.0, -1.0), start=0.5)
    >>> type(c.build()).__name__, c.build()(np.array([0.0, 1.0])).tolist()
    ('StepCommand', [[0.0, 0.0, 0.0], [1.0, 0.0, -1.0]])
    >>> CommandSpec(kind="circle")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: command.kind must be one of 'paper', 'as-printed', 'hover', ...
    """

    kind: str = "paper"
    amplitude: Vec3 = (2.5, 2.5, 2.0)
    angular_frequency: float = 2.0 * math.pi / 100.0
    start: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in COMMAND_KINDS:
            raise ScenarioError(
                f"command.kind must be one of {', '.join(map(repr, COMMAND_KINDS))}, "
                f"got {self.kind!r}"
            )

    def build(self) -> Command:
        """The command component."""
        if self.kind == "paper":
            return PaperCommand(self.amplitude, self.angular_frequency)
        if self.kind == "as-printed":
            return AsPrintedCommand(self.amplitude, self.angular_frequency)
        if self.kind == "hover":
            return HoverCommand()
        return StepCommand(self.amplitude, self.start)


@dataclass(frozen=True)
class DisturbanceSpec:
    """Body-frame disturbance.

    Attributes
    ----------
    kind : str
        "none", "constant" (Condition 2) or "periodic" (Condition 3: force cos, moment sin).
    force : tuple of 3 float
        F_d amplitude, N, body frame.
    moment : tuple of 3 float
        M_d amplitude, N m, body frame.
    angular_frequency : float
        w_d, rad/s ("periodic" only).
    frame : str
        Frame of the force: "body" (the paper) or "inertial" (e.g. a wind force).
        The moment is always in the body frame.

    Examples
    --------
    >>> d = DisturbanceSpec("constant", force=(0.5, -0.5, 0.5), moment=(0.07, 0.07, -0.07))
    >>> d.scaled(force=2.0).force, d.scaled(force=2.0).moment
    ((1.0, -1.0, 1.0), (0.07, 0.07, -0.07))
    >>> f, m = d.build()(np.zeros(2))
    >>> f.shape, m[0].tolist()
    ((2, 3), [0.07, 0.07, -0.07])
    >>> DisturbanceSpec(frame="earth")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: disturbance.frame must be one of 'body', 'inertial', got 'earth'
    """

    kind: str = "none"
    force: Vec3 = (0.0, 0.0, 0.0)
    moment: Vec3 = (0.0, 0.0, 0.0)
    angular_frequency: float = PAPER_DISTURBANCE_FREQUENCY
    frame: str = "body"

    def __post_init__(self) -> None:
        if self.kind not in DISTURBANCE_KINDS:
            raise ScenarioError(
                f"disturbance.kind must be one of {', '.join(map(repr, DISTURBANCE_KINDS))}, "
                f"got {self.kind!r}"
            )
        if self.frame not in FRAMES:
            raise ScenarioError(
                f"disturbance.frame must be one of {', '.join(map(repr, FRAMES))}, "
                f"got {self.frame!r}"
            )

    def build(self) -> Disturbance:
        """The disturbance component."""
        if self.kind == "none":
            return NoDisturbance()
        if self.kind == "constant":
            return ConstantDisturbance(self.force, self.moment, self.frame)
        return PeriodicDisturbance(self.force, self.moment, self.angular_frequency, self.frame)

    def scaled(self, force: float = 1.0, moment: float = 1.0) -> DisturbanceSpec:
        """A copy with the force and moment amplitudes multiplied by factors."""
        return replace(self, force=cast(Vec3, tuple(force * v for v in self.force)),
                       moment=cast(Vec3, tuple(moment * v for v in self.moment)))


@dataclass(frozen=True)
class MismatchSpec:
    """Plant-vs-model mismatch: the simulated vehicle is ``vehicle`` with these scale
    factors applied, while the controllers, the attitude-command generator and the mixer
    keep using ``vehicle`` (a mismatch the controller does not know about).

    Attributes
    ----------
    mass, inertia, lift_coefficient, drag_coefficient, rotor_time_constant : float
        Dimensionless factors (1 = no mismatch); ``inertia`` scales all three moments.
    """

    mass: float = 1.0
    inertia: float = 1.0
    lift_coefficient: float = 1.0
    drag_coefficient: float = 1.0
    rotor_time_constant: float = 1.0

    def __post_init__(self) -> None:
        for key, v in asdict(self).items():
            if not math.isfinite(v) or v <= 0:
                raise ScenarioError(f"mismatch.{key} must be a positive factor, got {v!r}")

    @property
    def is_identity(self) -> bool:
        """True when every factor is 1."""
        return all(v == 1.0 for v in asdict(self).values())


@dataclass(frozen=True)
class LoopSettings:
    """Parameters of one loop's PFC/RPFC (Tables 2-3).

    Attributes
    ----------
    coincidence_points : tuple of int
        Samples.
    time_constant : float
        T, s.
    switching_matrix : tuple of tuples
        S (3 x 6), RPFC only.
    sigma_coincidence_points : tuple of int
        RPFC only.
    sigma_time_constant : float
        T_sigma, s, RPFC only.
    sigma_reference : str
        "decay", "printed" or "zero" (fitted paper preset).
    kind : str
        This loop's controller ("" = the ``[controller] kind``): "pfc", "rpfc", "mpc",
        "pid", "ismc" (sign reaching law) or "ismc-bl" (boundary layer).
    horizon : int
        MPC horizon N, steps.
    input_bound : float
        MPC and PID symmetric input bound |u_i| <= bound (inf: none), in the loop's input
        units (N for the translational loop, N m for the rotational loop).
    input_weight : float
        MPC R = input_weight I (0: tuned to the PFC speed, see :mod:`rpfc.baselines.mpc`).
    switching_gain : float
        ISMC eps, sigma units per s.
    boundary_layer : float
        ISMC "ismc-bl" phi, sigma units.
    reaching_rate : float
        ISMC q, 1/s (0: 1 / sigma_time_constant).

    Examples
    --------
    The scenario's controller kind designs the loop unless the loop names its own:

    >>> loop = LoopSettings.paper_translational()
    >>> model = translational_model(QuadrotorParams(), 0.01)
    >>> d = loop.design(model, "rpfc", "translational")
    >>> type(d).__name__, d.Ksigma.shape, d.pfc.coincidence_points
    ('RPFCDesign', (3, 3), (80, 90, 150))
    >>> type(replace(loop, kind="pid").design(model, "rpfc", "translational")).__name__
    'PIDDesign'
    >>> LoopSettings((80, 90, 150), -1.0).design(model, "pfc", "translational")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: controller.translational: time_constant must be a positive ...
    """

    coincidence_points: tuple[int, ...]
    time_constant: float
    switching_matrix: tuple[tuple[float, ...], ...] = field(
        default_factory=lambda: tuple(map(tuple, paper_switching_matrix().tolist()))
    )
    sigma_coincidence_points: tuple[int, ...] = (100, 110, 200)
    sigma_time_constant: float = 0.5
    sigma_reference: str = "zero"
    kind: str = ""
    horizon: int = 20
    input_bound: float = math.inf
    input_weight: float = 0.0
    switching_gain: float = 20.0
    boundary_layer: float = 0.05
    reaching_rate: float = 0.0

    def __post_init__(self) -> None:
        if self.sigma_reference not in SIGMA_REFERENCES:
            raise ScenarioError(
                "sigma_reference must be one of "
                f"{', '.join(map(repr, SIGMA_REFERENCES))}, got {self.sigma_reference!r}"
            )
        if self.kind not in ("", *CONTROLLER_KINDS):
            raise ScenarioError(
                f"loop kind must be one of {', '.join(map(repr, CONTROLLER_KINDS))}, "
                f"got {self.kind!r}")

    @classmethod
    def paper_translational(cls) -> LoopSettings:
        """Table 2 (and the baselines' settings for this loop: |f_u,i| <= 0.5 M g, which
        keeps the thrust pointing up, and eps = 2 for ISMC)."""
        return cls((80, 90, 150), 0.2, sigma_coincidence_points=(100, 110, 200),
                   sigma_time_constant=0.5, input_bound=0.5 * 0.5 * 9.80665,
                   switching_gain=2.0)

    @classmethod
    def paper_rotational(cls) -> LoopSettings:
        """Table 3 (and the baselines' settings for this loop: ISMC eps = 100, so that
        eps dt exceeds the paper's matched moment disturbance |S B d| = 0.875, and a
        boundary layer of twice eps dt)."""
        return cls((15, 20, 100), 0.05, sigma_coincidence_points=(15, 20, 100),
                   sigma_time_constant=0.2, switching_gain=100.0, boundary_layer=2.0)

    def design(self, model: DiscreteModel, kind: str, loop: str) -> LoopDesign:
        """Design this loop's controller on ``model``; errors name the loop.

        ``kind`` is the scenario's controller kind; this loop's own ``kind`` wins.
        """
        kind = self.kind or kind
        try:
            if kind == "rpfc":
                return design_rpfc(
                    model, self.coincidence_points, self.time_constant,
                    np.asarray(self.switching_matrix, dtype=float),
                    self.sigma_coincidence_points, self.sigma_time_constant,
                    self.sigma_reference,
                )
            pfc = design_pfc(model, self.coincidence_points, self.time_constant)
            if kind == "pfc":
                return pfc
            from rpfc import baselines

            if kind == "mpc":
                return baselines.design_mpc(
                    model, self.horizon, R=self.input_weight if self.input_weight > 0 else None,
                    u_min=-self.input_bound, u_max=self.input_bound, like=pfc)
            if kind == "pid":
                return baselines.design_pid(model, like=pfc, u_min=-self.input_bound,
                                            u_max=self.input_bound)
            rate = self.reaching_rate if self.reaching_rate > 0 else 1 / self.sigma_time_constant
            return baselines.design_ismc(
                pfc, np.asarray(self.switching_matrix, dtype=float), rate, self.switching_gain,
                self.boundary_layer if kind == "ismc-bl" else None)
        except DesignError as exc:
            raise ScenarioError(f"controller.{loop}: {exc}") from exc


@dataclass(frozen=True)
class ControllerSpec:
    """Controller kind and the two loops' settings.

    Examples
    --------
    The loops default to the paper's Tables 2 and 3:

    >>> c = ControllerSpec(kind="pfc")
    >>> c.translational.coincidence_points, c.rotational.time_constant
    ((80, 90, 150), 0.05)
    >>> ControllerSpec(kind="lqr")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: controller.kind must be one of 'pfc', 'rpfc', ..., got 'lqr'
    """

    kind: str = "rpfc"
    translational: LoopSettings = field(default_factory=LoopSettings.paper_translational)
    rotational: LoopSettings = field(default_factory=LoopSettings.paper_rotational)

    def __post_init__(self) -> None:
        if self.kind not in CONTROLLER_KINDS:
            raise ScenarioError(
                f"controller.kind must be one of {', '.join(map(repr, CONTROLLER_KINDS))}, "
                f"got {self.kind!r}"
            )


@dataclass(frozen=True)
class Scenario:
    """A complete flight: settings, vehicle, command, disturbance, controller.

    Examples
    --------
    >>> s = paper_scenario("rpfc", 2)
    >>> s.controller.kind, s.disturbance.kind, s.simulation.samples
    ('rpfc', 'constant', 10001)
    """

    name: str = "custom"
    description: str = ""
    condition: int | None = None
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    vehicle: QuadrotorParams = field(default_factory=QuadrotorParams)
    command: CommandSpec = field(default_factory=CommandSpec)
    disturbance: DisturbanceSpec = field(default_factory=DisturbanceSpec)
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    mismatch: MismatchSpec = field(default_factory=MismatchSpec)
    actuators: ActuatorSpec = field(default_factory=ActuatorSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    limits: LimitsSpec = field(default_factory=LimitsSpec)
    wind: WindSpec = field(default_factory=WindSpec)

    @property
    def plant_vehicle(self) -> QuadrotorParams:
        """The simulated vehicle: ``vehicle`` with the mismatch factors applied."""
        if self.mismatch.is_identity:
            return self.vehicle
        return self.vehicle.scaled(**asdict(self.mismatch))

    def flight_controller(self) -> FlightControllerDesign:
        """Design both loops on the linear models of this scenario's vehicle."""
        dt = self.simulation.dt
        kind = self.controller.kind
        return FlightControllerDesign(
            translational=self.controller.translational.design(
                translational_model(self.vehicle, dt), kind, "translational"),
            rotational=self.controller.rotational.design(
                rotational_model(self.vehicle, dt), kind, "rotational"),
            params=self.vehicle,
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dictionary in the TOML schema (round-trips via :func:`load_scenario`)."""
        d: dict[str, Any] = {"name": self.name}
        if self.description:
            d["description"] = self.description
        if self.condition is not None:
            d["condition"] = self.condition
        d["simulation"] = asdict(self.simulation)
        d["vehicle"] = self.vehicle.to_dict()
        d["command"] = _lists(asdict(self.command))
        d["disturbance"] = _lists(asdict(self.disturbance))
        d["controller"] = {
            "kind": self.controller.kind,
            "translational": _lists(asdict(self.controller.translational)),
            "rotational": _lists(asdict(self.controller.rotational)),
        }
        if not self.mismatch.is_identity:
            d["mismatch"] = asdict(self.mismatch)
        for key, default in (("actuators", ActuatorSpec()), ("sensors", SensorSpec()),
                             ("limits", LimitsSpec())):
            value = getattr(self, key)
            if value != default:
                d[key] = {k: v for k, v in asdict(value).items()
                          if v != getattr(default, k)}
        if self.wind != WindSpec():
            w = _lists(asdict(self.wind))
            w["gusts"] = [_lists(asdict(g)) for g in self.wind.gusts]
            if not w["gusts"]:
                del w["gusts"]
            d["wind"] = w
        return d

    def replace(self, **changes: Any) -> Scenario:
        """A copy with top-level fields replaced (``dataclasses.replace``)."""
        return replace(self, **changes)


def _lists(d: dict[str, Any]) -> dict[str, Any]:
    def conv(v: Any) -> Any:
        if isinstance(v, tuple):
            return [conv(e) for e in v]
        return v

    return {k: conv(v) for k, v in d.items()}


# ----------------------------------------------------------------------------- validation


def _check_keys(table: Any, allowed: tuple[str, ...], where: str) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise ScenarioError(f"[{where}] must be a table, got {type(table).__name__}")
    extra = sorted(set(table) - set(allowed))
    if extra:
        raise ScenarioError(
            f"unknown key {where + '.' if where != 'top level' else ''}{extra[0]!s}; "
            f"allowed keys in [{where}]: {', '.join(allowed)}"
        )
    return table


def _number(v: Any, key: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ScenarioError(f"{key} must be a number, got {v!r}")
    return float(v)


def _int(v: Any, key: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ScenarioError(f"{key} must be an integer, got {v!r}")
    return int(v)


def _string(v: Any, key: str, allowed: tuple[str, ...] | None = None) -> str:
    if not isinstance(v, str):
        raise ScenarioError(f"{key} must be a string, got {v!r}")
    if allowed is not None and v not in allowed:
        raise ScenarioError(f"{key} must be one of {', '.join(map(repr, allowed))}, got {v!r}")
    return v


def _vector(v: Any, key: str, size: int | None = 3) -> tuple[float, ...]:
    if not isinstance(v, (list, tuple)):
        raise ScenarioError(f"{key} must be a list of {size or 'some'} numbers, got {v!r}")
    if size is not None and len(v) != size:
        raise ScenarioError(f"{key} must have {size} entries, got {len(v)}")
    return tuple(_number(e, f"{key}[{i}]") for i, e in enumerate(v))


def _vector3(v: Any, key: str) -> tuple[float, float, float]:
    x, y, z = _vector(v, key, 3)
    return x, y, z


def _int_vector(v: Any, key: str) -> tuple[int, ...]:
    if not isinstance(v, (list, tuple)) or not v:
        raise ScenarioError(f"{key} must be a non-empty list of integers, got {v!r}")
    return tuple(_int(e, f"{key}[{i}]") for i, e in enumerate(v))


def _matrix(v: Any, key: str, shape: tuple[int, int]) -> tuple[tuple[float, ...], ...]:
    if not isinstance(v, (list, tuple)) or len(v) != shape[0]:
        raise ScenarioError(f"{key} must be a {shape[0]} x {shape[1]} matrix (list of rows)")
    return tuple(_vector(row, f"{key}[{i}]", shape[1]) for i, row in enumerate(v))


def _parse_loop(table: Any, where: str, base: LoopSettings) -> LoopSettings:
    allowed = tuple(LoopSettings.__dataclass_fields__)
    t = _check_keys(table, allowed, where)
    kw: dict[str, Any] = {}
    for key, v in t.items():
        full = f"{where}.{key}"
        if key in ("coincidence_points", "sigma_coincidence_points"):
            kw[key] = _int_vector(v, full)
        elif key in ("time_constant", "sigma_time_constant"):
            kw[key] = _number(v, full)
        elif key == "switching_matrix":
            kw[key] = _matrix(v, full, (3, 6))
        elif key == "sigma_reference":
            kw[key] = _string(v, full, SIGMA_REFERENCES)
        elif key == "kind":
            kw[key] = _string(v, full, ("", *CONTROLLER_KINDS))
        elif key == "horizon":
            kw[key] = _int(v, full)
            if kw[key] < 1:
                raise ScenarioError(f"{full} must be a positive integer, got {v!r}")
        else:  # input_bound, input_weight, switching_gain, boundary_layer, reaching_rate
            kw[key] = _number(v, full)
            if not kw[key] >= 0:
                raise ScenarioError(f"{full} must be >= 0, got {v!r}")
    return replace(base, **kw)


TURBULENCE = ("none", "light", "moderate", "severe", "custom")


def _parse_wind(table: Any) -> WindSpec:
    t = _check_keys(table, tuple(WindSpec.__dataclass_fields__), "wind")
    kw: dict[str, Any] = {}
    for key, v in t.items():
        full = f"wind.{key}"
        if key == "steady":
            kw[key] = _vector(v, full)
        elif key == "turbulence":
            kw[key] = _string(v, full, TURBULENCE)
        elif key == "seed":
            kw[key] = _int(v, full)
        elif key == "gusts":
            if not isinstance(v, list):
                raise ScenarioError("wind.gusts must be a list of {start, length, amplitude}")
            gusts = []
            for i, g in enumerate(v):
                gt = _check_keys(g, ("start", "length", "amplitude"), f"wind.gusts[{i}]")
                try:
                    gusts.append(Gust(_number(gt["start"], f"wind.gusts[{i}].start"),
                                      _number(gt["length"], f"wind.gusts[{i}].length"),
                                      _vector3(gt["amplitude"], f"wind.gusts[{i}].amplitude")))
                except KeyError as exc:
                    raise ScenarioError(f"wind.gusts[{i}] is missing {exc.args[0]!r}") from exc
                if gusts[-1].length <= 0:
                    raise ScenarioError(f"wind.gusts[{i}].length must be positive")
            kw[key] = tuple(gusts)
        else:
            kw[key] = _number(v, full)
    spec = WindSpec(**kw)
    if spec.turbulence != "none" and spec.airspeed <= 0:
        raise ScenarioError("wind.airspeed must be positive for turbulence")
    if spec.turbulence == "custom" and spec.w20 <= 0:
        raise ScenarioError("wind.w20 must be positive for turbulence = 'custom'")
    return spec


def _parse(data: dict[str, Any]) -> Scenario:
    top = ("name", "description", "condition", "simulation", "vehicle", "command",
           "disturbance", "controller", "mismatch", "actuators", "sensors", "limits", "wind")
    _check_keys(data, top, "top level")
    kw: dict[str, Any] = {}
    if "name" in data:
        kw["name"] = _string(data["name"], "name")
    if "description" in data:
        kw["description"] = _string(data["description"], "description")
    if "condition" in data:
        kw["condition"] = _int(data["condition"], "condition")

    if "simulation" in data:
        t = _check_keys(data["simulation"], ("duration", "dt", "integrator", "engine"),
                        "simulation")
        skw: dict[str, Any] = {}
        for key in ("duration", "dt"):
            if key in t:
                skw[key] = _number(t[key], f"simulation.{key}")
        if "integrator" in t:
            skw["integrator"] = _string(t["integrator"], "simulation.integrator",
                                        tuple(INTEGRATORS))
        if "engine" in t:
            skw["engine"] = _string(t["engine"], "simulation.engine", ENGINE_NAMES)
        kw["simulation"] = SimulationSettings(**skw)

    if "vehicle" in data:
        fields = tuple(QuadrotorParams.__dataclass_fields__)
        t = _check_keys(data["vehicle"], fields, "vehicle")
        vkw: dict[str, Any] = {}
        for key, v in t.items():
            vkw[key] = _vector(v, "vehicle.inertia") if key == "inertia" else _number(
                v, f"vehicle.{key}")
        kw["vehicle"] = QuadrotorParams(**vkw)

    if "command" in data:
        t = _check_keys(data["command"], ("kind", "amplitude", "angular_frequency", "start"),
                        "command")
        ckw: dict[str, Any] = {}
        if "kind" in t:
            ckw["kind"] = _string(t["kind"], "command.kind", COMMAND_KINDS)
        if "amplitude" in t:
            ckw["amplitude"] = _vector(t["amplitude"], "command.amplitude")
        for key in ("angular_frequency", "start"):
            if key in t:
                ckw[key] = _number(t[key], f"command.{key}")
        kw["command"] = CommandSpec(**ckw)

    if "disturbance" in data:
        t = _check_keys(data["disturbance"],
                        ("kind", "force", "moment", "angular_frequency", "frame"), "disturbance")
        dkw: dict[str, Any] = {}
        if "kind" in t:
            dkw["kind"] = _string(t["kind"], "disturbance.kind", DISTURBANCE_KINDS)
        for key in ("force", "moment"):
            if key in t:
                dkw[key] = _vector(t[key], f"disturbance.{key}")
        if "angular_frequency" in t:
            dkw["angular_frequency"] = _number(t["angular_frequency"],
                                               "disturbance.angular_frequency")
        if "frame" in t:
            dkw["frame"] = _string(t["frame"], "disturbance.frame", FRAMES)
        kw["disturbance"] = DisturbanceSpec(**dkw)

    for key, cls in (("actuators", ActuatorSpec), ("sensors", SensorSpec),
                     ("limits", LimitsSpec)):
        if key in data:
            kw[key] = parse_simple(cls, data[key], key, _check_keys, _number, _int)
    if "wind" in data:
        kw["wind"] = _parse_wind(data["wind"])

    if "mismatch" in data:
        fields = tuple(MismatchSpec.__dataclass_fields__)
        t = _check_keys(data["mismatch"], fields, "mismatch")
        kw["mismatch"] = MismatchSpec(**{k: _number(v, f"mismatch.{k}") for k, v in t.items()})

    if "controller" in data:
        t = _check_keys(data["controller"], ("kind", "translational", "rotational"), "controller")
        ctl = ControllerSpec()
        ckw2: dict[str, Any] = {}
        if "kind" in t:
            ckw2["kind"] = _string(t["kind"], "controller.kind", CONTROLLER_KINDS)
        if "translational" in t:
            ckw2["translational"] = _parse_loop(t["translational"], "controller.translational",
                                                ctl.translational)
        if "rotational" in t:
            ckw2["rotational"] = _parse_loop(t["rotational"], "controller.rotational",
                                             ctl.rotational)
        kw["controller"] = ControllerSpec(**ckw2)
    return Scenario(**kw)


def load_scenario(source: str | Path | dict[str, Any] | Scenario) -> Scenario:
    """Load and validate a scenario from a TOML file, a dictionary or a Scenario.

    Parameters
    ----------
    source : path, dict or Scenario

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Unknown key, wrong type or shape (naming the key), unreadable file.

    Examples
    --------
    >>> s = load_scenario({"controller": {"kind": "pfc"}, "disturbance": {"kind": "constant",
    ...                    "force": [0.5, -0.5, 0.5], "moment": [0.07, 0.07, -0.07]}})
    >>> s.controller.kind, s.disturbance.force
    ('pfc', (0.5, -0.5, 0.5))
    >>> load_scenario({"simulation": {"step": 1}})
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: unknown key simulation.step; allowed keys in [simulation]:
    duration, dt, integrator, engine
    """
    if isinstance(source, Scenario):
        return source
    if isinstance(source, dict):
        return _parse(source)
    path = Path(source)
    data = read_toml(path, ScenarioError, "scenario")
    scenario = _parse(data)
    if scenario.name == "custom":
        scenario = replace(scenario, name=path.stem)
    return scenario


def paper_scenario(controller: str, condition: int, variant: str = "paper") -> Scenario:
    """One of the paper's six flights (Tables 1-4), or an "as printed" variant.

    Parameters
    ----------
    controller : {"pfc", "rpfc"}
    condition : {1, 2, 3}
        1 nominal, 2 constant, 3 periodic disturbance (Table 4).
    variant : str, optional
        "paper" — the fitted reading that reproduces Tables 5-6 (SPEC.md §7);
        "as-printed-disturbance" — Table 1/4 as printed (all components positive,
        w_d = 2 pi / 3); "as-printed-command" — eq. 90 as printed (diverges);
        "as-printed" — both.

    Returns
    -------
    Scenario

    Examples
    --------
    >>> paper_scenario("pfc", 3).disturbance.moment
    (0.07, 0.07, -0.07)
    """
    if controller not in CONTROLLER_KINDS:
        raise ScenarioError(f"controller must be 'pfc' or 'rpfc', got {controller!r}")
    if condition not in (1, 2, 3):
        raise ScenarioError(f"condition must be 1, 2 or 3, got {condition!r}")
    if variant not in PAPER_VARIANTS:
        raise ScenarioError(
            f"variant must be one of {', '.join(map(repr, PAPER_VARIANTS))}, got {variant!r}"
        )
    printed_dist = variant in ("as-printed-disturbance", "as-printed")
    printed_cmd = variant in ("as-printed-command", "as-printed")
    f, mo = PAPER_FORCE, PAPER_MOMENT
    if printed_dist:
        force, moment, wd = (f, f, f), (mo, mo, mo), PRINTED_DISTURBANCE_FREQUENCY
    else:
        force, moment, wd = (f, -f, f), (mo, mo, -mo), PAPER_DISTURBANCE_FREQUENCY
    kind = {1: "none", 2: "constant", 3: "periodic"}[condition]
    disturbance = (DisturbanceSpec() if condition == 1
                   else DisturbanceSpec(kind, force, moment, wd))
    titles = {1: "nominal", 2: "constant disturbance", 3: "periodic disturbance"}
    suffix = "" if variant == "paper" else f"-{variant}"
    return Scenario(
        name=f"paper-{controller}-condition{condition}{suffix}",
        description=f"Masuda & Uchiyama (2025), {controller.upper()}, Condition {condition} "
        f"({titles[condition]}){'' if variant == 'paper' else ', ' + variant}",
        condition=condition,
        command=CommandSpec(kind="as-printed" if printed_cmd else "paper"),
        disturbance=disturbance,
        controller=ControllerSpec(kind=controller),
    )


# ----------------------------------------------------------------------------- TOML output


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(e) for e in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(e)}" for k, e in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def scenario_to_toml(scenario: Scenario) -> str:
    """The scenario as TOML text (round-trips via :func:`load_scenario`).

    Examples
    --------
    >>> import tomllib
    >>> text = scenario_to_toml(paper_scenario("pfc", 1))
    >>> load_scenario(tomllib.loads(text)) == paper_scenario("pfc", 1)
    True
    """
    d = scenario.to_dict()
    lines: list[str] = []

    def emit(table: dict[str, Any], prefix: str) -> None:
        scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
        subs = {k: v for k, v in table.items() if isinstance(v, dict)}
        if prefix and scalars:
            lines.append(f"\n[{prefix}]")
        for k, v in scalars.items():
            lines.append(f"{k} = {_toml_value(v)}")
        for k, v in subs.items():
            emit(v, f"{prefix}.{k}" if prefix else k)

    emit(d, "")
    return "\n".join(lines).lstrip("\n") + "\n"
