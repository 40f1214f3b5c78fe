"""Recovery of the exported flight controller from attitude dropouts: the recovery table of
docs/guide/export-c.md.

python benchmarks/bench_faults.py

NaN on the measured Euler angles and body rates x[6..11] for 50 ms to 2 s at t = 10 s,
the generated C (host build, double) closing the loop through the Python plant, the
Python reference (rpfc.codegen.reference.FlightReference) stepped beside it on the same
inputs. Recovery: the seconds after the dropout until the position is back within 5 cm of
the fault-free flight for good (rpfc.codegen.faults.recovery_time); "lost" if never.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import rpfc
from rpfc.codegen import export_flight_controller
from rpfc.codegen.check import CFlightController, build_shared
from rpfc.codegen.faults import dropout, fly_with_faults, recovery_time
from rpfc.codegen.flight import with_rotor_limits

START, STEPS = 1000, 3000
DROPOUTS_MS = (50, 100, 250, 500, 600, 1000, 2000)


def recovery_table() -> str:
    limits = rpfc.load_scenario(
        Path(__file__).resolve().parents[1] / "scenarios/realistic-limits.toml"
    )
    paper = rpfc.paper_scenario("rpfc", 2)
    flights = (
        ("realistic limits (rotors 100..700 rad/s)", limits, limits.flight_controller()),
        ("paper loops, rotors 50..2000 rad/s", paper,
         with_rotor_limits(paper.flight_controller(), 50.0, 2000.0)),
    )  # fmt: skip
    rows = [
        "| flight | dropout | fallback | statuses C = Python | largest deviation, m "
        "| recovery, s |",
        "|---|---|---|---|---|---|",
    ]
    for label, scen, design in flights:
        lib = build_shared(export_flight_controller(design, tempfile.mkdtemp(), name="bf"))
        clean = fly_with_faults(CFlightController(lib, "bf", "double"), scen, STEPS, design=design)
        for ms in DROPOUTS_MS:
            n = round(ms / 1000 / scen.simulation.dt)
            run = fly_with_faults(
                CFlightController(lib, "bf", "double"), scen, STEPS,
                dropout(slice(6, 12), START, n), design=design,
            )  # fmt: skip
            same = bool(np.array_equal(run.status_c, run.status_ref))
            dev = float(np.linalg.norm(run.position - clean.position, axis=1).max())
            rec = recovery_time(run, clean, START + n, scen.simulation.dt)
            fallback = "held" if n <= 50 else f"held 0.5 s, hover {ms / 1000 - 0.5:g} s"
            rows.append(
                f"| {label} | {ms} ms | {fallback} | {'yes' if same else 'NO'} | "
                f"{dev:.2g} | {'lost' if math.isinf(rec) else f'{rec:.2f}'} |"
            )
    return "\n".join(rows)


if __name__ == "__main__":
    print(recovery_table())
