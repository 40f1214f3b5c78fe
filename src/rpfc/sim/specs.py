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
from dataclasses import asdict, field, fields, replace
from typing import TYPE_CHECKING, Annotated, Any, Self

if TYPE_CHECKING:
    from rpfc.quadrotor.cascade import FlightControllerDesign

import pydantic
from pydantic import Field

from rpfc.budget import check_flight
from rpfc.errors import ScenarioError
from rpfc.fields import Integer, Number, OneOf, Text, declared, key
from rpfc.quadrotor.integrators import INTEGRATORS
from rpfc.quadrotor.limits import CascadeLimits
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.sim.conditions import ActuatorSpec, LimitsSpec, SensorSpec
from rpfc.sim.criteria import CriteriaSpec
from rpfc.sim.disturbances import PAPER_DISTURBANCE_FREQUENCY
from rpfc.sim.kinds import ENGINE_NAMES
from rpfc.sim.loops import ControllerSpec, LoopSettings, UserLoop
from rpfc.sim.sections import (
    CommandField,
    CommandSpec,
    DisturbanceField,
    DisturbanceSpec,
)
from rpfc.sim.user import UserCommand, UserDisturbance
from rpfc.sim.wind import WindSpec
from rpfc.sim.xframe import check_scenario, xframe_flight_controller

__all__ = [
    "NOT_FLOWN",
    "PAPER_DISTURBANCE_FREQUENCY",
    "CommandSpec",
    "DisturbanceSpec",
    "MismatchSpec",
    "Scenario",
    "SimulationSettings",
    "UserCommand",
    "UserDisturbance",
]

#: The declared keys that do not change a flight's record, and why (every other key
#: does, for the kinds that read it: :data:`~rpfc.sim.commands.COMMAND_KEYS`,
#: :data:`~rpfc.sim.disturbances.DISTURBANCE_KEYS`,
#: :data:`~rpfc.sim.loops.LOOP_KEYS_BY_KIND`; tests/unit/test_keys_reach_engine.py
#: perturbs each key in turn and checks it).
NOT_FLOWN: dict[str, str] = {
    "name": "a label",
    "description": "a label",
    "condition": "a label; the disturbance itself is declared in [disturbance]",
    "simulation.engine": "chooses the engine; every engine flies the same record",
    "controller.rotational.input_weight_fraction": "the rotational loop's input_bound is a "
    "moment (N m), never a fraction of the weight",
}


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
    def _whole_samples(self) -> Self:
        steps = self.duration / self.dt
        check_flight(steps + 1)
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            raise ValueError(f"duration ({self.duration}) must be a whole number of dt ({self.dt})")
        return self

    @property
    def samples(self) -> int:
        """Number of samples, ``duration / dt + 1``."""
        return round(self.duration / self.dt) + 1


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
    def factors(self) -> dict[str, float]:
        """Vehicle key -> factor, as :meth:`QuadrotorParams.scaled` and
        :func:`~rpfc.quadrotor.params.factor_vector` take them."""
        return {name: getattr(self, name) for name in _field_names(self)}

    @property
    def is_identity(self) -> bool:
        """True when every factor is 1."""
        return all(f == 1.0 for f in self.factors.values())


@declared("", ScenarioError)
class Scenario:
    """A complete flight: settings, vehicle, command, disturbance, controller.

    Attributes
    ----------
    name, description : str
        The scenario's name (a file's stem when omitted) and one line on it.
    condition : int or None
        The paper's condition 1, 2 or 3, if any (a label).
    simulation : SimulationSettings
        Time grid, integrator and engine.
    vehicle : QuadrotorParams
        The vehicle the controllers are designed for (and, without ``mismatch``, flown).
    command : CommandSpec or UserCommand
        The position command: a declared kind, or a user's object
        (:class:`~rpfc.sim.user.UserCommand`).
    disturbance : DisturbanceSpec or UserDisturbance
        The disturbance: a declared kind, or a user's object.
    controller : ControllerSpec
        The controller kind and its two loops (declared, or a user's law each).
    mismatch : MismatchSpec
        Factors on the simulated plant that the controllers do not know.
    actuators, sensors, limits, wind : ActuatorSpec, SensorSpec, LimitsSpec, WindSpec
        Conditions beyond the paper (:mod:`rpfc.sim.conditions`, :mod:`rpfc.sim.wind`).
    criteria : CriteriaSpec
        Bounds of a good flight, checked after a flight flown whole
        (:mod:`rpfc.sim.criteria`).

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
    command: CommandField = field(default_factory=CommandSpec)
    disturbance: DisturbanceField = field(default_factory=DisturbanceSpec)
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    mismatch: MismatchSpec = field(default_factory=MismatchSpec)
    actuators: ActuatorSpec = field(default_factory=ActuatorSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    limits: LimitsSpec = field(default_factory=LimitsSpec)
    wind: WindSpec = field(default_factory=WindSpec)
    criteria: CriteriaSpec = field(default_factory=CriteriaSpec)

    @pydantic.model_validator(mode="after")
    def _budgets(self) -> Self:
        """Refuse, before any work, a delay line or turbulence over the memory budget."""
        dt = self.simulation.dt
        self.actuators.delay_steps(dt)
        self.wind.check_budget(self.simulation.samples, dt)
        check_scenario(self)  # what a Crazyflie preset cannot fly (rpfc.sim.xframe)
        return self

    @property
    def plant_vehicle(self) -> QuadrotorParams:
        """The simulated vehicle: ``vehicle`` with the mismatch factors applied (a
        Crazyflie preset's plant: :func:`rpfc.sim.xframe.plant_crazyflie`)."""
        if self.mismatch.is_identity:
            return self.vehicle
        return self.vehicle.scaled(**self.mismatch.factors)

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
        controller's vehicle.

        Returns
        -------
        CascadeLimits or None
            Tilt limit (rad), thrust bounds (N) and rotor speed bounds (rad/s).
        """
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
        """Design both loops on the linear models of this scenario's vehicle.

        Returns
        -------
        FlightControllerDesign
            Both loops' designs, the vehicle and the cascade limits.

        Raises
        ------
        ScenarioError
            A loop's settings do not give a design (naming the loop).

        Notes
        -----
        With a Crazyflie preset, the designs are the library's for the preset
        (:func:`rpfc.sim.xframe.xframe_flight_controller`; every engine flies them with
        the "x" frame's mixer, :mod:`rpfc.sim.sample_xframe`).
        """
        from rpfc.quadrotor.cascade import FlightControllerDesign
        from rpfc.quadrotor.models import rotational_model, translational_model

        if self.vehicle.preset is not None:  # the library's design (rpfc.sim.xframe)
            return xframe_flight_controller(self)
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
        sections only where they differ from their defaults.

        Returns
        -------
        dict
            Section name -> table (a user's object as ``{kind = "custom", object}``).
        """
        d: dict[str, Any] = {"name": self.name}
        if self.description:
            d["description"] = self.description
        if self.condition is not None:
            d["condition"] = self.condition
        for section in ("simulation", "vehicle", "command", "disturbance", "controller"):
            d[section] = _plain(_table(getattr(self, section)))
        if self.vehicle.preset is not None:  # the preset's own design flies: no loop table
            d["controller"] = {"kind": self.controller.kind}
        if not self.mismatch.is_identity:
            d["mismatch"] = asdict(self.mismatch)
        for section in ("actuators", "sensors", "limits", "criteria"):
            value, default = getattr(self, section), type(getattr(self, section))()
            if value != default:
                d[section] = {k: v for k, v in asdict(value).items() if v != getattr(default, k)}
        if self.wind != WindSpec():
            d["wind"] = {k: v for k, v in _plain(asdict(self.wind)).items() if v != []}
        return d

    def replace(self, **changes: Any) -> Scenario:
        """A copy with top-level fields replaced (``dataclasses.replace``).

        Parameters
        ----------
        **changes
            Section or key name -> new value (validated as in the constructor).

        Returns
        -------
        Scenario
            The validated copy.
        """
        return replace(self, **changes)


def _table(
    section: SimulationSettings
    | QuadrotorParams
    | CommandSpec
    | UserCommand
    | DisturbanceSpec
    | UserDisturbance
    | ControllerSpec
    | LoopSettings
    | UserLoop,
) -> dict[str, Any]:
    """A section as a table; a user's object as ``{kind, object}`` (its repr: such a
    scenario is described, not written back to a file)."""
    if isinstance(section, (UserCommand, UserDisturbance)):
        return {"kind": section.kind, "object": repr(section.component)}
    if isinstance(section, ControllerSpec):
        return {
            name: _table(value) if name != "kind" else value
            for name, value in ((f, getattr(section, f)) for f in ("kind", *LOOPS))
        }
    if isinstance(section, UserLoop):
        return {"kind": section.kind, "object": repr(section.law)}
    return asdict(section)


LOOPS = ("translational", "rotational")


def _plain(v: Any) -> Any:
    """TOML-ready: tuples -> lists, None entries dropped (an omitted key)."""
    if isinstance(v, dict):
        return {k: _plain(e) for k, e in v.items() if e is not None}
    if isinstance(v, (tuple, list)):
        return [_plain(e) for e in v]
    return v


def _field_names(obj: Any) -> tuple[str, ...]:
    """The field names of a dataclass instance (those of MismatchSpec computed once)."""
    if type(obj) is MismatchSpec:
        return _MISMATCH_FIELDS
    return tuple(f.name for f in fields(obj))


_MISMATCH_FIELDS = tuple(f.name for f in fields(MismatchSpec))
