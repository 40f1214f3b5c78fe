"""Distance in ulp of the vector special functions (rpfc._vecmath) from the IEEE library.

    python benchmarks/vector_maths_ulp.py [--samples N]

For each function and each argument range the flights use, the largest and the mean
distance (in units in the last place) between the compiled vector function and numba's
``math`` function (the IEEE library, glibc here), over N random arguments (uniform, plus
the range's ends and zero) and, for sin and cos, the arguments nearest multiples of pi/4.
Exits with status 1 if any distance exceeds 1 ulp.
"""

from __future__ import annotations

import argparse
import math
import sys

import numba
import numpy as np

from rpfc._jit import vector_function

#: (function, range name, low, high): the ranges the flights use. Angles: Euler angles
#: and attitude commands (|x| <= pi); w t: the
#: command's and the disturbance's phase over long flights; the attitude command's
#: asin argument f_y / F_z and atan argument f_x / f_z.
RANGES = (
    ("sin", "angles", -math.pi, math.pi),
    ("cos", "angles", -math.pi, math.pi),
    ("sin", "w t", -1e4, 1e4),
    ("cos", "w t", -1e4, 1e4),
    ("sin", "reduced by the library", 1e5, 1e7),
    ("asin", "f_y / F_z", -1.0, 1.0),
    ("atan", "f_x / f_z", -50.0, 50.0),
    ("atan", "wide", -1e12, 1e12),
)


def _pair(name: str):
    lib = getattr(math, name)
    vec = vector_function(name)

    @numba.njit
    def both(x, a, b):
        for i in range(x.shape[0]):
            a[i] = lib(x[i])
            b[i] = vec(x[i])

    return both


def ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| in ulp (the number of doubles between them)."""
    ia, ib = a.view(np.int64), b.view(np.int64)
    ia = np.where(ia < 0, np.int64(-(2**63)) - ia, ia)
    ib = np.where(ib < 0, np.int64(-(2**63)) - ib, ib)
    return np.abs(ia - ib).astype(float)


def measure(samples: int) -> list[tuple[str, str, float, float]]:
    rng = np.random.default_rng(1)
    rows = []
    for name, label, lo, hi in RANGES:
        x = np.concatenate([rng.uniform(lo, hi, samples), [lo, hi, 0.0, -0.0]])
        if name in ("sin", "cos"):
            k = np.arange(int(lo / (math.pi / 4)), int(hi / (math.pi / 4)) + 1)
            near = k[: min(k.size, 100_000)] * (math.pi / 4)
            x = np.concatenate([x, near, np.nextafter(near, np.inf), np.nextafter(near, -np.inf)])
        x = x[(x >= lo) & (x <= hi)]
        a, b = np.empty_like(x), np.empty_like(x)
        _pair(name)(x, a, b)
        d = ulps(a, b)
        rows.append((name, f"{label} [{lo:g}, {hi:g}]", float(d.max()), float(d.mean())))
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=2_000_000)
    args = ap.parse_args()
    rows = measure(args.samples)
    print(f"{'function':8} {'range':34} {'max ulp':>8} {'mean ulp':>9}")
    for name, label, worst, mean in rows:
        print(f"{name:8} {label:34} {worst:8.0f} {mean:9.4f}")
    worst = max(r[2] for r in rows)
    print(f"largest distance: {worst:.0f} ulp  {'PASS' if worst <= 1 else 'FAIL'} (<= 1)")
    return 0 if worst <= 1 else 1


if __name__ == "__main__":
    sys.exit(main())
