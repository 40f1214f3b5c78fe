"""Exported C step cost: ns per step in C beside the Python step, and code size.

python benchmarks/bench_codegen.py             # host: ns per step, object sizes
python benchmarks/bench_codegen.py --firmware  # Cortex-M4F on QEMU: the size, stack and
                                               # instruction table and the closed-loop
                                               # table of docs/guide/export-c.md
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import rpfc
from rpfc.codegen import export_c, export_flight_controller
from rpfc.codegen.flight import with_rotor_limits

#: The paper's loops with wide rotor limits (the flight export needs bounded rotors).
PAPER_FC = with_rotor_limits(rpfc.paper_scenario("rpfc", 2).flight_controller(), 50.0, 2000.0)

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "NAME.h"
int main(void) {
    NAME_state s; NAME_real x[NX], yc[NY], u[NU]; long i, n = REPS; int j;
    struct timespec t0, t1; double acc = 0.0, best = 1e30; int rep;
    for (j = 0; j < NX; ++j) x[j] = (NAME_real)(0.01 * (j + 1));
    for (j = 0; j < NY; ++j) yc[j] = (NAME_real)1;
    FILL
    NAME_reset(&s, x);
    for (rep = 0; rep < 5; ++rep) {
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (i = 0; i < n; ++i) {
            x[0] = (NAME_real)(1e-9 * (double)i);
            NAME_step(&s, x, yc, u);
            acc += u[0];
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / (double)n;
        if (ns < best) best = ns;
    }
    printf("%.2f %g\n", best, acc);
    return 0;
}
"""


def c_step_ns(res, nx: int, ny: int, nu: int, fill: str = "", reps: int = 2_000_000) -> float:
    src = (
        HARNESS.replace("NAME", res.name)
        .replace("NX", str(nx))
        .replace("NY", str(ny))
        .replace("NU", str(nu))
        .replace("REPS", str(reps))
        .replace("FILL", fill)
    )
    d = Path(res.out_dir)
    (d / "bench.c").write_text(src)
    exe = d / "bench"
    subprocess.run(
        ["cc", "-std=c99", "-O2", "-o", str(exe), "bench.c", f"{res.name}.c", "-lm"],
        cwd=d,
        check=True,
    )
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    return float(out.split()[0])


def obj_size(res) -> str:
    d = Path(res.out_dir)
    subprocess.run(
        ["cc", "-std=c99", "-O2", "-c", "-o", "obj.o", f"{res.name}.c"], cwd=d, check=True
    )
    out = subprocess.run(["size", "obj.o"], cwd=d, capture_output=True, text=True).stdout
    text, data, bss = out.splitlines()[1].split()[:3]
    return f"text {text} B, data {data} B, bss {bss} B"


def py_step_us(ctrl, x, yc, n: int = 20000) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        ctrl.step(x, yc)
    return (time.perf_counter() - t0) / n * 1e6


def main() -> None:
    par = rpfc.QuadrotorParams()
    mt = rpfc.quadrotor.translational_model(par, 0.01)
    S = rpfc.paper_switching_matrix()
    ctrls = {
        "PFC (translational, n=6, m=3)": rpfc.PFC(mt, (80, 90, 150), 0.2),
        "RPFC (translational, n=6, m=3)": rpfc.RPFC(
            mt, (80, 90, 150), 0.2, S, (100, 110, 200), 0.5, "zero"
        ),
    }
    print("per-step cost, C at -O2 (best of 5 x 2e6 steps) vs the Python class step")
    for label, ctrl in ctrls.items():
        x, yc = np.full(6, 0.01), np.ones(3)
        ctrl.reset(np.zeros(6))
        py = py_step_us(ctrl, x, yc)
        for prec in ("double", "float"):
            res = export_c(ctrl, tempfile.mkdtemp(), name="bench_ctrl", precision=prec)
            ns = c_step_ns(res, 6, 3, 3)
            print(
                f"  {label:32} {prec:6}: C {ns:6.1f} ns, Python {py:6.2f} us "
                f"({py * 1e3 / ns:6.0f} x); object {obj_size(res)}"
            )
    for prec in ("double", "float"):
        res = export_flight_controller(
            PAPER_FC, tempfile.mkdtemp(), name="bench_fc", precision=prec
        )
        fill = "for (j = 12; j < 16; ++j) x[j] = (bench_fc_real)495.0;"
        ns = c_step_ns(res, 16, 3, 4, fill=fill)
        fc = rpfc.quadrotor.FlightController(PAPER_FC)
        xs = rpfc.quadrotor.hover_state(par)
        fc.reset(xs)
        t0 = time.perf_counter()
        for _ in range(5000):
            fc.step(xs, np.zeros(3))
        py = (time.perf_counter() - t0) / 5000 * 1e6
        print(
            f"  {'flight controller (RPFC both loops)':32} {prec:6}: C {ns:6.1f} ns, "
            f"Python {py:6.2f} us ({py * 1e3 / ns:6.0f} x); object {obj_size(res)}"
        )


if __name__ == "__main__" and "--firmware" not in __import__("sys").argv:
    main()


def firmware_table(steps: int = 50) -> str:
    """Cortex-M4F numbers of each export as a Markdown table (docs/guide/export-c.md):
    code and constant bytes of the object, stack of the step, instructions per step on
    QEMU (rpfc.codegen.firmware), dense and with structural zeros eliminated."""
    from rpfc.codegen import firmware as fw
    from rpfc.quadrotor import hover_state, quadrotor_derivative, rk4_step
    from rpfc.quadrotor.cascade import flight_control_initial_state, flight_control_step

    missing = fw.missing_tools()
    if missing:
        raise SystemExit(f"missing {missing}: apt-get install {' '.join(fw.DEBIAN_PACKAGES)}")
    paper = rpfc.paper_scenario("rpfc", 2)
    limits = rpfc.load_scenario(
        Path(__file__).resolve().parents[1] / "scenarios/realistic-limits.toml"
    )
    # the recorded inputs of the paper flight (Python controller and plant)
    design = paper.flight_controller()
    par = design.params
    t = np.arange(steps) * paper.simulation.dt
    zc = paper.command.build()(t)
    F, M = paper.disturbance.build()(t)
    x = hover_state(par)
    st = flight_control_initial_state(design, x)
    X, ZC, w = [], [], np.zeros(13)
    for k in range(steps):
        X.append(x.astype(np.float32).astype(float))
        ZC.append(zc[k].astype(np.float32).astype(float))
        out, st = flight_control_step(design, st, X[-1], ZC[-1])
        w[0:4], w[4:7], w[7:10] = out.rotor_command, F[k], M[k]
        x = rk4_step(quadrotor_derivative, x, w, par.as_vector(), paper.simulation.dt)
    X, ZC = np.array(X), np.array(ZC)
    pfc_t = rpfc.paper_scenario("pfc", 2).flight_controller().translational

    def loop(d):
        return lambda o, **kw: export_c(d, o, **kw)

    def flight(s):
        return lambda o, **kw: export_flight_controller(s, o, **kw)

    exports = [
        ("RPFC translational loop", loop(design.translational), X[:, :6]),
        ("PFC translational loop", loop(pfc_t), X[:, :6]),
        ("flight controller, RPFC (paper loops, rotors 50..2000 rad/s)", flight(PAPER_FC), X),
        ("flight controller, RPFC, realistic limits", flight(limits), X),
    ]
    rows = [
        "| export | precision | zeros | multiplications | .text B | .rodata B | step frame B "
        "| worst-case stack B | measured stack B | instructions / step |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, make, states in exports:
        for prec in ("float", "double"):
            for sparse in (False, True):
                res = make(tempfile.mkdtemp(), name="fw", precision=prec, eliminate_zeros=sparse)
                obj = fw.cross_object(
                    res, extra=() if prec == "double" else ("-Wdouble-promotion",)
                )
                size = fw.object_sizes(obj)
                su = fw.stack_usage(obj)
                elf = fw.build_replay_firmware(res, states, ZC)
                measured = fw.measured_stack(fw.run_semihosted(elf))
                n = fw.instructions_per_step(elf, steps)
                rows.append(
                    f"| {label} | {prec} | {'eliminated' if sparse else 'dense'} | "
                    f"{res.multiplications} | {size['text']} | {size['rodata']} | "
                    f"{su.get('fw_step', 0)} | {fw.worst_stack(obj, 'fw_step')} | "
                    f"{measured} | {n:,.0f} |"
                )
    return "\n".join(rows)


def closed_loop_table() -> str:
    """The float flight controller flying the plant inside the emulated M4F for 100 s,
    against the Python closed loop (the test's bound: 4 eps_f max|zeta|)."""
    from rpfc.codegen.firmware_loop import build_closed_loop_firmware, run_closed_loop
    from rpfc.codegen.reference import FlightReference
    from rpfc.quadrotor import hover_state, quadrotor_derivative, rk4_step

    eps = float(np.finfo(np.float32).eps)
    f32 = lambda a: np.asarray(a, dtype=np.float32).astype(float)  # noqa: E731
    limits = rpfc.load_scenario(
        Path(__file__).resolve().parents[1] / "scenarios/realistic-limits.toml"
    )
    rows = [
        "| flight (100 s) | steps | refused | largest position error vs Python, m "
        "| bound 4 eps_f max abs(zeta), m |",
        "|---|---|---|---|---|",
    ]
    for label, scen, design in (
        ("realistic limits", limits, limits.flight_controller()),
        ("paper loops, rotors 50..2000 rad/s", rpfc.paper_scenario("rpfc", 2), PAPER_FC),
    ):
        dt = scen.simulation.dt
        t = np.arange(scen.simulation.samples) * dt
        zc = scen.command.build()(t)
        F, M = scen.disturbance.build()(t)
        res = export_flight_controller(design, tempfile.mkdtemp(), name="fw", precision="float")
        x0 = hover_state(design.params)
        elf = build_closed_loop_firmware(
            res, scen.plant_vehicle.as_vector(), x0, f32(zc), np.hstack([F, M]), dt
        )
        ks, _, pos, refused = run_closed_loop(elf)
        ref, x, w, ref_pos = FlightReference(design), x0.copy(), np.zeros(13), []
        ref.reset(f32(x))
        for k in range(t.size):
            ref_pos.append(x[:3].copy())
            w[0:4], w[4:7], w[7:10] = ref.step(f32(x), f32(zc[k]))[0], F[k], M[k]
            x = rk4_step(quadrotor_derivative, x, w, scen.plant_vehicle.as_vector(), dt)
        P = np.array(ref_pos)
        err = float(np.abs(pos - P[ks]).max())
        bound = 4.0 * eps * float(np.abs(P).max())
        rows.append(f"| {label} | {t.size:,} | {refused} | {err:.2g} | {bound:.2g} |")
    return "\n".join(rows)


if __name__ == "__main__" and "--firmware" in __import__("sys").argv:
    print(firmware_table())
    print()
    print(closed_loop_table())
