"""Two versions of the package's kernels timed against each other, interleaved.

    OPENBLAS_NUM_THREADS=1 python benchmarks/ab_kernels.py OLD_SRC NEW_SRC [--rounds 3]

``OLD_SRC`` and ``NEW_SRC`` are ``src`` directories of two checkouts (e.g. one made with
``git worktree add`` or ``git archive``). Each runs in its own process, kept alive;
the rounds alternate old and new, so a machine whose speed drifts slows both alike.
Each round prints, per version, the flights per CPU second (best of 3, one thread) of
the per-flight kernel, the lockstep kernel with the IEEE library and with the vector
functions at N = 64 and 256 paper-length flights, and the least CPU time of a warm
``rpfc.simulate()`` of the RPFC Condition 2 flight. Absolute rates, not only ratios:
a change is worth keeping only if it makes a kernel faster.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import json, sys, time
sys.path.insert(0, BENCH)
import numpy as np
import rpfc
from rpfc.campaign.batch import fly_batch
from bench_speed import campaign_spec

KERNELS = (("per-flight", "per-flight", "ieee"), ("lockstep", "lockstep", "ieee"),
           ("vector", "lockstep", "vector"))
spec = campaign_spec(256)
pool = [spec.scenario(run) for run in spec.runs()[:256]]
for _, kernel, maths in KERNELS:
    fly_batch(pool[:2], threads=1, kernel=kernel, maths=maths)
s = rpfc.paper_scenario("rpfc", 2)
rpfc.simulate(s)
print(json.dumps({"ready": rpfc.__file__}), flush=True)
for line in sys.stdin:
    out = {}
    for n in SIZES:
        for name, kernel, maths in KERNELS:
            best = min(
                (lambda t0: (fly_batch(pool[:n], threads=1, kernel=kernel, maths=maths),
                             time.process_time() - t0)[1])(time.process_time())
                for _ in range(3)
            )
            out[f"{name}@{n}"] = n / best
    sim = []
    for _ in range(15):
        t0 = time.process_time()
        rpfc.simulate(s)
        sim.append(time.process_time() - t0)
    out["simulate_ms"] = 1e3 * min(sim)
    print(json.dumps(out), flush=True)
"""


def start(src: Path, sizes: tuple[int, ...]) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=str(src), OPENBLAS_NUM_THREADS="1")
    code = CHILD.replace("BENCH", repr(str(Path(__file__).parent))).replace("SIZES", repr(sizes))
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert proc.stdout is not None
    ready = json.loads(proc.stdout.readline())
    print(f"# {src}: {ready['ready']}", flush=True)
    return proc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--sizes", default="64,256")
    args = ap.parse_args()
    sizes = tuple(int(n) for n in args.sizes.split(","))
    procs = {"old": start(args.old, sizes), "new": start(args.new, sizes)}
    keys: list[str] = []
    for r in range(args.rounds):
        for name, proc in procs.items():
            assert proc.stdin is not None
            assert proc.stdout is not None
            proc.stdin.write("run\n")
            proc.stdin.flush()
            res = json.loads(proc.stdout.readline())
            if not keys:
                keys = list(res)
                print("round  version  " + "  ".join(f"{k:>15s}" for k in keys))
            print(f"{r:5d}  {name:7s}  " + "  ".join(f"{res[k]:15.1f}" for k in keys), flush=True)
    for proc in procs.values():
        assert proc.stdin is not None
        proc.stdin.close()
        proc.wait()


if __name__ == "__main__":
    main()
