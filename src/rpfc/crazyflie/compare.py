"""RPFC, PFC and the firmware's controllers side by side on one Crazyflie.

:func:`compare_crazyflie` flies each controller (:data:`CONTROLLERS`) through each
standard flight of :data:`COMPARE_SETPOINTS` (by default; any of
:data:`rpfc.crazyflie.flight.SETPOINTS`) on the preset, then a Monte
Carlo of ``n`` perturbed vehicles per controller: mass and each principal inertia drawn
uniformly within +-20 % (seeded; the same draws for every controller), each flying the
0.5 m step (:data:`MONTE_CARLO_SETPOINT`); a flight whose status is not ``"ok"`` counts as
a failure. A controller that fails (Brescianini's NaN, a divergence) is a status in the
table, never an exception.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from rpfc.crazyflie.adapters import ADAPTERS, FirmwareController, firmware_for
from rpfc.crazyflie.flight import SETPOINTS, fly
from rpfc.crazyflie.library import RpfcController
from rpfc.errors import ScenarioError
from rpfc.io import atomic_write_text
from rpfc.quadrotor.cf_vehicles import CrazyflieVehicle, vehicle

__all__ = [
    "COMPARE_SETPOINTS",
    "CONTROLLERS",
    "MONTE_CARLO_SETPOINT",
    "PERTURBATION",
    "CrazyflieComparison",
    "check_crazyflie_controllers",
    "compare_crazyflie",
    "perturbed_vehicles",
]

#: Every controller name ``rpfc compare --vehicle`` knows.
CONTROLLERS = ("rpfc", "pfc", *ADAPTERS)
#: The flights of the comparison table by default (the yaw flight is asked by name).
COMPARE_SETPOINTS = ("hover", "step", "figure8", "gust")
#: The flight of the Monte Carlo.
MONTE_CARLO_SETPOINT = "step"
#: The Monte Carlo's relative half-width on the mass and each inertia.
PERTURBATION = 0.2


def check_crazyflie_controllers(names: Sequence[str]) -> list[str]:
    """The controller names, checked (:data:`CONTROLLERS`, at least one, no repeats).

    Raises
    ------
    ScenarioError
        Naming the unknown controller.
    """
    out = [n.strip() for n in names if n.strip()]
    if not out:
        raise ScenarioError(f"controllers: name at least one of {', '.join(CONTROLLERS)}")
    for n in out:
        if n not in CONTROLLERS:
            raise ScenarioError(
                f"controllers: unknown Crazyflie controller {n!r}; one of {', '.join(CONTROLLERS)}"
            )
    twice = list(dict.fromkeys(n for i, n in enumerate(out) if n in out[:i]))
    if twice:
        raise ScenarioError(
            f"controllers: {', '.join(twice)} given twice; each controller is flown once"
        )
    return out


def perturbed_vehicles(base: CrazyflieVehicle, n: int, seed: int = 0) -> list[CrazyflieVehicle]:
    """``n`` copies of ``base`` with the mass and each inertia times ``U(0.8, 1.2)``.

    Examples
    --------
    >>> vs = perturbed_vehicles(vehicle("cf21B_500"), 3, seed=1)
    >>> all(0.8 <= v.mass / 0.04338 <= 1.2 for v in vs), len(vs)
    (True, 3)
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ScenarioError(f"monte_carlo must be a whole number >= 0, got {n!r}")
    rng = np.random.default_rng(seed)
    f = rng.uniform(1.0 - PERTURBATION, 1.0 + PERTURBATION, (n, 4))
    return [
        replace(
            base,
            mass=base.mass * float(r[0]),
            inertia=(
                base.inertia[0] * float(r[1]),
                base.inertia[1] * float(r[2]),
                base.inertia[2] * float(r[3]),
            ),
        )
        for r in f
    ]


@dataclass
class CrazyflieComparison:
    """The table of :func:`compare_crazyflie`.

    Attributes
    ----------
    vehicle : str
    rows : list of dict
        One per controller and setpoint: ``controller, setpoint, status, ise`` (m^2 s),
        ``max_tilt`` (deg), ``saturation`` (share).
    monte_carlo : int
        Vehicles per controller.
    failures : dict
        Controller -> failed Monte Carlo flights.
    seed : int
    """

    vehicle: str
    rows: list[dict[str, object]] = field(default_factory=list)
    monte_carlo: int = 0
    failures: dict[str, int] = field(default_factory=dict)
    seed: int = 0

    def markdown(self) -> str:
        """The table as Markdown (one row per controller and setpoint)."""
        head = (
            "| controller | setpoint | status | position ISE (m² s) | max tilt (deg) | saturation |"
        )
        lines = [head, "|---|---|---|---:|---:|---:|"]
        for r in self.rows:
            lines.append(
                f"| {r['controller']} | {r['setpoint']} | {r['status']} | {_g(r['ise'])} | "
                f"{_g(r['max_tilt'], 3)} | {_g(r['saturation'], 3)} |"
            )
        if self.monte_carlo:
            lines += [
                "",
                f"Monte Carlo ({self.monte_carlo} vehicles, mass and inertia +-20 %, seed "
                f"{self.seed}, {MONTE_CARLO_SETPOINT}): failures per controller",
                "",
                "| controller | failures |",
                "|---|---:|",
            ]
            lines += [f"| {c} | {k} / {self.monte_carlo} |" for c, k in self.failures.items()]
        return "\n".join(lines) + "\n"

    def csv(self) -> str:
        """The table as CSV (Monte Carlo failures as a column, per controller)."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["vehicle", "controller", "setpoint", "status", "ise_m2s", "max_tilt_deg",
                    "saturation", "mc_failures", "mc_vehicles"])  # fmt: skip
        for r in self.rows:
            c = str(r["controller"])
            w.writerow([self.vehicle, c, r["setpoint"], r["status"], r["ise"], r["max_tilt"],
                        r["saturation"], self.failures.get(c, ""), self.monte_carlo])  # fmt: skip
        return buf.getvalue()

    def write(self, out: str | os.PathLike[str]) -> dict[str, Path]:
        """Write ``crazyflie.md`` and ``crazyflie.csv`` into the folder ``out`` (atomic)."""
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        paths = {"md": folder / "crazyflie.md", "csv": folder / "crazyflie.csv"}
        atomic_write_text(paths["md"], self.markdown())
        atomic_write_text(paths["csv"], self.csv())
        return paths


def _g(v: object, digits: int = 4) -> str:
    return f"{v:.{digits}g}" if isinstance(v, float) and math.isfinite(v) else str(v)


def _controller(name: str, cf: object, v: CrazyflieVehicle) -> FirmwareController:
    if name in ("rpfc", "pfc"):
        return RpfcController(cf, v, name)  # type: ignore[arg-type]
    return ADAPTERS[name](cf, v)  # type: ignore[arg-type]


def compare_crazyflie(
    vehicle_name: str,
    controllers: Sequence[str] = CONTROLLERS,
    firmware: str | os.PathLike[str] | None = None,
    *,
    setpoints: Sequence[str] = COMPARE_SETPOINTS,
    monte_carlo: int = 0,
    seed: int = 0,
    cache_dir: str | os.PathLike[str] | None = None,
) -> CrazyflieComparison:
    """Fly ``controllers`` on the preset ``vehicle_name`` (module docstring).

    Raises
    ------
    ScenarioError
        Unknown vehicle, controller or setpoint, or a bad ``monte_carlo``.
    rpfc.crazyflie.firmware.FirmwareCheckoutError, FirmwareToolError
        The firmware extension cannot be built.
    """
    v = vehicle(vehicle_name)
    names = check_crazyflie_controllers(controllers)
    for s in setpoints:
        if s not in SETPOINTS:
            raise ScenarioError(f"unknown Crazyflie setpoint {s!r}; one of {', '.join(SETPOINTS)}")
    plants = perturbed_vehicles(v, monte_carlo, seed)
    cf = firmware_for(v, firmware, cache_dir)
    res = CrazyflieComparison(vehicle=v.name, monte_carlo=monte_carlo, seed=seed)
    for name in names:
        ctrl = _controller(name, cf, v)
        for s in setpoints:
            f = fly(ctrl, v, s)
            res.rows.append(
                {
                    "controller": name,
                    "setpoint": s,
                    "status": f.status,
                    "ise": f.ise,
                    "max_tilt": f.max_tilt,
                    "saturation": f.saturation,
                }
            )
        if monte_carlo:
            res.failures[name] = sum(
                not fly(ctrl, v, MONTE_CARLO_SETPOINT, plant=p).ok for p in plants
            )
    return res
