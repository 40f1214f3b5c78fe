"""The Crazyflie presets, under their former name: their home is
:mod:`rpfc.quadrotor.cf_vehicles` (below :mod:`rpfc.sim`, so the flight engines fly them)."""

from rpfc.quadrotor.cf_vehicles import (
    DRONE_MODELS_VERSION,
    RPM,
    VEHICLES,
    CrazyflieVehicle,
    vehicle,
)

__all__ = ["DRONE_MODELS_VERSION", "RPM", "VEHICLES", "CrazyflieVehicle", "vehicle"]
