"""A scenario with a Crazyflie preset (``[vehicle] preset``): what it flies and packs.

A scenario whose vehicle names a preset (:data:`~rpfc.quadrotor.cf_vehicles.VEHICLES`)
flies the Crazyflie's plant (:mod:`rpfc.quadrotor.cf_plant`) in every engine's
sample (:mod:`rpfc.sim.sample_xframe`), with the library's RPFC or PFC designed for the
preset (:func:`~rpfc.quadrotor.cf_design.crazyflie_design`, both loops at the scenario's
``dt``) and the "x" frame's mixer. What such a scenario may not declare (each refused by
:func:`check_scenario`, naming the key):

- ``controller.kind`` other than ``"rpfc"`` or ``"pfc"``, and any key of
  ``[controller.translational]`` / ``[controller.rotational]`` (the design is the
  library's, derived from the preset);
- ``limits.max_tilt`` (the cascade limits and the priority mixer are the "+" frame's;
  the library's design bounds the horizontal force instead).

Every engine flies it, the Python engine included (the sample's parts un-jitted with the
Crazyflie's constants, :func:`rpfc.sim.sample_xframe.plain_parts`).

``[mismatch]`` scales the flown plant (:func:`~rpfc.quadrotor.cf_vehicles.scaled_vehicle`),
the controller keeps the preset. The functions take a validated
:class:`~rpfc.sim.specs.Scenario` (typed ``Any``: :mod:`rpfc.sim.specs` imports this
module).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.control.kernel import GainPack, LimitPack
from rpfc.errors import ScenarioError
from rpfc.quadrotor.cascade import FlightControllerDesign
from rpfc.quadrotor.cf_design import crazyflie_design, loop_designs
from rpfc.quadrotor.cf_plant import PARAMETER_SIZE, crazyflie_hover_state, crazyflie_parameters
from rpfc.quadrotor.cf_vehicles import VEHICLES, CrazyflieVehicle, scaled_vehicle
from rpfc.sim.layout import LOOP_NAMES

__all__ = [
    "XFRAME_KINDS",
    "XFRAME_ROW",
    "check_scenario",
    "clear_designs",
    "plant_crazyflie",
    "xframe_flight_controller",
    "xframe_packs",
    "xframe_rows",
]

FloatArray = NDArray[np.float64]

#: Width of a run's row of ``RunInputs.xf``: the plant's parameters, the controller's.
XFRAME_ROW = 2 * PARAMETER_SIZE
#: The controller kinds a Crazyflie scenario flies (the library's designs).
XFRAME_KINDS = ("rpfc", "pfc")


def preset_loop_error(preset: str, loop: str) -> ScenarioError:
    """The error for a ``[controller.LOOP]`` given with a Crazyflie ``preset`` (the
    scenario file's loader refuses the table whatever its keys; :func:`check_scenario` a
    Scenario whose loop differs from the defaults)."""
    return ScenarioError(
        f"controller.{loop}: a Crazyflie preset ({preset!r}) flies the library's design "
        f"derived from the preset (rpfc.quadrotor.cf_design); leave [controller.{loop}] out"
    )


def check_scenario(scenario: Any) -> None:
    """Refuse what a Crazyflie scenario cannot fly (module docstring).

    Raises
    ------
    ScenarioError
        Naming the key.
    """
    name = scenario.vehicle.preset
    if name is None:
        return
    c = scenario.controller
    if c.kind not in XFRAME_KINDS:
        raise ScenarioError(
            f"controller.kind {c.kind!r}: a Crazyflie preset ({name!r}) flies "
            f"{' or '.join(map(repr, XFRAME_KINDS))} (the library's designs)"
        )
    default = type(c)(kind=c.kind)
    for loop in LOOP_NAMES:
        if getattr(c, loop) != getattr(default, loop):
            raise preset_loop_error(name, loop)
    if scenario.limits.max_tilt is not None:
        raise ScenarioError(
            f"limits.max_tilt: not flown with a Crazyflie preset ({name!r}): the cascade "
            "limits are the '+' frame's; the library's design bounds the horizontal force"
        )


def xframe_flight_controller(scenario: Any) -> FlightControllerDesign:
    """Both loops of the library's design for the scenario's preset (at its ``dt``), as
    :meth:`~rpfc.sim.specs.Scenario.flight_controller` gives them (for the design's
    report; the "+" frame's mixer of that object is not what flies: every engine flies
    the "x" frame's, :mod:`rpfc.sim.sample_xframe`)."""
    dt = scenario.simulation.dt
    t, r = loop_designs(
        VEHICLES[str(scenario.vehicle.preset)], scenario.controller.kind, periods=(dt, dt)
    )
    return FlightControllerDesign(
        translational=t, rotational=r, params=scenario.vehicle, limits=None
    )


def plant_crazyflie(scenario: Any) -> CrazyflieVehicle:
    """The Crazyflie that flies: the preset with the scenario's ``[mismatch]``."""
    name = scenario.vehicle.preset
    if name is None:
        raise ScenarioError("vehicle.preset: this scenario flies the paper's vehicle")
    m = scenario.mismatch
    return scaled_vehicle(
        VEHICLES[name],
        mass=m.mass,
        inertia=m.inertia,
        lift_coefficient=m.lift_coefficient,
        drag_coefficient=m.drag_coefficient,
        rotor_time_constant=m.rotor_time_constant,
    )


def xframe_rows(scenario: Any) -> tuple[FloatArray, FloatArray]:
    """The initial state (hover at the origin, rotors at the plant's hover speed) and the
    row of ``RunInputs.xf`` (the plant's parameters, then the preset's) of a Crazyflie
    scenario."""
    plant = plant_crazyflie(scenario)
    known = VEHICLES[str(scenario.vehicle.preset)]
    row = np.concatenate([crazyflie_parameters(plant), crazyflie_parameters(known)])
    return crazyflie_hover_state(plant), row


@functools.lru_cache(maxsize=64)
def _design(preset: str, kind: str, dt: float) -> tuple[tuple[GainPack, LimitPack], ...]:
    d = crazyflie_design(VEHICLES[preset], kind, periods=(dt, dt))
    return d.translational, d.rotational


@functools.lru_cache(maxsize=256)
def xframe_packs(preset: str, kind: str, loop: str, dt: float) -> tuple[GainPack, LimitPack]:
    """The packs of one loop of the library's design for ``preset``, both loops at the
    period ``dt`` (s), cached.

    Examples
    --------
    >>> g, lim = xframe_packs("cf21B_500", "rpfc", "rotational", 0.002)
    >>> g.is_rpfc, bool(lim.limited)
    (True, True)
    """
    return _design(preset, kind, float(dt))[LOOP_NAMES.index(loop)]


def clear_designs() -> None:
    """Forget the cached designs."""
    xframe_packs.cache_clear()
    _design.cache_clear()
