"""Flight engine benchmarks: prints medians and ratios measured in one run.

OPENBLAS_NUM_THREADS=1 python benchmarks/bench_flight.py [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from _compiled_law import compiled_law_ns

import rpfc
from rpfc.sim import compiled


def median_time(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def subprocess_seconds(code: str, env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    scen = rpfc.paper_scenario("rpfc", 2)
    print(
        f"machine: {os.cpu_count()} cores; numba {compiled.numba.__version__}; "
        f"median of {args.repeats} repeats unless stated\n"
    )

    # 1. Whole flights
    rpfc.simulate(scen, engine="compiled")  # warm (cache load / compile)
    comp = [rpfc.simulate(scen, engine="compiled").elapsed for _ in range(args.repeats)]
    py = [rpfc.simulate(scen, engine="python").elapsed for _ in range(max(3, args.repeats // 5))]
    c_ms, p_s = 1e3 * float(np.median(comp)), float(np.median(py))
    print("100 s paper flight (RPFC, Condition 2, 10,001 samples, RK4), loop time only:")
    print(f"  python engine    {p_s * 1e3:9.1f} ms")
    print(f"  compiled engine  {c_ms:9.2f} ms   (min {1e3 * min(comp):.2f} ms)")
    print(f"  ratio            {p_s * 1e3 / c_ms:9.0f} x\n")
    from rpfc.campaign.batch import fly_batch

    fly_batch([scen])
    b = median_time(lambda: fly_batch([scen] * 20, threads=1), 5) / 20
    print(f"  metrics-only kernel (campaign path, 1 thread): {1e3 * b:.2f} ms per flight\n")

    # 2. Controller step cost
    dt = 0.01
    mt = rpfc.quadrotor.translational_model(rpfc.QuadrotorParams(), dt)
    S = rpfc.paper_switching_matrix()
    pfc = rpfc.PFC(mt, (80, 90, 150), 0.2)
    rp = rpfc.RPFC(mt, (80, 90, 150), 0.2, S, (100, 110, 200), 0.5, "zero")
    x, yc = np.full(6, 0.1), np.ones(3)
    pfc.reset(np.zeros(6))
    rp.reset(np.zeros(6))
    n = 20000

    def per_call(f) -> float:
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        return (time.perf_counter() - t0) / n * 1e6

    pd, rd = pfc.design, rp.design
    state = rpfc.rpfc_initial_state(rd, np.zeros(6))
    print("controller step (translational loop, n = 6, m = 3):")
    print(f"  PFC.step  (checked)            {per_call(lambda: pfc.step(x, yc)):7.2f} us")
    print(f"  RPFC.step (checked)            {per_call(lambda: rp.step(x, yc)):7.2f} us")
    print(
        f"  pfc_step  (check=False)        "
        f"{per_call(lambda: rpfc.pfc_step(pd, None, x, yc, check=False)):7.2f} us"
    )
    print(
        f"  rpfc_step (check=False)        "
        f"{per_call(lambda: rpfc.rpfc_step(rd, state, x, yc, check=False)):7.2f} us"
    )
    ns = compiled_law_ns(rd)
    if ns is not None:
        print(f"  RPFC law inside compiled code  {ns / 1e3:7.3f} us  ({ns:.0f} ns)\n")

    # 3. Compile time: cold (empty cache) and cached, in fresh processes
    code = (
        "import time; t0 = time.perf_counter(); import rpfc; "
        "rpfc.simulate(rpfc.paper_scenario('rpfc', 2), engine='compiled'); "
        "print(f'{time.perf_counter() - t0:.2f}')"
    )
    tmp = tempfile.mkdtemp(prefix="rpfc-numba-cache-")
    env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
    cold = subprocess_seconds(code, env)
    warm = subprocess_seconds(code, env)
    shutil.rmtree(tmp, ignore_errors=True)
    print("import + first compiled flight in a fresh process:")
    print(f"  cold cache  {cold:6.2f} s")
    print(f"  cached      {warm:6.2f} s   (ratio {cold / warm:.1f} x)\n")

    # 4. rpfc reproduce end to end, warm
    out = tempfile.mkdtemp(prefix="rpfc-reproduce-")
    cmd = [sys.executable, "-m", "rpfc.cli", "reproduce", "--out", out]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    ts = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        ts.append(time.perf_counter() - t0)
    shutil.rmtree(out, ignore_errors=True)
    print(
        f"rpfc reproduce end to end (warm, figures and report included): "
        f"median {np.median(ts):.2f} s of 3"
    )


if __name__ == "__main__":
    main()
