"""Campaign throughput: flights per second serial, process pool and Dask.

OPENBLAS_NUM_THREADS=1 python benchmarks/bench_campaign.py [--flights 10000]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rpfc.campaign import load_campaign, run_campaign


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--flights", type=int, default=2000, help="paper-length flights per mode")
    ap.add_argument("--modes", default="serial,pool,dask")
    args = ap.parse_args()
    spec = load_campaign(
        {
            "name": "bench",
            "base": "paper-rpfc-condition2",
            "seed": 1,
            "grid": {"controller.kind": ["pfc", "rpfc"]},
            "random": {
                "draws": args.flights // 2,
                "paired": True,
                "mismatch.mass": {"uniform": [0.95, 1.2]},
                "disturbance.scale": {"uniform": [0.0, 1.0]},
            },
        }
    )
    print(
        f"{spec.size} paper-length flights (100 s, 10,001 samples, RK4) per mode, "
        f"{os.cpu_count()} cores"
    )
    # warm the numba cache in this process
    run_campaign(
        load_campaign({"name": "warm", "base": "paper-pfc-condition1"}),
        tempfile.mkdtemp(),
        plots=False,
    )
    cores = os.cpu_count() or 1
    for mode in args.modes.split(","):
        out = tempfile.mkdtemp(prefix=f"rpfc-bench-{mode}-")
        kw: dict = {}
        if mode == "pool":
            kw["workers"] = cores
        elif mode == "dask":
            kw["dask_local"] = cores
        t0 = time.perf_counter()
        res = run_campaign(spec, out, plots=False, **kw)
        wall = time.perf_counter() - t0
        shutil.rmtree(out, ignore_errors=True)
        print(
            f"  {res.mode:14} {res.flown / res.seconds:8.0f} flights/s in the run loop, "
            f"{wall:6.2f} s wall incl. start-up and output ({res.flown / wall:6.0f} flights/s)"
        )


if __name__ == "__main__":
    main()
