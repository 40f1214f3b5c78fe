"""The Crazyflie 2.x: vehicle presets of four identified variants, their first-principles
plant in rpfc's state convention, and the flight firmware's own controllers, built from a
checkout the user names and stepped from rpfc's state through one conventions module.

- :mod:`rpfc.quadrotor.cf_vehicles` (also :mod:`rpfc.crazyflie.vehicles`): the presets
  (:func:`vehicle`, :data:`VEHICLES`).
- :mod:`rpfc.quadrotor.cf_plant` (also :mod:`rpfc.crazyflie.dynamics`): the derivative (x
  frame, quadratic rotor curves, drag) and the x-frame mixer; the flight engines of
  :mod:`rpfc.sim` fly it on a ``[vehicle] preset`` scenario (:mod:`rpfc.sim.xframe`).
- :mod:`rpfc.crazyflie.firmware`: the SWIG extension of the firmware's controllers
  (:mod:`rpfc.crazyflie.toolchain`: its tools and the firmware's kbuild step).
- :mod:`rpfc.crazyflie.conventions`: rpfc's state in the firmware's frames and units.
- :mod:`rpfc.crazyflie.adapters`: one ``reset()``/``step()`` adapter per firmware controller.
- :mod:`rpfc.crazyflie.library`: rpfc's RPFC and PFC designed for a preset
  (:mod:`rpfc.quadrotor.cf_design`), behind the same interface.
- :mod:`rpfc.crazyflie.flight`: the flight loop (1 kHz tick, RK4 plant, the standard
  setpoints, metrics and status).
- :mod:`rpfc.crazyflie.compare`: the comparison table and Monte Carlo of
  ``rpfc compare --vehicle``.
"""

from rpfc.crazyflie.adapters import (
    ADAPTERS,
    BrescianiniController,
    FirmwareController,
    FirmwareOutput,
    LeeController,
    MellingerController,
    PidController,
    firmware_for,
)
from rpfc.crazyflie.firmware import (
    FirmwareBuild,
    FirmwareCheckoutError,
    FirmwareToolError,
    build_extension,
    load_extension,
)
from rpfc.quadrotor.cf_plant import (
    crazyflie_derivative,
    crazyflie_derivative_into,
    crazyflie_hover_state,
    crazyflie_parameters,
)
from rpfc.quadrotor.cf_vehicles import VEHICLES, CrazyflieVehicle, vehicle

__all__ = [
    "ADAPTERS",
    "VEHICLES",
    "BrescianiniController",
    "CrazyflieVehicle",
    "FirmwareBuild",
    "FirmwareCheckoutError",
    "FirmwareController",
    "FirmwareOutput",
    "FirmwareToolError",
    "LeeController",
    "MellingerController",
    "PidController",
    "build_extension",
    "crazyflie_derivative",
    "crazyflie_derivative_into",
    "crazyflie_hover_state",
    "crazyflie_parameters",
    "firmware_for",
    "load_extension",
    "vehicle",
]
