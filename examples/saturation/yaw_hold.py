"""Up to which disturbance scale can the rotors hold Condition 2's constant disturbance in
steady hover?

Run:  python examples/saturation/yaw_hold.py [scenarios/realistic-limits.toml]

In steady hover the rotational loop cancels the disturbance moment (``M_c = -s M_d``) and
the thrust carries the weight and the disturbance force: with a body-fixed force (the
paper's, ``disturbance.frame = "body"``) the vehicle tilts until ``F_d - T e3`` (body
frame) has the length ``M g``, so ``T = s F_dz + sqrt((M g)^2 - s^2 (F_dx^2 + F_dy^2))``;
with an inertial force the thrust must carry ``M g e3 + s F_d`` whole, ``T = |M g e3 +
s F_d|``. The mixer (eqs. 86-89, :func:`rpfc.quadrotor.cascade.mixer`) then gives the
squared rotor speeds; the largest scale whose fastest rotor stays within ``omega_max`` is
found by bisection, and for scale 3 the ``omega_max`` (and thrust-to-weight ratio) needed
(docs/guide/saturation.md).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

import numpy as np

from rpfc import load_scenario
from rpfc.quadrotor.cascade import mixer


def hover_thrust(scale: float, force: np.ndarray, weight: float, frame: str) -> float:
    """Thrust (N) that holds ``scale * force`` in steady hover."""
    f = scale * force
    if frame == "body":
        horizontal = f[0] ** 2 + f[1] ** 2
        return (
            float(f[2] + math.sqrt(weight**2 - horizontal)) if horizontal < weight**2 else math.nan
        )
    return float(np.linalg.norm(np.array([f[0], f[1], f[2] + weight])))


def fastest_rotor(scale: float, scenario, frame: str) -> float:
    """The largest rotor speed (rad/s) of the steady hold at ``scale``."""
    v, d = scenario.vehicle, scenario.disturbance
    thrust = hover_thrust(scale, np.array(d.force), v.mass * v.gravity, frame)
    if not math.isfinite(thrust):
        return math.inf
    omega, clipped = mixer(thrust, -scale * np.array(d.moment), v.as_vector())
    return math.inf if clipped else float(np.max(omega))


def largest_scale(scenario, frame: str) -> float:
    """The largest scale (to 1e-4) whose fastest rotor stays within omega_max."""
    lo, hi = 0.0, 10.0
    w = scenario.actuators.omega_max
    while hi - lo > 1e-4:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fastest_rotor(mid, scenario, frame) <= w else (lo, mid)
    return lo


def main(argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="scenarios/realistic-limits.toml")
    args = ap.parse_args(argv)
    s = load_scenario(args.scenario)
    v = s.vehicle
    weight = v.mass * v.gravity
    print(f"omega_max {s.actuators.omega_max:g} rad/s, disturbance frame {s.disturbance.frame}")
    for frame in ("body", "inertial"):
        w3 = fastest_rotor(3.0, s, frame)
        ratio = 4.0 * v.lift_coefficient * w3**2 / weight
        print(
            f"{frame} force: rotors hold up to {largest_scale(s, frame):.2f}x; "
            f"3x needs omega_max >= {w3:.1f} rad/s (thrust-to-weight {ratio:.3f})"
        )


if __name__ == "__main__":
    main()
