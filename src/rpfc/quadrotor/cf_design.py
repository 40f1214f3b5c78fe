"""RPFC and PFC designed for a Crazyflie from its preset: loop models, tuning, limits.

**Loop models** (:mod:`rpfc.quadrotor.models`, the paper's linearisation) from the preset:
the translational double integrator with the preset's mass at the firmware's position
rate (100 Hz, ``dt = 0.01 s``), the rotational one with its inertia (the hover inertia: the
preset's diagonal) at the attitude rate (500 Hz, ``dt = 0.002 s``).

**Design** (:func:`rpfc.control.pfc.design_pfc`, :func:`rpfc.control.rpfc.design_rpfc`):
the paper's tuning in *time*, slowed by 2 (:data:`TRANSLATIONAL`, :data:`ROTATIONAL`:
the paper's coincidence points 0.8, 0.9, 1.5 s and T = 0.2 s for position, 0.15, 0.2,
1.0 s and T = 0.05 s for attitude, sigma points and T_sigma alike, all times 2): the loop
model lacks the rotors' lag (0.065-0.145 s), and the paper's attitude T tilts the 2.x
variants past 60 deg in a 0.5 m step; the position loop is slowed with it to keep the
paper's ratio 4 between the loops' T. The times become samples of each loop's own period
by ``coincidence_times``; the paper's switching matrix S, ``sigma_reference = "zero"`` as
rpfc's scenarios. The double-integrator closed loop of PFC depends on the coincidence times and T
only, not on the mass or inertia that scale B, so the paper's times carry over.

**Limits and anti-windup** (:func:`rpfc.control.kernel.gain_limit_into`, ``"applied"``
for RPFC: z is told the input really applied): horizontal force ``|f_x|, |f_y| <= 0.5 M g``
(tilt below 26.6 deg at hover thrust), vertical ``f_z`` such that the thrust stays between
0.3 M g and 80 % of the four motors' ``thrust_max``; roll and pitch torque at most
``l thrust_max / 2`` (a quarter of a motor's thrust in differential), yaw torque at most a
tenth of ``4 thrust_max THRUST2TORQUE`` (yaw has the least authority and the firmware's
power distribution does not prioritise it).

**Yaw**: :func:`yaw_attitude_command_into` generalises the paper's attitude-command
generator (which fixes ``Psi_c = 0``) to a yaw command, and :func:`wrap_yaw_command` keeps
the attitude law's yaw error in (-pi, pi].

The cascade that flies these designs behind the firmware's interface is
:class:`rpfc.crazyflie.library.RpfcController`; :func:`rpfc.simulate` flies them on a
``[vehicle] preset`` scenario (:mod:`rpfc.sim.xframe`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from rpfc.control.hypersurface import paper_switching_matrix
from rpfc.control.kernel import GainPack, LimitPack, gain_pack, limit_pack
from rpfc.control.law import LoopLaw
from rpfc.control.pfc import design_pfc
from rpfc.control.rpfc import design_rpfc
from rpfc.errors import ScenarioError
from rpfc.quadrotor.cascade import attitude_command_into
from rpfc.quadrotor.cf_vehicles import CrazyflieVehicle
from rpfc.quadrotor.models import rotational_model, translational_model
from rpfc.quadrotor.params import QuadrotorParams

__all__ = [
    "ATTITUDE_RATE",
    "FIRMWARE_PERIODS",
    "POSITION_RATE",
    "ROTATIONAL",
    "TRANSLATIONAL",
    "CrazyflieDesign",
    "LoopTuning",
    "crazyflie_design",
    "loop_designs",
    "wrap_yaw_command",
    "yaw_attitude_command_into",
]

#: Hz: the firmware's position and attitude rates (``RATE_100_HZ``, ``RATE_500_HZ``).
POSITION_RATE, ATTITUDE_RATE = 100, 500
#: s: the periods of the position and attitude loops at those rates.
FIRMWARE_PERIODS = (1.0 / POSITION_RATE, 1.0 / ATTITUDE_RATE)


@dataclass(frozen=True)
class LoopTuning:
    """One loop's tuning in seconds (the paper's Tables 2-3 in time).

    Attributes
    ----------
    coincidence_times : tuple of 3 float
        s.
    time_constant : float
        T, s.
    sigma_coincidence_times : tuple of 3 float
        s (RPFC).
    sigma_time_constant : float
        T_sigma, s (RPFC).
    """

    coincidence_times: tuple[float, float, float]
    time_constant: float
    sigma_coincidence_times: tuple[float, float, float]
    sigma_time_constant: float


#: The paper's translational tuning (Table 2 at its 0.01 s period) in seconds, slowed by 2
#: as :data:`ROTATIONAL` (T = 0.4 s): the paper's ratio 4 of the loops' T kept.
TRANSLATIONAL = LoopTuning((1.6, 1.8, 3.0), 0.4, (2.0, 2.2, 4.0), 1.0)
#: The paper's rotational tuning (Table 3 at its 0.01 s period) in seconds, slowed by 2
#: (T = 0.1 s): the loop model has no rotor lag, and these rotors lag by 0.065-0.145 s
#: (``rotor_time_constant``); with the paper's T = 0.05 s the Crazyflie 2.x variants
#: (0.13-0.145 s) tilt past 60 deg in the 0.5 m step.
ROTATIONAL = LoopTuning((0.3, 0.4, 2.0), 0.1, (0.3, 0.4, 2.0), 0.4)


@dataclass(frozen=True)
class CrazyflieDesign:
    """The two loops' designs for one Crazyflie, as the gain form takes them.

    Attributes
    ----------
    kind : str
        ``"rpfc"`` or ``"pfc"``.
    translational, rotational : (GainPack, LimitPack)
    translational_dt, rotational_dt : float
        s.
    mass, gravity : float
        kg, m/s^2 (the attitude-command generator's weight).
    """

    kind: str
    translational: tuple[GainPack, LimitPack]
    rotational: tuple[GainPack, LimitPack]
    translational_dt: float
    rotational_dt: float
    mass: float
    gravity: float


def _limits(vehicle: CrazyflieVehicle) -> tuple[tuple[Any, Any], tuple[Any, Any]]:
    w = vehicle.mass * vehicle.gravity
    top = 4.0 * vehicle.thrust_max
    horizontal = 0.5 * w
    # f_z = f_u,z - M g (NED, thrust up is negative): 0.3 M g <= -f_z <= 0.8 top
    trans = ((-horizontal, -horizontal, w - 0.8 * top), (horizontal, horizontal, 0.7 * w))
    roll = 0.5 * vehicle.moment_arm * vehicle.thrust_max
    yaw = 0.1 * top * vehicle.thrust_to_torque
    rot = ((-roll, -roll, -yaw), (roll, roll, yaw))
    return trans, rot


def loop_designs(
    vehicle: CrazyflieVehicle,
    kind: str = "rpfc",
    translational: LoopTuning = TRANSLATIONAL,
    rotational: LoopTuning = ROTATIONAL,
    periods: tuple[float, float] = FIRMWARE_PERIODS,
) -> tuple[LoopLaw[Any], LoopLaw[Any]]:
    """The translational and rotational designs of ``kind`` (``"rpfc"`` or ``"pfc"``) for
    ``vehicle`` (module docstring); the C export of the Crazyflie app exports these.

    Parameters
    ----------
    vehicle : CrazyflieVehicle
    kind : str
    translational, rotational : LoopTuning
        The tunings in seconds.
    periods : (float, float)
        s: the position and attitude loops' periods (default the firmware's 100 and
        500 Hz; a scenario flown by :func:`rpfc.simulate` runs both at its ``dt``).

    Raises
    ------
    ScenarioError
        Unknown ``kind``.
    """
    if kind not in ("rpfc", "pfc"):
        raise ScenarioError(f"kind must be 'rpfc' or 'pfc', got {kind!r}")
    params = QuadrotorParams(mass=vehicle.mass, inertia=vehicle.inertia, gravity=vehicle.gravity)
    dts = (float(periods[0]), float(periods[1]))
    models = (translational_model(params, dts[0]), rotational_model(params, dts[1]))
    designs: list[LoopLaw[Any]] = []
    tunings = (translational, rotational)
    for model, tuning, lim in zip(models, tunings, _limits(vehicle), strict=True):
        if kind == "rpfc":
            designs.append(
                design_rpfc(
                    model,
                    time_constant=tuning.time_constant,
                    switching_matrix=paper_switching_matrix(),
                    sigma_time_constant=tuning.sigma_time_constant,
                    sigma_reference="zero",
                    coincidence_times=tuning.coincidence_times,
                    sigma_coincidence_times=tuning.sigma_coincidence_times,
                    input_limits=lim,
                    anti_windup="applied",
                )
            )
        else:
            designs.append(
                design_pfc(
                    model,
                    time_constant=tuning.time_constant,
                    coincidence_times=tuning.coincidence_times,
                    input_limits=lim,
                )
            )
    return designs[0], designs[1]


def crazyflie_design(
    vehicle: CrazyflieVehicle,
    kind: str = "rpfc",
    translational: LoopTuning = TRANSLATIONAL,
    rotational: LoopTuning = ROTATIONAL,
    periods: tuple[float, float] = FIRMWARE_PERIODS,
) -> CrazyflieDesign:
    """The gain form of :func:`loop_designs` (module docstring).

    Raises
    ------
    ScenarioError
        Unknown ``kind``.

    Examples
    --------
    >>> from rpfc.quadrotor.cf_vehicles import vehicle
    >>> d = crazyflie_design(vehicle("cf21B_500"))
    >>> d.translational_dt, d.rotational_dt, d.translational[0].is_rpfc
    (0.01, 0.002, True)
    """
    t, r = loop_designs(vehicle, kind, translational, rotational, periods)
    return CrazyflieDesign(
        kind,
        (gain_pack(t), limit_pack(t)),
        (gain_pack(r), limit_pack(r)),
        t.model.dt,
        r.model.dt,
        vehicle.mass,
        vehicle.gravity,
    )


def yaw_attitude_command_into(f_u: Any, psi_c: float, p: Any, f_rot: Any, eta_c: Any) -> float:
    """Write ``eta_c = (Phi_c, Theta_c, Psi_c)`` for a yaw command; return the thrust F_z.

    The paper's generator (:func:`~rpfc.quadrotor.cascade.attitude_command_into`, eqs. 76,
    82-85) assumes ``Psi_c = 0``. For a yaw command the desired force is turned into the
    commanded-yaw frame, ``f' = Rz(Psi_c)^T f``, the paper's generator gives ``(Phi_c,
    Theta_c)`` and F_z from ``f'``, and ``Psi_c`` is the command: then ``-F_z R(eta_c) e3 =
    Rz(Psi_c) (-F_z R(Phi_c, Theta_c, 0) e3) = Rz(Psi_c) f' = f``. ``Rz`` leaves the vertical
    force, hence ``M g`` of eq. 76, unchanged, so ``f_u`` is turned. With ``Psi_c = 0`` it is
    the paper's generator itself (bit for bit). Numba-ready (no allocation).

    Parameters
    ----------
    f_u : ndarray, shape (3,)
        The translational law's output, N (NED).
    psi_c : float
        Yaw command, rad (NED, nose right positive).
    p : ndarray
        Packed vehicle parameters (``P_M``, ``P_G`` used).
    f_rot : ndarray, shape (3,)
        Work array: ``Rz(Psi_c)^T f_u`` on return (unused when ``psi_c == 0``).
    eta_c : ndarray, shape (>= 3,)
        Written: the attitude command, rad.

    Returns
    -------
    float
        F_z, N.
    """
    if psi_c == 0.0:
        return attitude_command_into(f_u, p, eta_c)  # (85): the paper's case
    c = math.cos(psi_c)
    s = math.sin(psi_c)
    f_rot[0] = c * f_u[0] + s * f_u[1]  # Rz(Psi_c)^T f_u
    f_rot[1] = c * f_u[1] - s * f_u[0]
    f_rot[2] = f_u[2]
    fz = attitude_command_into(f_rot, p, eta_c)
    eta_c[2] = psi_c
    return fz


def wrap_yaw_command(psi_c: float, psi: float) -> float:
    """The yaw command ``psi_c + 2 pi k`` nearest the yaw ``psi``: its error in (-pi, pi].

    The attitude law is linear in Psi; this makes it turn the short way. ``psi_c`` itself
    when the error ``psi_c - psi`` is already in (-pi, pi] (so yaw 0 near level is unchanged).

    Parameters
    ----------
    psi_c, psi : float
        Yaw command and measured yaw, rad.

    Returns
    -------
    float
        rad.
    """
    e = psi_c - psi
    if -math.pi < e <= math.pi:
        return psi_c
    return psi_c - 2.0 * math.pi * math.ceil((e - math.pi) / (2.0 * math.pi))
