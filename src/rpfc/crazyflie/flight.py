"""Crazyflie flights: a preset flown by any controller adapter at the firmware's 1 kHz tick.

The loop, once per stabilizer tick (:data:`~rpfc.crazyflie.adapters.TICK`):

1. the setpoint of the tick (:data:`SETPOINTS`: position, velocity and acceleration
   feedforward, NED, and the yaw command ``Psi_c``, rad) and the disturbance force of the
   tick (the gust);
2. ``controller.step(x, ...)``: a firmware controller (its own loop rates from the tick
   count it gets as ``stabilizerStep``) or rpfc's (:mod:`rpfc.crazyflie.library`), whose
   ``control_t`` goes through the firmware's power distribution, the battery compensation
   and the PWM curve to rotor speed commands;
3. the plant :func:`~rpfc.crazyflie.dynamics.crazyflie_derivative_into` integrated over the
   tick by RK4 with the command held (the stage functions of
   :mod:`rpfc.quadrotor.integrators`).

The compiled flight engines of :mod:`rpfc.sim` fly the same plant on a scenario with a
``[vehicle] preset`` (:mod:`rpfc.sim.xframe`), with rpfc's cascade and "x"-frame mixer
(:class:`~rpfc.crazyflie.library.MixerController` here); this loop flies the firmware's
controllers and power distribution.

Metrics (:class:`CrazyflieFlight`): position ISE ``sum |p_c - p|^2 dt`` (m^2 s), the largest
tilt ``arccos(cos Phi cos Theta)`` (deg), the saturation share (ticks in which the
firmware's ``powerDistributionCap`` lowered the motors or a motor got no thrust while
thrust was asked), and a status: ``"nonfinite_output"`` (the controller's ``control_t``
held a NaN or an infinity; the motors stop and the flight is stopped there), ``"diverged"``
(the state left the finite numbers, or the position error exceeded :data:`DIVERGED_ERROR`),
``"tilt"`` (tilt above :data:`FAILURE_TILT`), else the verdict of
:func:`rpfc.sim.criteria.verdict` on the flight (``"ok"``, ``"position_error"``,
``"tilt_high"``, ``"saturated"``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc import _jit
from rpfc.crazyflie.adapters import TICK, FirmwareOutput
from rpfc.errors import ScenarioError
from rpfc.quadrotor.cf_plant import (
    crazyflie_derivative_into,
    crazyflie_hover_state,
    crazyflie_parameters,
)
from rpfc.quadrotor.cf_vehicles import CrazyflieVehicle
from rpfc.quadrotor.integrators import rk4_step_into
from rpfc.sim.criteria import CriteriaSpec, verdict

__all__ = [
    "DIVERGED_ERROR",
    "FAILURE_TILT",
    "HOVER_ALTITUDE",
    "SETPOINTS",
    "Controller",
    "CrazyflieFlight",
    "Setpoint",
    "fly",
]

FloatArray = NDArray[np.float64]

#: m: the altitude every flight starts at, at rest, rotors at hover speed.
HOVER_ALTITUDE = 1.0
#: m: a position error above this stops the flight as "diverged".
DIVERGED_ERROR = 5.0
#: deg: a tilt above this stops the flight as "tilt" (the failure detector's 60 deg of
#: rpfc's flights, docs/failures.md).
FAILURE_TILT = 60.0
#: The criteria of the verdict: rpfc's defaults, averaged over the flight itself (the
#: flights are a few seconds long).
CRITERIA = CriteriaSpec(averaging_time=0.0)


class Controller(Protocol):
    """What :func:`fly` flies: the firmware adapters and rpfc's Crazyflie controller."""

    @property
    def name(self) -> str: ...

    def reset(self) -> None: ...

    def step(
        self,
        x: Any,
        position_command: Any,
        *,
        yaw: float = 0.0,
        velocity: Any = None,
        acceleration: Any = None,
        vehicle_acceleration: Any = None,
    ) -> FirmwareOutput: ...


Reference = Callable[[float], tuple[FloatArray, FloatArray, FloatArray]]


@dataclass(frozen=True)
class Setpoint:
    """A standard flight: its duration, its reference and its disturbance.

    Attributes
    ----------
    name : str
    duration : float
        s.
    reference : callable
        ``t -> (position, velocity, acceleration)`` offsets from the hover point, NED
        (m, m/s, m/s^2).
    gust : callable
        ``t -> force`` (N, NED) on the vehicle, per kg of its mass (so N/kg).
    description : str
    yaw : callable, optional
        ``t -> Psi_c``, the yaw command (rad, NED: nose right positive); default 0.
    """

    name: str
    duration: float
    reference: Reference
    gust: Callable[[float], FloatArray]
    description: str
    yaw: Callable[[float], float] | None = None


_ZERO3 = np.zeros(3)


def _still(t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    return _ZERO3, _ZERO3, _ZERO3


def _no_gust(t: float) -> FloatArray:
    return _ZERO3


#: s, m: the step (0.5 m north, at 0.5 s).
STEP_TIME, STEP_SIZE = 0.5, 0.5


def _step(t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    return (np.array([STEP_SIZE, 0.0, 0.0]) if t >= STEP_TIME else _ZERO3), _ZERO3, _ZERO3


#: m, s: the figure-8 (lemniscate of Gerono ``x = A sin wt``, ``y = A/2 sin 2wt``; 1 m
#: by 0.5 m) and its lap time.
EIGHT_SIZE, EIGHT_PERIOD = 0.5, 6.0


def _eight(t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    a, w = EIGHT_SIZE, 2.0 * math.pi / EIGHT_PERIOD
    s1, c1, s2, c2 = math.sin(w * t), math.cos(w * t), math.sin(2 * w * t), math.cos(2 * w * t)
    pos = np.array([a * s1, 0.5 * a * s2, 0.0])
    vel = np.array([a * w * c1, a * w * c2, 0.0])
    acc = np.array([-a * w * w * s1, -2.0 * a * w * w * s2, 0.0])
    return pos, vel, acc


#: s, s, N/kg: the gust (a force pulse east of a quarter of the weight, 0.3 s at 0.5 s).
GUST_TIME, GUST_LENGTH, GUST_ACCELERATION = 0.5, 0.3, 0.25 * 9.81


def _gust(t: float) -> FloatArray:
    on = GUST_TIME <= t < GUST_TIME + GUST_LENGTH
    return np.array([0.0, GUST_ACCELERATION, 0.0]) if on else _ZERO3


#: s, rad: the yaw step (a quarter turn to the right, nose north to east, at 0.5 s).
YAW_STEP_TIME, YAW_STEP = 0.5, 0.5 * math.pi


def _yaw_step(t: float) -> float:
    return YAW_STEP if t >= YAW_STEP_TIME else 0.0


#: The standard flights by name.
SETPOINTS: dict[str, Setpoint] = {
    s.name: s
    for s in (
        Setpoint("hover", 2.0, _still, _no_gust, "hold the hover point 1 m up for 2 s"),
        Setpoint("step", 3.0, _step, _no_gust, "a 0.5 m step north at 0.5 s, 3 s"),
        Setpoint(
            "figure8",
            EIGHT_PERIOD,
            _eight,
            _no_gust,
            "one 6 s lap of a 1 m x 0.5 m lemniscate, with velocity and acceleration feedforward",
        ),
        Setpoint(
            "gust",
            3.0,
            _still,
            _gust,
            "hover; a force of 0.25 m g east for 0.3 s at 0.5 s",
        ),
        Setpoint(
            "yaw",
            4.0,
            _still,
            _no_gust,
            "hover; a 90 deg yaw step to the right (nose east) at 0.5 s, 4 s",
            _yaw_step,
        ),
    )
}


_COMPILED: list[Any] = []


def _plant_step() -> Any:
    """One RK4 step of the Crazyflie plant in place: the one RK4 step of the package
    (:func:`~rpfc.quadrotor.integrators.rk4_step_into`, its stage order) with the
    Crazyflie's derivative in place of the paper plant's."""
    if not _COMPILED:
        if _jit.available():  # the constant is the compiled helper, inlined as any other
            swap = {"quadrotor_derivative_into": _jit.jitted(crazyflie_derivative_into)}
            step = _jit.njit(rk4_step_into, variant="crazyflie", constants=swap)
        else:  # pragma: no cover - without numba
            swap = {"quadrotor_derivative_into": crazyflie_derivative_into}
            step = _jit.with_globals(rk4_step_into, swap)
        _COMPILED.append(step)
    return _COMPILED[0]


@dataclass(frozen=True)
class CrazyflieFlight:
    """The outcome of one flight.

    Attributes
    ----------
    controller, vehicle, setpoint : str
    status : str
        Module docstring.
    reason : str
        One line: why the status (empty for ``"ok"``).
    ise : float
        m^2 s, position ISE over the ticks flown.
    max_tilt : float
        deg.
    saturation : float
        Share of the ticks flown (0..1).
    ticks : int
        Ticks flown.
    time : ndarray
        s, per tick (only with ``record=True``, else empty).
    states : ndarray (ticks, 16)
        The state after each tick (``record=True``).
    commands : ndarray (ticks, 4)
        Rotor speed commands, rad/s (``record=True``).
    """

    controller: str
    vehicle: str
    setpoint: str
    status: str
    reason: str
    ise: float
    max_tilt: float
    saturation: float
    ticks: int
    time: FloatArray
    states: FloatArray
    commands: FloatArray

    @property
    def ok(self) -> bool:
        """The flight flew whole within its criteria."""
        return self.status == "ok"


def fly(
    controller: Controller,
    vehicle: CrazyflieVehicle,
    setpoint: str | Setpoint = "step",
    *,
    plant: CrazyflieVehicle | None = None,
    record: bool = False,
    criteria: CriteriaSpec = CRITERIA,
    home: ArrayLike | None = None,
) -> CrazyflieFlight:
    """Fly ``controller`` on a Crazyflie through one standard flight.

    Parameters
    ----------
    controller : Controller
        A firmware adapter (:data:`~rpfc.crazyflie.adapters.ADAPTERS`) or rpfc's
        (:class:`~rpfc.crazyflie.library.RpfcController`); it is reset first.
    vehicle : CrazyflieVehicle
        The preset (the vehicle the controller was built for).
    setpoint : str or Setpoint
        A name of :data:`SETPOINTS`, or a :class:`Setpoint`.
    plant : CrazyflieVehicle, optional
        The vehicle that really flies (default ``vehicle``; a perturbed copy for a
        Monte Carlo).
    record : bool
        Keep the time, states and commands of every tick.
    criteria : CriteriaSpec
        The criteria of the verdict.
    home : array_like of 3 float, optional
        m, NED: the hover point the flight starts at and the setpoints are offsets of
        (default :data:`HOVER_ALTITUDE` up).

    Raises
    ------
    ScenarioError
        Unknown setpoint name, or a setpoint of non-positive duration.
    """
    if isinstance(setpoint, str):
        try:
            sp = SETPOINTS[setpoint]
        except KeyError:
            raise ScenarioError(
                f"unknown Crazyflie setpoint {setpoint!r}; one of {', '.join(SETPOINTS)}"
            ) from None
    elif isinstance(setpoint, Setpoint):
        sp = setpoint
    else:
        raise ScenarioError(f"setpoint must be a name or a Setpoint, got {setpoint!r}")
    if not (math.isfinite(sp.duration) and sp.duration > 0.0):
        raise ScenarioError(f"setpoint duration must be positive (s), got {sp.duration!r}")
    real = vehicle if plant is None else plant
    p = crazyflie_parameters(real)
    home = np.array([0.0, 0.0, -HOVER_ALTITUDE]) if home is None else np.array(home, float)
    if home.shape != (3,) or not np.all(np.isfinite(home)):
        raise ScenarioError(f"home must be 3 finite numbers (m, NED), got {home!r}")
    x = crazyflie_hover_state(vehicle, home)
    w = np.zeros(13)
    work = [np.empty(16) for _ in range(5)]
    step = _plant_step()
    n = round(sp.duration / TICK)
    times, states, commands = [], [], []
    ise = sq = 0.0
    sq_xyz = np.zeros(3)
    cos_tilt_min = 1.0
    saturated = 0
    status, reason = "", ""
    acc = np.zeros(3)
    controller.reset()
    ticks = 0
    for k in range(n):
        t = k * TICK
        dp, vel, accel = sp.reference(t)
        cmd = home + dp
        yaw = 0.0 if sp.yaw is None else sp.yaw(t)
        out = controller.step(
            x, cmd, yaw=yaw, velocity=vel, acceleration=accel, vehicle_acceleration=acc
        )
        if not out.finite:
            status = "nonfinite_output"
            reason = f"{controller.name}'s control_t is not finite at t = {t:.3f} s"
            break
        if out.capped or (out.thrust != 0.0 and min(out.pwm) == 0):
            saturated += 1
        w[0:4] = out.rotor_command
        w[10:13] = sp.gust(t) * real.mass
        v0 = x[3:6].copy()
        step(x, w, p, TICK, *work)
        acc = (x[3:6] - v0) / TICK
        ticks += 1
        if record:
            times.append(t + TICK)
            states.append(x.copy())
            commands.append(w[0:4].copy())
        if not np.all(np.isfinite(x)):
            status, reason = "diverged", f"the state is not finite at t = {t + TICK:.3f} s"
            break
        err = cmd - x[0:3]
        e2 = err * err
        sq_xyz += e2
        sq = float(e2.sum())
        ise += sq * TICK
        cos_tilt_min = min(cos_tilt_min, math.cos(x[6]) * math.cos(x[7]))
        if math.sqrt(sq) > DIVERGED_ERROR:
            status = "diverged"
            reason = f"position error {math.sqrt(sq):.3g} m above {DIVERGED_ERROR:g} m"
            break
        if math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt_min)))) > FAILURE_TILT:
            status, reason = "tilt", f"tilt above {FAILURE_TILT:g} deg at t = {t:.3f} s"
            break
    max_tilt = math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt_min))))
    share = saturated / max(ticks, 1)
    if not status:
        status, reason = verdict(
            criteria,
            ise={"x": float(sq_xyz[0]), "y": float(sq_xyz[1]), "z": float(sq_xyz[2]), "psi": 0.0},
            max_tilt_deg=max_tilt,
            saturation=(share,) * 4,
            clipped_steps=0,
            samples=ticks,
            dt=TICK,
        )
    return CrazyflieFlight(
        controller=controller.name,
        vehicle=vehicle.name,
        setpoint=sp.name,
        status=status,
        reason=reason,
        ise=ise,
        max_tilt=max_tilt,
        saturation=share,
        ticks=ticks,
        time=np.asarray(times),
        states=np.asarray(states).reshape(-1, 16),
        commands=np.asarray(commands).reshape(-1, 4),
    )
