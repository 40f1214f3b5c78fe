"""Speed of one flight through rpfc.simulate and of the campaign kernels, with the targets.

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_speed.py
    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_speed.py --before 3cab4a1   # + old compile

Prints, in one run (ratios from interleaved repeats, so a shared machine slows both
sides alike; CPU times per core where a single thread works):

1. the bare compiled kernel of a paper flight (ns per step) and a warm ``rpfc.simulate``
   of the same flight (ms), and their ratio (target <= 1.15);
2. flights/s per core of the per-flight campaign kernel ("per-flight", the reference)
   and of the lockstep kernel with the IEEE library functions and with the vector ones
   (``maths="vector"``) at N = 1, 8, 64, 256 paper-length flights (targets at N = 256:
   >= 2.5x and >= 3.5x), the CPU time per core of 10,000 flights at the best rate, and
   the ceiling set by the IEEE library functions: the special-function calls of a
   sample alone (:mod:`_special_functions`);
3. the 10,000-flight paper-length campaign with 1 and 2 worker processes: wall time
   and CPU time (target on 2 cores: <= 12 CPU s per core; the CPU time of this process
   and of every worker it reaped, start-up and outputs included); and the harness's
   per-flight work, measured on the same campaign flown serially on one thread: the CPU
   time inside the chunks' computation (``compute_chunk``: each run's scenario, the
   packing, the judging, the rows) minus the CPU time inside its kernel calls
   (:func:`~rpfc.sim.lockstep.fly_runs`), plus the expansion of the runs, each timed
   around its calls in the same run, over the kernel's CPU time (target < 5 %); the
   rest of the serial campaign (loading it, the chunk files and manifest, the results
   and summary files) is printed beside it;
4. the compile time from an empty numba cache (fresh process, CPU seconds) of
   ``simulate`` plus the campaign kernel, lockstep vs per-flight; with ``--before REV``
   also that of the package at git revision REV (target: <= 1.25x);
5. the start-up of the ``rpfc`` command: ``rpfc --version`` and ``rpfc --help`` against
   ``python -c "import numpy"``, interleaved, fresh interpreters (:mod:`bench_startup`;
   target: ``rpfc --version`` <= 2x ``import numpy``).

Every line with a target ends in PASS or FAIL.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from _special_functions import special_functions_ns
from bench_startup import median_seconds as startup_seconds
from bench_startup import startup_commands

import rpfc
from rpfc.campaign import batch, load_campaign, run_campaign, runner
from rpfc.campaign.batch import fly_batch
from rpfc.sim import compiled
from rpfc.sim.lockstep import fly_block_of_one
from rpfc.sim.packing import flight_extras, pack_runs, run_outputs

ROOT = Path(__file__).resolve().parents[1]
TARGET_SIMULATE = 1.15
TARGET_LOCKSTEP = 2.5  # IEEE library functions
TARGET_VECTOR = 3.5  # the vector special functions (rpfc._vecmath)
TARGET_CAMPAIGN_S = 12.0
TARGET_HARNESS = 0.05  # the harness's CPU per flight / the kernel's
TARGET_COMPILE = 1.25
TARGET_STARTUP = 2.0  # rpfc --version / python -c "import numpy"


def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def campaign_spec(flights: int):
    """The paper-length campaign of benchmarks/bench_campaign.py (PFC and RPFC, mass
    mismatch and disturbance scale drawn)."""
    return load_campaign(
        {
            "name": "bench-speed",
            "base": "paper-rpfc-condition2",
            "seed": 1,
            "grid": {"controller.kind": ["pfc", "rpfc"]},
            "random": {
                "draws": max(1, flights // 2),
                "paired": True,
                "mismatch.mass": {"uniform": [0.95, 1.2]},
                "disturbance.scale": {"uniform": [0.0, 1.0]},
            },
        }
    )


def simulate_vs_kernel(repeats: int) -> tuple[float, float, int]:
    """Median bare-kernel and simulate() CPU times (s) of the RPFC Condition 2 flight
    (one thread works: CPU time is wall time on a quiet core)."""
    s = rpfc.paper_scenario("rpfc", 2)
    rpfc.simulate(s)
    inputs, _ = pack_runs([s], strict=True)
    outputs, extras = run_outputs(1), flight_extras(s, record=True)
    fly_block_of_one(inputs, outputs, extras)
    bare, full = [], []
    for _ in range(repeats):
        t0 = time.process_time()
        fly_block_of_one(inputs, outputs, extras)
        bare.append(time.process_time() - t0)
        t0 = time.process_time()
        rpfc.simulate(s)
        full.append(time.process_time() - t0)
    return float(np.median(bare)), float(np.median(full)), int(inputs.K[0])


#: The kernels compared: (name, fly_batch kernel, special functions).
KERNELS = (
    ("per-flight", "per-flight", "ieee"),
    ("lockstep", "lockstep", "ieee"),
    ("lockstep+vector", "lockstep", "vector"),
)


def throughput(scenarios: list, repeats: int) -> tuple[dict[str, float], dict[str, list[float]]]:
    """Flights per CPU second of each kernel on one thread (interleaved repeats), and
    each kernel's ratio to the per-flight kernel in each repeat (the spread the machine's
    speed gives a ratio of medians)."""
    times: dict[str, list[float]] = {name: [] for name, _, _ in KERNELS}
    for _ in range(repeats):
        for name, kernel, maths in KERNELS:
            t0 = time.process_time()
            fly_batch(scenarios, threads=1, kernel=kernel, maths=maths)
            times[name].append(time.process_time() - t0)
    rates = {k: len(scenarios) / float(np.median(v)) for k, v in times.items()}
    first = times["per-flight"]
    each = {k: [a / b for a, b in zip(first, v, strict=True)] for k, v in times.items()}
    return rates, each


def _cpu_seconds() -> float:
    """CPU time of this process and of its reaped children (the pool's workers), s."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def campaign_wall(
    flights: int, workers: int | None, threads: int | None = None
) -> tuple[float, float]:
    """Wall time and CPU time (this process and the workers) of a campaign, s: a process
    pool of ``workers``, or serial with ``threads`` numba threads."""
    out = tempfile.mkdtemp(prefix="rpfc-bench-speed-")
    try:
        c0, t0 = _cpu_seconds(), time.perf_counter()
        run_campaign(campaign_spec(flights), out, plots=False, workers=workers, threads=threads)
        return time.perf_counter() - t0, _cpu_seconds() - c0
    finally:
        shutil.rmtree(out, ignore_errors=True)


def harness_share(flights: int) -> tuple[float, float, float, float]:
    """CPU s of a serial one-thread campaign: (all of it, inside the kernel calls, inside
    the chunks' computation, the expansion of its runs), measured in the same run.
    :func:`~rpfc.sim.lockstep.fly_runs` (what ``fly_batch`` calls) and
    :func:`~rpfc.campaign.chunk.compute_chunk` are timed around each call; the expansion
    (:meth:`~rpfc.campaign.spec.CampaignSpec.runs`) on a fresh copy of the campaign."""
    inside = {"kernel": 0.0, "chunks": 0.0}

    def timed(fn: Any, what: str) -> Any:
        def call(*args: Any, **kwargs: Any) -> Any:
            t0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                inside[what] += time.process_time() - t0

        return call

    kernel, chunk = batch.fly_runs, runner.compute_chunk
    batch.fly_runs, runner.compute_chunk = timed(kernel, "kernel"), timed(chunk, "chunks")
    try:
        _, cpu = campaign_wall(flights, None, threads=1)
    finally:
        batch.fly_runs, runner.compute_chunk = kernel, chunk
    fresh = dataclasses.replace(campaign_spec(flights))  # nothing expanded yet
    t0 = time.process_time()
    fresh.runs()
    return cpu, inside["kernel"], inside["chunks"], time.process_time() - t0


COLD = """
import resource, sys, time
t0 = time.perf_counter()
import rpfc
from rpfc.campaign import batch
from rpfc.campaign.batch import fly_batch
s = rpfc.paper_scenario("rpfc", 2)
rpfc.simulate(s, engine="compiled")
KERNEL
r = resource.getrusage(resource.RUSAGE_SELF)
print(r.ru_utime + r.ru_stime, time.perf_counter() - t0)
"""


def cold_compile(src: Path, kernel: str | None) -> tuple[float, float]:
    """(CPU s, wall s) of import + first simulate + first campaign batch in a fresh
    process with an empty numba cache; ``kernel`` None: the package as it was (no
    kernel option)."""
    batch = (
        "fly_batch([s, s], threads=1)"
        if kernel is None
        else f"fly_batch([s, s], threads=1, kernel={kernel!r})"
    )
    cache = tempfile.mkdtemp(prefix="rpfc-numba-cold-")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(src))
    try:
        out = subprocess.run(
            [sys.executable, "-c", COLD.replace("KERNEL", batch)],
            env=env,
            check=True,
            capture_output=True,
            text=True,
            cwd=tempfile.gettempdir(),
        ).stdout.split()
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    return float(out[-2]), float(out[-1])


def before_source(rev: str) -> Path:
    """The package's src/ at git revision ``rev`` in a temporary folder."""
    dest = Path(tempfile.mkdtemp(prefix="rpfc-before-"))
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", rev, "src"], check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    return dest / "src"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=15, help="simulate/kernel repeats")
    ap.add_argument("--campaign-flights", type=int, default=10_000)
    ap.add_argument("--skip-campaign", action="store_true")
    ap.add_argument("--skip-compile", action="store_true")
    ap.add_argument("--skip-startup", action="store_true")
    ap.add_argument("--before", metavar="REV", help="also time the compile of revision REV")
    args = ap.parse_args()
    print(
        f"machine: {os.cpu_count()} cores; numba {compiled.numba.__version__}; "
        "OPENBLAS_NUM_THREADS=" + os.environ["OPENBLAS_NUM_THREADS"]
    )
    results: list[str] = []

    # 1. simulate() against the bare kernel
    bare, full, K = simulate_vs_kernel(args.repeats)
    ratio = full / bare
    print("\n1. RPFC paper flight (Condition 2, 100 s, 10,001 samples, RK4), warm:")
    print(f"   bare compiled kernel  {bare * 1e3:7.2f} ms  ({bare / K * 1e9:5.0f} ns per step)")
    print(f"   rpfc.simulate()       {full * 1e3:7.2f} ms")
    line = f"simulate() / bare kernel = {ratio:.3f} (target <= {TARGET_SIMULATE})"
    print(f"   {line}  {verdict(ratio <= TARGET_SIMULATE)}")
    results.append(f"{line}  {verdict(ratio <= TARGET_SIMULATE)}")

    # 2. flights per second per core
    spec = campaign_spec(256)
    pool = [spec.scenario(run) for run in spec.runs()[:256]]
    for _, kernel, maths in KERNELS:
        fly_batch(pool[:2], threads=1, kernel=kernel, maths=maths)
    print("\n2. paper-length flights per CPU second, one thread (the campaign's flights):")
    print("       N   per-flight   lockstep   ratio   lockstep+vector   ratio")
    ratios = {"lockstep": 0.0, "lockstep+vector": 0.0}
    for n in (1, 8, 64, 256):
        rate, each = throughput(pool[:n], repeats=max(3, 32 // n))
        ratios = {k: rate[k] / rate["per-flight"] for k in ratios}
        print(
            f"   {n:5d}   {rate['per-flight']:10.1f}   {rate['lockstep']:8.1f}   "
            f"{ratios['lockstep']:5.2f}x   {rate['lockstep+vector']:15.1f}   "
            f"{ratios['lockstep+vector']:5.2f}x"
        )
    for name, target in (("lockstep", TARGET_LOCKSTEP), ("lockstep+vector", TARGET_VECTOR)):
        r = ratios[name]
        line = f"{name} / per-flight at N = 256 = {r:.2f}x per core (target >= {target})"
        spread = f"{min(each[name]):.2f}-{max(each[name]):.2f}x"
        print(f"   {line}  {verdict(r >= target)}; repeat by repeat {spread}")
        results.append(f"{line}  {verdict(r >= target)}")
    best = max(rate.values())
    per_core = 10_000 / best / 2
    line = (
        f"10,000 paper-length flights at the best kernel's rate: {per_core:.1f} CPU s per core "
        f"on 2 cores, kernels alone (target <= {TARGET_CAMPAIGN_S:g})"
    )
    print(f"   {line}  {verdict(per_core <= TARGET_CAMPAIGN_S)}")
    results.append(f"{line}  {verdict(per_core <= TARGET_CAMPAIGN_S)}")
    # the ceiling of any kernel that keeps the IEEE library functions
    floor_ns = special_functions_ns()
    ceiling = 1e9 / (floor_ns * 10_001)  # paper-length flights per CPU s
    print(
        f"   the special-function calls of a sample alone (_special_functions.py): "
        f"{floor_ns:.0f} ns per flight-step,\n"
        f"   i.e. at most {ceiling:.0f} flights/s per core with all other work free: "
        f"{ceiling / rate['per-flight']:.2f}x the per-flight kernel"
    )
    step_ns = {k: 1e9 / (v * 10_001) for k, v in rate.items()}  # per flight-step
    budget = step_ns["per-flight"] / TARGET_LOCKSTEP - floor_ns
    print(
        f"   {TARGET_LOCKSTEP}x leaves {budget:.0f} ns per flight-step for all the rest "
        f"(the lockstep kernel spends {step_ns['lockstep'] - floor_ns:.0f} ns on it now)"
    )
    results.append(
        f"ceiling with IEEE library functions: {ceiling / rate['per-flight']:.2f}x per core, "
        f"{10_000 / (2 * ceiling):.1f} s for 10,000 flights on 2 cores"
    )

    # 3. the 10,000-flight campaign
    if not args.skip_campaign:
        n = args.campaign_flights
        campaign_wall(4, 2)  # the pool's workers load the compiled kernels once
        print(f"\n3. {n} paper-length flights, process pool, wall incl. start-up and output:")
        walls = {}
        cpu2 = math.inf
        for workers in (1, 2):
            walls[workers], cpu = campaign_wall(n, workers)
            cpu2 = cpu
            rate = n / walls[workers]
            print(
                f"   {workers} worker(s)  {walls[workers]:6.1f} s  ({rate:5.0f} flights/s); "
                f"{cpu:6.1f} CPU s, i.e. {cpu / workers:5.1f} s on {workers} idle core(s)"
            )
        serial_cpu, kernel_cpu, chunks_cpu, expand_cpu = harness_share(n)
        per_run = chunks_cpu - kernel_cpu + expand_cpu  # building, packing, judging, rows
        rest = serial_cpu - chunks_cpu - expand_cpu  # loading, chunk files, outputs
        print(
            f"   serial, 1 thread (no worker processes to start)  {serial_cpu:6.1f} CPU s, "
            f"{kernel_cpu:6.1f} of them in the kernel calls ({kernel_cpu / n * 1e3:.2f} ms "
            f"per flight);\n   the runs' expansion, scenarios, packing, judging and rows "
            f"{per_run:.2f} s; loading, chunk files and outputs {rest:.2f} s "
            f"({rest / kernel_cpu * 100:.1f} % of the kernel's time)"
        )
        share = per_run / kernel_cpu
        line = (
            f"campaign harness per flight: {per_run / n * 1e6:.0f} us = {share * 100:.1f} % "
            f"of the kernel's time per flight (target < {TARGET_HARNESS * 100:g} %)"
        )
        print(f"   {line}  {verdict(share < TARGET_HARNESS)}")
        harness_line = f"{line}  {verdict(share < TARGET_HARNESS)}"
        target = TARGET_CAMPAIGN_S * n / 10_000
        ok = cpu2 / 2 <= target
        line = (
            f"{n} flights on 2 workers: {walls[2]:.1f} s wall, {cpu2 / 2:.1f} CPU s per core "
            f"(target <= {target:g} s per core)"
        )
        print(f"   {line}  {verdict(ok)}")
        results.append(f"{line}  {verdict(ok)}")
        results.append(harness_line)

    # 4. compile time from an empty cache
    if not args.skip_compile:
        print("\n4. import + first simulate + first campaign batch, empty numba cache:")
        src = ROOT / "src"
        new_cpu, new_wall = cold_compile(src, "lockstep")
        ref_cpu, ref_wall = cold_compile(src, "per-flight")
        print(f"   with the lockstep kernel     {new_cpu:6.1f} CPU s  ({new_wall:5.1f} s wall)")
        print(f"   with the per-flight kernel   {ref_cpu:6.1f} CPU s  ({ref_wall:5.1f} s wall)")
        base_cpu = ref_cpu
        if args.before:
            old_cpu, old_wall = cold_compile(before_source(args.before), None)
            print(f"   revision {args.before:18} {old_cpu:6.1f} CPU s  ({old_wall:5.1f} s wall)")
            base_cpu = old_cpu
        r = new_cpu / base_cpu
        what = f"revision {args.before}" if args.before else "the per-flight kernel"
        line = f"compile, lockstep / {what} = {r:.2f} (target <= {TARGET_COMPILE})"
        print(f"   {line}  {verdict(r <= TARGET_COMPILE)}")
        results.append(f"{line}  {verdict(r <= TARGET_COMPILE)}")

    # 5. start-up of the command
    if not args.skip_startup:
        times = startup_seconds(startup_commands())
        numpy_s = times["import numpy"]
        print("\n5. start-up, fresh interpreters, median of interleaved runs:")
        for name, seconds in times.items():
            print(
                f"   {name:<16} {seconds * 1e3:6.0f} ms  ({seconds / numpy_s:4.2f}x import numpy)"
            )
        r = times["rpfc --version"] / numpy_s
        line = f"rpfc --version / import numpy = {r:.2f} (target <= {TARGET_STARTUP:g})"
        print(f"   {line}  {verdict(r <= TARGET_STARTUP)}")
        results.append(f"{line}  {verdict(r <= TARGET_STARTUP)}")

    print("\nsummary:")
    for line in results:
        print(f"  {line}")


if __name__ == "__main__":
    main()
