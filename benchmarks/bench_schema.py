"""Per-run cost of applying campaign parameters to the base scenario.

Prints the microseconds per run of :func:`rpfc.campaign.apply_parameters` (the median of
five passes over the runs) for the two shipped campaigns: the disturbance sweep (a grid:
controller kind, condition and disturbance scale) and the vehicle Monte Carlo (controller
kind and three mismatch factors drawn per run), each repeated to 10,000 runs.

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_schema.py

Measured on the 2-core development machine (shared), us per run:

    ========================  ==========================  =======================
    campaign                  before (hand-written paths)  declared schema (now)
    ========================  ==========================  =======================
    paper-disturbance-sweep   437 - 622                    22
    vehicle-monte-carlo       287 - 288                    10
    ========================  ==========================  =======================

"before": the dataclass ``replace`` fast path and, for ``condition``, a TOML-dict round
trip through the scenario parser; "now": each touched section validated once by its
pydantic declaration.
"""

from __future__ import annotations

import itertools
import statistics
import time
from pathlib import Path

from rpfc.campaign import apply_parameters, load_campaign

ROOT = Path(__file__).resolve().parents[1]
RUNS = 10_000


def per_run_us(name: str) -> float:
    spec = load_campaign(ROOT / "campaigns" / f"{name}.toml")
    runs = list(itertools.islice(itertools.cycle(spec.runs()), RUNS))
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        for run in runs:
            apply_parameters(spec.base, run.parameters)
        times.append((time.perf_counter() - t0) / RUNS * 1e6)
    return statistics.median(times)


def main() -> None:
    for name in ("paper-disturbance-sweep", "vehicle-monte-carlo"):
        print(
            f"{name:26s} apply_parameters: {per_run_us(name):8.1f} us per run "
            f"(median of 5 x {RUNS} runs)"
        )


if __name__ == "__main__":
    main()
