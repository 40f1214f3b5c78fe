"""What one call of the C library's sin/cos costs, and how much of it is its rounding-mode
guard: the floor of any kernel that keeps the IEEE library functions bit for bit.

    python benchmarks/libm_guard.py

glibc (2.36 here) wraps ``sin``, ``cos``, ``sincos``, ``tan`` and ``atan`` in a guard that
saves the SSE control register (``stmxcsr``), checks that the rounding mode is to nearest
and restores it after. ``asin`` has none. On some processors ``stmxcsr`` is slow (on this
machine's AMD EPYC about 6 ns each, back to back), and every call pays it however its
result is used. This script compiles a small C program with ``gcc`` (skipped without it)
that times, per call and on one core (CPU time, the median of five runs):

1. ``stmxcsr`` with the load of its result alone (what the guard costs at least);
2. ``sincos``, ``sin``, ``tan``, ``atan`` and ``asin`` on angles of a flight's range
   (0.3 rad, stepped by 1e-9 so no call repeats the one before);

and the guard's share of each. The lockstep kernel makes twelve ``sincos`` calls and one
``tan`` and one ``atan`` per flight-step (:mod:`_special_functions`), so the guard alone
is a floor of about 14 times the first line per flight-step.
"""

from __future__ import annotations

import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

PROGRAM = r"""
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <time.h>
static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}
#define N 20000000
#define TIME(name, body) do { \
    volatile double sink = 0.0; double t0 = now(); \
    for (int i = 0; i < N; i++) { double x = 0.3 + 1e-9 * (i & 1023); body; } \
    printf("%s %.3f\n", name, (now() - t0) / N * 1e9); } while (0)
int main(void) {
  volatile unsigned keep = 0;
  double t0 = now();
  for (int i = 0; i < N; i++) {
    unsigned v;
    __asm__ volatile("stmxcsr %0" : "=m"(v));
    keep += v;
  }
  printf("stmxcsr %.3f\n", (now() - t0) / N * 1e9);
  TIME("sincos", double s; double c; sincos(x, &s, &c); sink += s + c);
  TIME("sin", sink += sin(x));
  TIME("tan", sink += tan(x));
  TIME("atan", sink += atan(x));
  TIME("asin", sink += asin(x));
  return 0;
}
"""


def measure(runs: int = 5) -> dict[str, float]:
    """Median ns per call of each line of the program (``runs`` fresh runs)."""
    gcc = shutil.which("gcc")
    if gcc is None:
        raise SystemExit("gcc not found (apt-get install gcc): nothing measured")
    with tempfile.TemporaryDirectory() as tmp:
        src, exe = Path(tmp) / "guard.c", Path(tmp) / "guard"
        src.write_text(PROGRAM)
        subprocess.run([gcc, "-O2", "-o", str(exe), str(src), "-lm"], check=True)
        times: dict[str, list[float]] = {}
        for _ in range(runs):
            out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
            for line in out.splitlines():
                name, ns = line.split()
                times.setdefault(name, []).append(float(ns))
    return {name: statistics.median(v) for name, v in times.items()}


def main() -> None:
    ns = measure()
    guard = ns.pop("stmxcsr")
    print(f"stmxcsr and its load alone: {guard:5.2f} ns per call (one core, CPU time)")
    for name, t in ns.items():
        share = "no guard" if name == "asin" else f"the guard at least {guard / t:4.0%} of it"
        print(f"{name:7s} {t:5.2f} ns per call   ({share})")
    print(
        f"a flight-step's 12 sincos + tan + atan: at least {14 * guard:.0f} ns in the guard, "
        f"{12 * ns['sincos'] + ns['tan'] + ns['atan']:.0f} ns in the calls"
    )


if __name__ == "__main__":
    sys.exit(main())
