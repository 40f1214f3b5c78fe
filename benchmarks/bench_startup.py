"""Start-up of the ``rpfc`` command: ``rpfc --version`` and ``rpfc --help`` against
``python -c "import numpy"``, in the same run.

Each command runs ``REPEATS`` times (interleaved rounds) in a fresh interpreter (the
console script of this environment, with this checkout first on ``PYTHONPATH``); the
median wall time of each is printed, and the ratios to ``import numpy``. The goal:
``rpfc --version`` within 2x of ``import numpy`` (neither loads numba, scipy or pydantic:
tests/unit/test_imports.py).

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_startup.py

Measured on the 2-core development machine (shared by several jobs, so the ratios are the
numbers to read; under a load average of 5-8 the ratio of ``--version`` read 1.2-1.9):

    ====================  ===========  ================
    command               median, ms   / import numpy
    ====================  ===========  ================
    python -c pass        8            0.13
    import numpy          63           1
    rpfc --version        102          1.63
    rpfc --help           182          2.90
    ====================  ===========  ================

Before the names were imported on first use, ``rpfc --version`` took 1443 ms (24.6x) and
``rpfc --help`` 993 ms (17x) in the same conditions: both loaded numba, scipy and pydantic.
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPEATS = 9


def median_seconds(cmds: dict[str, list[str]], repeats: int = REPEATS) -> dict[str, float]:
    """The median wall time of each command over ``repeats`` rounds, s; each round runs
    every command once (interleaved, so that a change of the machine's load shifts them
    alike)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    times: dict[str, list[float]] = {name: [] for name in cmds}
    for _ in range(repeats):
        for name, cmd in cmds.items():
            start = time.perf_counter()
            subprocess.run(cmd, capture_output=True, check=True, env=env)
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) for name, t in times.items()}


def startup_commands() -> dict[str, list[str]]:
    """The commands timed: an empty interpreter, ``import numpy`` and the ``rpfc``
    console script of this environment with ``--version`` and ``--help``."""
    rpfc = shutil.which("rpfc") or str(Path(sys.executable).with_name("rpfc"))
    return {
        "python -c pass": [sys.executable, "-c", "pass"],
        "import numpy": [sys.executable, "-c", "import numpy"],
        "rpfc --version": [rpfc, "--version"],
        "rpfc --help": [rpfc, "--help"],
    }


def main() -> None:
    times = median_seconds(startup_commands())
    numpy = times["import numpy"]
    print(f"machine: {os.cpu_count()} cores; {REPEATS} interleaved runs each, median")
    print(f"{'command':<18} {'ms':>8} {'/ import numpy':>16}")
    for name, seconds in times.items():
        print(f"{name:<18} {1e3 * seconds:>8.0f} {seconds / numpy:>16.2f}")
    ratio = times["rpfc --version"] / numpy
    verdict = "met" if ratio <= 2 else "NOT met"
    print(f"rpfc --version / import numpy = {ratio:.2f} (goal <= 2): {verdict}")


if __name__ == "__main__":
    main()
