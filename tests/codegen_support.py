"""Shared by the C export tests: flight-controller designs with rotor limits (the flight
export refuses a design without them)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import rpfc
from rpfc.quadrotor.cascade import FlightControllerDesign
from rpfc.quadrotor.limits import CascadeLimits

ROOT = Path(__file__).resolve().parents[1]
#: Rotor limits, tables appended to a paper scenario file (the paper's vehicle: hover at
#: 495.1 rad/s; these bounds and the 80 deg tilt limit never act in the paper flights).
WIDE_LIMITS_TOML = (
    "\n[actuators]\nomega_min = 50.0\nomega_max = 2000.0\n\n"
    "[limits]\nmax_tilt = 80.0\nthrust_min = 0.0\nthrust_max = 1.0\n"
)


def paper_with_limits(kind: str = "rpfc", condition: int = 2) -> FlightControllerDesign:
    """The paper's loops (unchanged) with wide cascade limits: rotors 50..2000 rad/s, tilt
    80 deg, thrust from the rotors' least to their full thrust."""
    d = rpfc.paper_scenario(kind, condition).flight_controller()
    cl = d.params.lift_coefficient
    lim = CascadeLimits(
        max_tilt=math.radians(80.0),
        min_thrust=4.0 * cl * 50.0**2,
        max_thrust=4.0 * cl * 2000.0**2,
        omega_min=50.0,
        omega_max=2000.0,
    )
    return dataclasses.replace(d, limits=lim)


def limits_scenario() -> rpfc.Scenario:
    """scenarios/realistic-limits.toml: rotors 100..700 rad/s, 45 deg tilt."""
    return rpfc.load_scenario(ROOT / "scenarios" / "realistic-limits.toml")


def paper_file_with_limits(tmp: Path, kind: str = "rpfc", condition: int = 2) -> Path:
    """A copy of the paper scenario file with :data:`WIDE_LIMITS_TOML` appended."""
    src = ROOT / "scenarios" / f"paper-{kind}-condition{condition}.toml"
    out = tmp / f"paper-{kind}-{condition}-limits.toml"
    out.write_text(src.read_text() + WIDE_LIMITS_TOML)
    return out
