"""The firmware's controllers, stepped from rpfc's state: one small adapter per controller.

Each adapter holds the firmware's structs and calls the firmware's controller once per
stabilizer tick (:data:`TICK`, 1 kHz), passing the tick count as ``stabilizerStep``. The
controller itself runs each of its loops at its own rate from that count, as on the
Crazyflie (attitude 500 Hz, position 100 Hz; the Brescianini controller updates at
100 Hz); between its updates it leaves ``control_t`` as it was, so the adapter keeps one
``control_t`` for the whole flight. The first tick is 1, as in the firmware's stabilizer.

The conversions are :mod:`rpfc.crazyflie.conventions`; the output goes through the
firmware's own ``powerDistribution`` and ``powerDistributionCap`` (C), with the motor
driver's thrust compensation between them (:func:`battery_compensated_pwm`), and the
vehicle's PWM and thrust curves after.

Examples
--------
Needs the extension (:func:`rpfc.crazyflie.firmware.load_extension`)::

    cf = firmware_for(vehicle("cf2x_P250"), "~/crazyflie-firmware")
    ctrl = LeeController(cf, vehicle("cf2x_P250"))
    ctrl.reset()
    out = ctrl.step(x, position_command=[0.0, 0.0, -0.5])
    out.rotor_command  # rad/s, for rpfc's plant
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from types import ModuleType
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from rpfc.crazyflie.conventions import (
    battery_compensated_pwm,
    firmware_setpoint,
    firmware_state,
    rotor_command,
)
from rpfc.crazyflie.firmware import load_extension
from rpfc.errors import ControllerStateError, ScenarioError
from rpfc.quadrotor.cf_vehicles import CrazyflieVehicle

__all__ = [
    "ADAPTERS",
    "DEFAULT_BATTERY_VOLTAGE",
    "TICK",
    "BrescianiniController",
    "FirmwareController",
    "FirmwareOutput",
    "LeeController",
    "MellingerController",
    "OutOfTreeController",
    "PidController",
    "firmware_for",
]

#: The stabilizer's period, s (1 kHz; ``RATE_MAIN_LOOP``).
TICK = 1e-3
#: Battery voltage of a Crazyflie in flight by default, V (a LiPo between 4.2 and 3.0 V).
DEFAULT_BATTERY_VOLTAGE = 3.8


def firmware_for(
    vehicle: CrazyflieVehicle,
    firmware: str | os.PathLike[str] | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
) -> ModuleType:
    """The extension built with the firmware configuration of ``vehicle`` (its platform
    and propeller setup: arm, mass and thrust curve of the firmware match the preset's);
    see :func:`rpfc.crazyflie.firmware.load_extension`."""
    return load_extension(
        firmware,
        cache_dir,
        defconfig=vehicle.firmware_defconfig,
        options=vehicle.firmware_options,
    )


@dataclass(frozen=True)
class FirmwareOutput:
    """One tick's output, from the controller's ``control_t`` to rpfc's rotor commands.

    Attributes
    ----------
    mode : str
        ``"legacy"`` (``thrust`` in thrust-ratio units of 65535, ``moments`` in the legacy
        int16 units), ``"force_torque"`` (``thrust`` in N, ``moments`` in N m, FLU) or
        ``"force"`` (per-motor normalised forces; ``thrust`` and ``moments`` 0: none of the
        four controllers uses it).
    thrust : float
        As ``mode`` says.
    moments : (3,) float
        As ``mode`` says (roll, pitch, yaw).
    thrust_ratio : (4,) int
        ``powerDistribution``'s per-motor thrust (of ``thrust_max``, 0..65535, uncapped).
    pwm : (4,) int
        PWM ratio after the thrust compensation and ``powerDistributionCap``.
    capped : bool
        ``powerDistributionCap`` had to lower the motors.
    motor_thrust : (4,) float
        N per motor, by the vehicle's PWM curve.
    rotor_command : (4,) float
        rad/s, rotor speed commands for rpfc's plant (firmware motor order M1..M4).
    finite : bool
        False if the controller's ``control_t`` holds a NaN or an infinity (the firmware's
        power distribution then turns it into 0 PWM: the motors stop).
    """

    mode: str
    thrust: float
    moments: tuple[float, float, float]
    thrust_ratio: tuple[int, int, int, int]
    pwm: tuple[int, int, int, int]
    capped: bool
    motor_thrust: tuple[float, float, float, float]
    rotor_command: tuple[float, float, float, float]
    finite: bool


def _set3(target: Any, v: tuple[float, float, float]) -> None:
    target.x, target.y, target.z = v


class FirmwareController:
    """Base of the adapters: ``reset()`` then one ``step()`` per tick (:data:`TICK`).

    Parameters
    ----------
    module : module
        The ``cffirmware`` extension (:func:`rpfc.crazyflie.firmware.load_extension`).
    vehicle : CrazyflieVehicle
        The vehicle whose motors turn PWM into thrust.
    battery_voltage : float
        V, the battery voltage the motors run at.

    Notes
    -----
    The PID and Brescianini controllers keep their state in the firmware's global
    variables: two adapters of one of them share it. ``reset()`` makes a flight independent
    of what flew before in the process (a test flies each controller three times and gets
    the same outputs): the PID controller is re-initialised by the firmware's own rule (a
    change of the setpoint's modes), the Brescianini controller's held targets are set to
    hover by one update at rest.
    """

    #: The name of the controller in ``rpfc compare`` terms.
    name: ClassVar[str] = ""

    def __init__(
        self,
        module: ModuleType,
        vehicle: CrazyflieVehicle,
        battery_voltage: float = DEFAULT_BATTERY_VOLTAGE,
    ) -> None:
        if not (np.isfinite(battery_voltage) and battery_voltage > 0.0):
            raise ScenarioError(f"battery_voltage must be positive (V), got {battery_voltage!r}")
        self.cf = module
        self.vehicle = vehicle
        self.battery_voltage = float(battery_voltage)
        self._tick = 0  # 0: not reset

    @property
    def tick(self) -> int:
        """The ``stabilizerStep`` the next :meth:`step` passes (1 after :meth:`reset`)."""
        return self._tick

    def reset(self) -> None:
        """Initialise the firmware controller and its structs; the next tick is 1."""
        cf = self.cf
        self._control = cf.control_t()
        self._setpoint = cf.setpoint_t()
        self._sensors = cf.sensorData_t()
        self._state = cf.state_t()
        self._uncapped = cf.motors_thrust_uncapped_t()
        self._compensated = cf.motors_thrust_uncapped_t()
        self._pwm = cf.motors_thrust_pwm_t()
        self._init()
        self._tick = 1

    def _init(self) -> None:  # pragma: no cover - every adapter overrides it
        raise NotImplementedError

    def _call(self, tick: int) -> None:  # pragma: no cover - every adapter overrides it
        raise NotImplementedError

    def step(
        self,
        x: ArrayLike,
        position_command: ArrayLike,
        *,
        yaw: float = 0.0,
        velocity: ArrayLike | None = None,
        acceleration: ArrayLike | None = None,
        vehicle_acceleration: ArrayLike | None = None,
    ) -> FirmwareOutput:
        """One stabilizer tick from rpfc's state ``x`` and an NED position command.

        Parameters
        ----------
        x : array_like
            rpfc's vehicle state (docs/conventions.md).
        position_command : array_like, shape (3,)
            m, NED.
        yaw : float
            Yaw command ``Psi_c``, rad.
        velocity, acceleration : array_like, optional
            Feedforward of the command, m/s and m/s^2, NED.
        vehicle_acceleration : array_like, optional
            The vehicle's NED acceleration, for the accelerometer (default 0).

        Raises
        ------
        ControllerStateError
            If called before :meth:`reset`.
        """
        if self._tick == 0:
            raise ControllerStateError(
                f"{type(self).__name__}.step called before reset(); call reset() first"
            )
        cf = self.cf
        fs = firmware_state(x, vehicle_acceleration)
        sp = firmware_setpoint(position_command, yaw, velocity, acceleration)
        st = self._state
        st.attitude.roll, st.attitude.pitch, st.attitude.yaw = fs.attitude
        q = st.attitudeQuaternion
        q.x, q.y, q.z, q.w = fs.quaternion
        _set3(st.position, fs.position)
        _set3(st.velocity, fs.velocity)
        _set3(st.acc, fs.acc)
        _set3(self._sensors.gyro, fs.gyro)
        _set3(self._sensors.acc, fs.specific_force)
        spt = self._setpoint
        _set3(spt.position, sp.position)
        _set3(spt.velocity, sp.velocity)
        _set3(spt.acceleration, sp.acceleration)
        spt.attitude.yaw = sp.yaw
        spt.mode.x = spt.mode.y = spt.mode.z = cf.modeAbs
        spt.mode.yaw = cf.modeAbs
        spt.velocity_body = False

        self._call(self._tick)
        self._tick += 1
        return self._power()

    def _power(self) -> FirmwareOutput:
        cf, c, veh, vbat = self.cf, self._control, self.vehicle, self.battery_voltage
        cf.powerDistribution(c, self._uncapped)
        um, cm = self._uncapped.motors, self._compensated.motors
        ratio = (int(um.m1), int(um.m2), int(um.m3), int(um.m4))
        comp = [battery_compensated_pwm(r, veh, vbat) for r in ratio]
        cm.m1, cm.m2, cm.m3, cm.m4 = comp
        capped = bool(cf.powerDistributionCap(self._compensated, self._pwm))
        pm = self._pwm.motors
        pwm = (int(pm.m1), int(pm.m2), int(pm.m3), int(pm.m4))
        thrust = tuple(veh.motor_thrust(p, vbat) for p in pwm)
        speeds = tuple(rotor_command(p, veh, vbat) for p in pwm)
        if c.controlMode == cf.controlModeLegacy:
            mode, total, moments = "legacy", float(c.thrust), (c.roll, c.pitch, c.yaw)
        elif c.controlMode == cf.controlModeForceTorque:
            mode, total, moments = (
                "force_torque",
                float(c.thrustSi),
                (c.torqueX, c.torqueY, c.torqueZ),
            )
        else:
            mode, total, moments = "force", 0.0, (0.0, 0.0, 0.0)  # none of the four uses it
        finite = bool(np.isfinite(total)) and bool(np.all(np.isfinite(moments)))
        return FirmwareOutput(
            finite=finite,
            mode=mode,
            thrust=total,
            moments=(float(moments[0]), float(moments[1]), float(moments[2])),
            thrust_ratio=ratio,
            pwm=pwm,
            capped=capped,
            motor_thrust=thrust,  # type: ignore[arg-type]
            rotor_command=speeds,  # type: ignore[arg-type]
        )


class PidController(FirmwareController):
    """The firmware's PID cascade (``controllerPid``: position and velocity PIDs at 100 Hz,
    attitude and rate PIDs at 500 Hz; legacy output)."""

    name = "cf-pid"

    def _init(self) -> None:
        cf = self.cf
        cf.controllerPidInit()  # once per process: later calls return at once
        # The firmware re-initialises this controller (its PIDs, its attitude and thrust
        # targets) from the state when the setpoint's modes change: one call with every mode
        # disabled and no thrust, at an attitude tick, makes the first step do that.
        cf.controllerPid(cf.control_t(), cf.setpoint_t(), cf.sensorData_t(), cf.state_t(), 2)

    def _call(self, tick: int) -> None:
        self.cf.controllerPid(self._control, self._setpoint, self._sensors, self._state, tick)


class MellingerController(FirmwareController):
    """The firmware's Mellinger controller (``controllerMellinger``, 500 Hz; legacy output)."""

    name = "cf-mellinger"

    def _init(self) -> None:
        self._self = self.cf.controllerMellinger_t()
        self.cf.controllerMellingerInit(self._self)

    def _call(self, tick: int) -> None:
        self.cf.controllerMellinger(
            self._self, self._control, self._setpoint, self._sensors, self._state, tick
        )


class BrescianiniController(FirmwareController):
    """The firmware's Brescianini controller (``controllerBrescianini``; force/torque output)."""

    name = "cf-brescianini"

    def _init(self) -> None:
        cf = self.cf
        cf.controllerBrescianiniInit()  # once per process: later calls return at once
        # The controller holds its thrust and rate targets between its 100 Hz updates in C
        # statics: one update (tick 10) at rest, level, at its setpoint, sets them to hover
        # (thrust g, no rate) whatever flew before.
        state, setpoint = cf.state_t(), cf.setpoint_t()
        state.attitudeQuaternion.w = 1.0
        setpoint.mode.x = setpoint.mode.y = setpoint.mode.z = cf.modeAbs
        setpoint.mode.yaw = cf.modeAbs
        cf.controllerBrescianini(cf.control_t(), setpoint, cf.sensorData_t(), state, 10)

    def _call(self, tick: int) -> None:
        self.cf.controllerBrescianini(
            self._control, self._setpoint, self._sensors, self._state, tick
        )


class LeeController(FirmwareController):
    """The firmware's Lee geometric controller (``controllerLee``, 500 Hz; force/torque
    output)."""

    name = "cf-lee"

    def _init(self) -> None:
        self._self = self.cf.controllerLee_t()
        self.cf.controllerLeeInit(self._self)

    def _call(self, tick: int) -> None:
        self.cf.controllerLee(
            self._self, self._control, self._setpoint, self._sensors, self._state, tick
        )


class OutOfTreeController(FirmwareController):
    """An out-of-tree controller app built into the extension (``controllerOutOfTree``;
    :func:`~rpfc.crazyflie.firmware.build_extension` with ``app=``): rpfc's exported app
    in the loop (its own rates from ``stabilizerStep``)."""

    name = "cf-oot"

    def _init(self) -> None:
        if not hasattr(self.cf, "controllerOutOfTree"):
            raise ControllerStateError(
                "this extension has no out-of-tree controller: build it with app=[...]"
            )
        self.cf.controllerOutOfTreeInit()

    def _call(self, tick: int) -> None:
        self.cf.controllerOutOfTree(self._control, self._setpoint, self._sensors, self._state, tick)


#: The adapters by controller name.
ADAPTERS: dict[str, type[FirmwareController]] = {
    c.name: c for c in (PidController, MellingerController, BrescianiniController, LeeController)
}
