"""rpfc's RPFC and PFC behind the same interface as the firmware's controllers.

The designs (loop models, tuning, limits) are :mod:`rpfc.quadrotor.cf_design`'s, re-exported
here.

**Cascade**: f_u -> (Phi_c, Theta_c) and F_z by rpfc's attitude-command generator
(:func:`rpfc.quadrotor.cascade.attitude_command_into`, eqs. 76, 82-85) turned into the
commanded yaw (:func:`rpfc.quadrotor.cf_design.yaw_attitude_command_into`: the force in the
frame of ``Psi_c``, then ``eta_c = (Phi_c, Theta_c, Psi_c)``) -> attitude law, its yaw
error wrapped to (-pi, pi] (:func:`~rpfc.quadrotor.cf_design.wrap_yaw_command`) -> body
moment M (FRD). Output: ``control_t`` in force/torque mode,
``thrustSi = F_z`` and the torque in FLU ``(M_x, -M_y, -M_z)``, then the firmware's
power distribution, as for the firmware's own Lee and Brescianini controllers.

**Rates**: the position law runs on the ticks where ``RATE_DO_EXECUTE(100, tick)``
(tick a multiple of 10), the attitude law where ``RATE_DO_EXECUTE(500, tick)`` (even
ticks); ``control_t`` is held between. Each law's carried state is reset at the state of
its first run.
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.control.kernel import (
    GainPack,
    LimitPack,
    gain_law_into,
    gain_law_reset,
    gain_limit_into,
)
from rpfc.crazyflie.adapters import DEFAULT_BATTERY_VOLTAGE, FirmwareController, FirmwareOutput
from rpfc.errors import ControllerStateError, ScenarioError
from rpfc.quadrotor.cf_design import (
    ATTITUDE_RATE,
    POSITION_RATE,
    ROTATIONAL,
    TRANSLATIONAL,
    CrazyflieDesign,
    LoopTuning,
    crazyflie_design,
    loop_designs,
    wrap_yaw_command,
    yaw_attitude_command_into,
)
from rpfc.quadrotor.cf_plant import crazyflie_parameters, xframe_mixer_into
from rpfc.quadrotor.cf_vehicles import CrazyflieVehicle
from rpfc.quadrotor.dynamics import controller_states_into
from rpfc.quadrotor.params import P_G, P_M

__all__ = [
    "ATTITUDE_RATE",
    "POSITION_RATE",
    "ROTATIONAL",
    "TRANSLATIONAL",
    "CrazyflieDesign",
    "LoopTuning",
    "MixerController",
    "RpfcController",
    "crazyflie_design",
    "loop_designs",
]

FloatArray = NDArray[np.float64]

#: Hz: the stabilizer's rate (``RATE_MAIN_LOOP``).
MAIN_RATE = 1000


def _check_yaw(yaw: float) -> None:
    try:
        ok = math.isfinite(yaw)
    except TypeError:
        ok = False
    if not ok:
        raise ScenarioError(f"yaw command must be a finite angle in rad, got {yaw!r}")


class _Loop:
    """The carried state of one loop's gain law."""

    def __init__(self, packs: tuple[GainPack, LimitPack]) -> None:
        self.g, self.lim = packs
        m = self.g.Kx.shape[0]
        self.sigma, self.sx, self.q, self.comp = (np.zeros(m) for _ in range(4))
        self.hold, self.u_prev = np.zeros(m), np.zeros(m)
        self.u0, self.u1, self.u = (np.zeros(m) for _ in range(3))
        self.started = False

    def step(self, x: FloatArray, yc: FloatArray) -> FloatArray:
        g, lim = self.g, self.lim
        if not self.started:
            gain_law_reset(g.S, x, self.sigma, self.sx, self.q, self.comp)
            self.hold[:] = 0.0
        gain_law_into(
            g.is_rpfc, g.Kx, g.Kc, g.S, g.Ksigma, g.SAmI, g.SB,
            self.sigma, self.sx, self.q, self.comp, self.hold,
            x, yc, self.u0, self.u1, self.u,
        )  # fmt: skip
        gain_limit_into(
            lim.mode, lim.lower, lim.upper, lim.rate_dt, self.started,
            self.u_prev, g.SB, self.u, self.q, self.hold,
        )  # fmt: skip
        self.started = True
        return self.u


class RpfcController(FirmwareController):
    """rpfc's RPFC or PFC cascade as a Crazyflie controller (module docstring): the
    firmware's power distribution and motors after it, as for the firmware's controllers.

    Parameters
    ----------
    module : module
        The ``cffirmware`` extension (its power distribution).
    vehicle : CrazyflieVehicle
    kind : str
        ``"rpfc"`` or ``"pfc"``.
    design : CrazyflieDesign, optional
        Default :func:`crazyflie_design` of ``vehicle`` and ``kind``.
    battery_voltage : float
        V.
    """

    def __init__(
        self,
        module: ModuleType,
        vehicle: CrazyflieVehicle,
        kind: str = "rpfc",
        design: CrazyflieDesign | None = None,
        battery_voltage: float = DEFAULT_BATTERY_VOLTAGE,
    ) -> None:
        super().__init__(module, vehicle, battery_voltage)
        self.design = crazyflie_design(vehicle, kind) if design is None else design
        self.name = self.design.kind  # type: ignore[misc]
        self._p = np.zeros(9)
        self._p[P_M], self._p[P_G] = self.design.mass, self.design.gravity

    def _init(self) -> None:
        self._trans = _Loop(self.design.translational)
        self._rot = _Loop(self.design.rotational)
        self._xt, self._xr = np.zeros(6), np.zeros(6)
        self._eta_c = np.zeros(6)  # [eta_c; 0]: the attitude command
        self._rc = np.zeros(6)  # the rotational law's command: eta_c, its yaw wrapped
        self._f_rot = np.zeros(3)
        self._yc = np.zeros(3)
        self._psi_c = 0.0
        self._fz = self.design.mass * self.design.gravity
        c = self._control
        c.controlMode = self.cf.controlModeForceTorque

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
        """One stabilizer tick (the signature of
        :meth:`~rpfc.crazyflie.adapters.FirmwareController.step`; the feedforward and the
        accelerometer are not used by this cascade; the yaw command ``yaw`` (rad) is read
        with the position command, on the position ticks)."""
        if self._tick == 0:
            raise ControllerStateError(
                f"{type(self).__name__}.step called before reset(); call reset() first"
            )
        _check_yaw(yaw)
        s = np.asarray(x, dtype=float)
        tick = self._tick
        self._tick += 1
        if tick % (MAIN_RATE // ATTITUDE_RATE) == 0:
            controller_states_into(s, self._xt, self._xr)
            if tick % (MAIN_RATE // POSITION_RATE) == 0:
                self._yc[:] = np.asarray(position_command, dtype=float)
                self._psi_c = float(yaw)
                f_u = self._trans.step(self._xt, self._yc)
                self._fz = yaw_attitude_command_into(
                    f_u, self._psi_c, self._p, self._f_rot, self._eta_c
                )
            rc = self._rc
            rc[0:3] = self._eta_c[0:3]
            rc[2] = wrap_yaw_command(rc[2], self._xr[2])
            moment = self._rot.step(self._xr, rc[0:3])
            c = self._control
            c.controlMode = self.cf.controlModeForceTorque
            c.thrustSi = self._fz
            c.torqueX, c.torqueY, c.torqueZ = (moment[0], -moment[1], -moment[2])
        return self._power()

    def _call(self, tick: int) -> None:  # pragma: no cover - step() is overridden
        raise NotImplementedError


class MixerController:
    """rpfc's RPFC or PFC cascade with rpfc's "x"-frame mixer, no firmware: what
    :func:`rpfc.simulate` flies on a ``[vehicle] preset`` scenario (:mod:`rpfc.sim.xframe`),
    as a controller of :func:`rpfc.crazyflie.flight.fly` (a check that both loops fly the
    same flight, and a flight without the firmware extension).

    Both loops run at every call, at the period ``dt`` the design was made for
    (:func:`crazyflie_design` with ``periods=(dt, dt)``): give ``dt`` = the flight's tick.
    Per call, as the compiled sample's controls: the loops' states, the translational law
    and its limits, the attitude command, the rotational law and its limits, then
    :func:`~rpfc.quadrotor.cf_plant.xframe_mixer_into` on the preset.

    Parameters
    ----------
    vehicle : CrazyflieVehicle
    kind : str
        ``"rpfc"`` or ``"pfc"``.
    dt : float
        s, the period of both loops.
    """

    def __init__(self, vehicle: CrazyflieVehicle, kind: str = "rpfc", dt: float = 0.001) -> None:
        self.design = crazyflie_design(vehicle, kind, periods=(dt, dt))
        self.name = f"{self.design.kind}-mixer"
        self._p = np.zeros(9)
        self._p[P_M], self._p[P_G] = vehicle.mass, vehicle.gravity
        self._mix = crazyflie_parameters(vehicle)
        self._ready = False

    def reset(self) -> None:
        """Start a flight (the laws reset at the state of their first call)."""
        self._trans = _Loop(self.design.translational)
        self._rot = _Loop(self.design.rotational)
        self._xt, self._xr = np.zeros(6), np.zeros(6)
        self._eta_c = np.zeros(6)
        self._f_rot = np.zeros(3)
        self._omega = np.zeros(4)
        self._ready = True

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
        """One call of both loops and the mixer (the feedforward is not used; ``yaw`` the
        yaw command, rad)."""
        if not self._ready:
            raise ControllerStateError("MixerController.step called before reset()")
        _check_yaw(yaw)
        controller_states_into(np.asarray(x, dtype=float), self._xt, self._xr)
        f_u = self._trans.step(self._xt, np.asarray(position_command, dtype=float))
        fz = yaw_attitude_command_into(f_u, float(yaw), self._p, self._f_rot, self._eta_c)
        self._eta_c[2] = wrap_yaw_command(self._eta_c[2], self._xr[2])
        moment = self._rot.step(self._xr, self._eta_c[0:3])
        clipped = xframe_mixer_into(fz, moment, self._mix, self._omega)
        o = self._omega
        finite = bool(np.isfinite(fz) and np.all(np.isfinite(moment)))
        return FirmwareOutput(
            mode="force_torque",
            thrust=float(fz),
            moments=(float(moment[0]), float(-moment[1]), float(-moment[2])),
            thrust_ratio=(0, 0, 0, 0),
            pwm=(1, 1, 1, 1),  # no PWM stage: never reported as a stopped motor
            capped=bool(clipped),
            motor_thrust=(0.0, 0.0, 0.0, 0.0),
            rotor_command=(float(o[0]), float(o[1]), float(o[2]), float(o[3])),
            finite=finite,
        )
