"""RPFC vs OSQP-MPC per-step cost: Python level and compiled, N = 20 and 150.

OPENBLAS_NUM_THREADS=1 python benchmarks/bench_baselines.py
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from _compiled_law import compiled_law_ns

import rpfc
from rpfc.baselines import design_mpc


def per_step_us(step, n: int) -> float:
    ts = []
    for _ in range(5):
        t0 = time.perf_counter()
        for k in range(n):
            step(k)
        ts.append((time.perf_counter() - t0) / n * 1e6)
    return float(np.median(ts))


def main() -> None:
    par = rpfc.QuadrotorParams()
    model = rpfc.quadrotor.translational_model(par, 0.01)
    S = rpfc.paper_switching_matrix()
    rd = rpfc.design_rpfc(model, (80, 90, 150), 0.2, S, (100, 110, 200), 0.5, "zero")
    pfc = rpfc.design_pfc(model, (80, 90, 150), 0.2)
    st = rpfc.rpfc_initial_state(rd, np.zeros(6))
    yc = np.array([1.0, -0.5, -2.0])
    xs = [np.full(6, 1e-3 * k) for k in range(200)]
    holder = {"s": st}

    def rpfc_step(k: int) -> None:
        _, holder["s"] = rpfc.rpfc_step(rd, holder["s"], xs[k % 200], yc, check=False)

    t_rpfc = per_step_us(rpfc_step, 5000)
    print("translational loop (n = 6, m = 3), per-step cost, median of 5:")
    print(f"  RPFC rpfc_step (Python)            {t_rpfc:9.2f} us")

    t_comp_ns = compiled_law_ns(rd)
    if t_comp_ns is not None:
        print(
            f"  RPFC law in the compiled loop      {t_comp_ns / 1e3:9.3f} us  ({t_comp_ns:.0f} ns)"
        )
    for N in (20, 150):
        d = design_mpc(model, N, like=pfc, u_min=-2.45, u_max=2.45)
        ms = {"s": d.initial_state(np.zeros(6))}

        def mpc_step(k: int, d=d, ms=ms) -> None:
            _, ms["s"] = d.step(ms["s"], xs[k % 200], yc)

        t_mpc = per_step_us(mpc_step, 300 if N == 150 else 1000)
        line = (
            f"  OSQP MPC N = {N:3d} (Python, warm)   {t_mpc:9.2f} us   "
            f"{t_mpc / t_rpfc:7.1f} x RPFC in Python"
        )
        if t_comp_ns:
            line += f", {t_mpc * 1e3 / t_comp_ns:9.0f} x RPFC compiled"
        print(line)


if __name__ == "__main__":
    main()
