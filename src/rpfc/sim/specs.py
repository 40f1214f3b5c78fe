"""The scenario declaration: ``[simulation]``, ``[command]``, ``[disturbance]``,
``[mismatch]`` and the :class:`Scenario` that holds every section.

Each class is a frozen pydantic dataclass (see :mod:`rpfc.schema`): a scenario file, a
dictionary and a Python constructor are validated by the same declaration, and every
error is a :class:`~rpfc.ScenarioError` naming the dotted key. The sections
``[vehicle]`` (:mod:`rpfc.quadrotor.params`), ``[controller]`` (:mod:`rpfc.sim.loops`),
``[actuators]``, ``[sensors]``, ``[limits]`` (:mod:`rpfc.sim.conditions`) and ``[wind]``
(:mod:`rpfc.sim.wind`) are declared beside the code that uses them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, field, replace
from typing import Annotated, Any

import pydantic
from pydantic import Field

from rpfc.budget import check_flight
from rpfc.errors import ScenarioError
from rpfc.fields import Integer, Number, OneOf, Text, Vec3, declared, key
from rpfc.quadrotor.cascade import FlightControllerDesign
from rpfc.quadrotor.integrators import INTEGRATORS
from rpfc.quadrotor.limits import CascadeLimits
from rpfc.quadrotor.models import rotational_model, translational_model
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.sim.commands import AsPrintedCommand, Command, HoverCommand, PaperCommand, StepCommand
from rpfc.sim.conditions import ActuatorSpec, LimitsSpec, SensorSpec
from rpfc.sim.disturbances import (
    ConstantDisturbance,
    Disturbance,
    NoDisturbance,
    PeriodicDisturbance,
)
from rpfc.sim.kinds import COMMAND_KINDS, DISTURBANCE_KINDS, ENGINE_NAMES, FRAMES
from rpfc.sim.loops import ControllerSpec
from rpfc.sim.wind import WindSpec

__all__ = [
    "CommandSpec",
    "DisturbanceSpec",
    "MismatchSpec",
    "Scenario",
    "SimulationSettings",
]

#: The fitted w_d of the paper's periodic disturbance, rad/s (Table 1 prints 2 pi / 3;
#: see docs/readings.md).
PAPER_DISTURBANCE_FREQUENCY = 2.0 * math.pi / 10.0


@declared("simulation", ScenarioError)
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
    >>> SimulationSettings(dt=True)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: simulation.dt must be a number (s), got True
    """

    duration: Number = key(
        "flight length (samples k = 0 .. duration/dt)",
        "s",
        default=100.0,
        gt=0,
        allow_inf_nan=False,
    )
    dt: Number = key("control and integration period", "s", default=0.01, gt=0, allow_inf_nan=False)
    integrator: Annotated[str, OneOf(tuple(INTEGRATORS))] = key(
        "integrator of the plant between samples", default="rk4"
    )
    engine: Annotated[str, OneOf(ENGINE_NAMES)] = key(
        "flight engine: auto = compiled wherever supported, else python", default="auto"
    )

    @pydantic.model_validator(mode="after")
    def _whole_samples(self) -> Any:
        steps = self.duration / self.dt
        check_flight(steps + 1)
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            raise ValueError(f"duration ({self.duration}) must be a whole number of dt ({self.dt})")
        return self

    @property
    def samples(self) -> int:
        """Number of samples, ``duration / dt + 1``."""
        return round(self.duration / self.dt) + 1


@declared("command", ScenarioError)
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
    >>> import numpy as np
    >>> c = CommandSpec(kind="step", amplitude=(1.0, 0.0, -1.0), start=0.5)
    >>> type(c.build()).__name__, c.build()(np.array([0.0, 1.0])).tolist()
    ('StepCommand', [[0.0, 0.0, 0.0], [1.0, 0.0, -1.0]])
    >>> CommandSpec(kind="circle")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: command.kind must be one of 'paper', 'as-printed', 'hover', ...
    """

    kind: Annotated[str, OneOf(COMMAND_KINDS)] = key(
        "position command: paper (eq. 90 fitted), as-printed (eq. 90 as printed), hover, step",
        default="paper",
    )
    amplitude: Vec3 = key(
        "(c_x, c_y, c_z); for step the target position (NED)", "m", default=(2.5, 2.5, 2.0)
    )
    angular_frequency: Number = key(
        "w_c", "rad/s", default=2.0 * math.pi / 100.0, allow_inf_nan=False
    )
    start: Number = key("step time (step only)", "s", default=0.0, allow_inf_nan=False)

    def build(self) -> Command:
        """The command component."""
        if self.kind == "paper":
            return PaperCommand(self.amplitude, self.angular_frequency)
        if self.kind == "as-printed":
            return AsPrintedCommand(self.amplitude, self.angular_frequency)
        if self.kind == "hover":
            return HoverCommand()
        return StepCommand(self.amplitude, self.start)


@declared("disturbance", ScenarioError)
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
    >>> import numpy as np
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

    kind: Annotated[str, OneOf(DISTURBANCE_KINDS)] = key(
        "none, constant (Condition 2) or periodic (Condition 3: force cos, moment sin)",
        default="none",
    )
    force: Vec3 = key("F_d amplitude (in the frame below)", "N", default=(0.0, 0.0, 0.0))
    moment: Vec3 = key("M_d amplitude, body frame", "N m", default=(0.0, 0.0, 0.0))
    angular_frequency: Number = key(
        "w_d (periodic only)", "rad/s", default=PAPER_DISTURBANCE_FREQUENCY, allow_inf_nan=False
    )
    frame: Annotated[str, OneOf(FRAMES)] = key(
        "frame of the force: body (the paper) or inertial (e.g. a wind force)", default="body"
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
        (fx, fy, fz), (mx, my, mz) = self.force, self.moment
        return replace(
            self,
            force=(force * fx, force * fy, force * fz),
            moment=(moment * mx, moment * my, moment * mz),
        )


@declared("mismatch", ScenarioError)
class MismatchSpec:
    """Plant-vs-model mismatch: the simulated vehicle is ``vehicle`` with these scale
    factors applied, while the controllers, the attitude-command generator and the mixer
    keep using ``vehicle`` (a mismatch the controller does not know about).

    Attributes
    ----------
    mass, inertia, lift_coefficient, drag_coefficient, rotor_time_constant : float
        Dimensionless factors (1 = no mismatch); ``inertia`` scales all three moments.
    """

    mass: Number = key("factor on the plant's mass", "1", default=1.0, gt=0, allow_inf_nan=False)
    inertia: Number = key(
        "factor on the plant's three moments of inertia",
        "1",
        default=1.0,
        gt=0,
        allow_inf_nan=False,
    )
    lift_coefficient: Number = key(
        "factor on the plant's C_L", "1", default=1.0, gt=0, allow_inf_nan=False
    )
    drag_coefficient: Number = key(
        "factor on the plant's C_D", "1", default=1.0, gt=0, allow_inf_nan=False
    )
    rotor_time_constant: Number = key(
        "factor on the plant's T_Omega", "1", default=1.0, gt=0, allow_inf_nan=False
    )

    @property
    def is_identity(self) -> bool:
        """True when every factor is 1."""
        return all(v == 1.0 for v in asdict(self).values())


@declared("", ScenarioError)
class Scenario:
    """A complete flight: settings, vehicle, command, disturbance, controller.

    Examples
    --------
    >>> from rpfc.sim.presets import paper_scenario
    >>> s = paper_scenario("rpfc", 2)
    >>> s.controller.kind, s.disturbance.kind, s.simulation.samples
    ('rpfc', 'constant', 10001)
    """

    name: Text = key("the scenario's name (a file's stem when omitted)", default="custom")
    description: Text = key("one line on what the scenario flies", default="")
    condition: Annotated[Integer, Field(ge=1, le=3)] | None = key(
        "the paper's condition 1, 2 or 3, if any", default=None
    )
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

    @pydantic.model_validator(mode="after")
    def _budgets(self) -> Any:
        """Refuse, before any work, a delay line or turbulence over the memory budget."""
        dt = self.simulation.dt
        self.actuators.delay_steps(dt)
        self.wind.check_budget(self.simulation.samples, dt)
        return self

    @property
    def plant_vehicle(self) -> QuadrotorParams:
        """The simulated vehicle: ``vehicle`` with the mismatch factors applied."""
        if self.mismatch.is_identity:
            return self.vehicle
        return self.vehicle.scaled(**asdict(self.mismatch))

    @property
    def limited(self) -> bool:
        """True if a loop has input limits or the cascade limits act (``max_tilt``)."""
        c = self.controller
        return self.limits.max_tilt is not None or any(
            getattr(c, loop).input_limits is not None for loop in ("translational", "rotational")
        )

    def cascade_limits(self) -> CascadeLimits | None:
        """The cascade's limits (:mod:`rpfc.quadrotor.limits`), None without ``max_tilt``:
        the thrust stays within ``[thrust_min, thrust_max]`` of the rotors' full thrust
        ``4 C_L omega_max^2`` (and above their least ``4 C_L omega_min^2``), for the
        controller's vehicle."""
        lim, act = self.limits, self.actuators
        if lim.max_tilt is None:
            return None
        try:
            least = 4.0 * self.vehicle.lift_coefficient * act.omega_min**2
            full = 4.0 * self.vehicle.lift_coefficient * act.omega_max**2
        except OverflowError:  # a finite speed whose square is not (inf means no limit)
            raise ScenarioError(
                f"actuators.omega_max = {act.omega_max:g} rad/s (or omega_min) overflows the "
                "full thrust 4 C_L omega^2 of limits.max_tilt; give a real rotor speed"
            ) from None
        return CascadeLimits(
            max_tilt=math.radians(lim.max_tilt),
            min_thrust=max(least, lim.thrust_min * full),
            max_thrust=lim.thrust_max * full,
            omega_min=act.omega_min,
            omega_max=act.omega_max,
        )

    def flight_controller(self) -> FlightControllerDesign:
        """Design both loops on the linear models of this scenario's vehicle."""
        dt = self.simulation.dt
        kind = self.controller.kind
        weight = self.vehicle.mass * self.vehicle.gravity
        cascade = self.cascade_limits()
        on = cascade is not None
        return FlightControllerDesign(
            translational=self.controller.translational.design(
                translational_model(self.vehicle, dt), kind, "translational", weight, on
            ),
            rotational=self.controller.rotational.design(
                rotational_model(self.vehicle, dt), kind, "rotational", limited=on
            ),
            params=self.vehicle,
            limits=cascade,
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dictionary in the file schema (round-trips via
        :func:`~rpfc.load_scenario`): lists for vectors, no None values, the optional
        sections only where they differ from their defaults."""
        d: dict[str, Any] = {"name": self.name}
        if self.description:
            d["description"] = self.description
        if self.condition is not None:
            d["condition"] = self.condition
        for section in ("simulation", "vehicle", "command", "disturbance", "controller"):
            d[section] = _plain(asdict(getattr(self, section)))
        if not self.mismatch.is_identity:
            d["mismatch"] = asdict(self.mismatch)
        for section in ("actuators", "sensors", "limits"):
            value, default = getattr(self, section), type(getattr(self, section))()
            if value != default:
                d[section] = {k: v for k, v in asdict(value).items() if v != getattr(default, k)}
        if self.wind != WindSpec():
            d["wind"] = {k: v for k, v in _plain(asdict(self.wind)).items() if v != []}
        return d

    def replace(self, **changes: Any) -> Scenario:
        """A copy with top-level fields replaced (``dataclasses.replace``)."""
        return replace(self, **changes)


def _plain(v: Any) -> Any:
    """TOML-ready: tuples -> lists, None entries dropped (an omitted key)."""
    if isinstance(v, dict):
        return {k: _plain(e) for k, e in v.items() if e is not None}
    if isinstance(v, (tuple, list)):
        return [_plain(e) for e in v]
    return v
