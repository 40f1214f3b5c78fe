"""A 2x2 two-mass spring system: both positions, both forces; PFC against RPFC.

Run:  python examples/gallery/two_mass_spring.py --out gallery-out

Two carts (m1, m2 in kg) joined by a spring k (N/m) and a damper c (N s/m), a force on
each (N), both positions measured (m). Cart 1 is commanded to 1 m, cart 2 to 0.5 m; at
t = 4 s a 0.5 N force pushes on cart 1 (an input-matched disturbance), and the real
spring is 20 % stiffer than the model. The figures: responses and the Bode plot with
the multiloop disk margin of the RPFC loop.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from rpfc import PFC, RPFC, DiscreteModel
from rpfc.analysis import Step, robustness, simulate_linear
from rpfc.analysis.plots import compare_figure

M1, M2, DAMPING, DT = 1.0, 0.5, 0.2, 0.01  # kg, kg, N s/m, s


def plant(k: float) -> DiscreteModel:
    """The carts with spring constant ``k`` N/m; state (x1, v1, x2, v2)."""
    c = DAMPING
    A = [
        [0, 1, 0, 0],
        [-k / M1, -c / M1, k / M1, c / M1],
        [0, 0, 0, 1],
        [k / M2, c / M2, -k / M2, -c / M2],
    ]
    B = [[0, 0], [1 / M1, 0], [0, 0], [0, 1 / M2]]
    return DiscreteModel.from_continuous(A, B, [[1, 0, 0, 0], [0, 0, 1, 0]], DT)


def main(out: Path) -> dict[str, object]:
    """Design, fly and plot; return the results by controller name."""
    model, real = plant(4.0), plant(4.8)
    points = {"coincidence_times": [0.4, 0.6, 1.0], "time_constant": 0.2}
    controllers = {
        "PFC": PFC(model, **points),
        "RPFC": RPFC(
            model,
            **points,
            switching_matrix=[[1, 0.5, 0, 0], [0, 0, 1, 0.5]],
            sigma_coincidence_times=[0.4, 0.6, 1.0],
            sigma_time_constant=0.3,
        ),
    }
    push = Step((0.5, 0.0), at=4.0)  # N on cart 1
    results = {
        name: simulate_linear(c, 8.0, command=(1.0, 0.5), plant=real, disturbance=push)
        for name, c in controllers.items()
    }
    out.mkdir(parents=True, exist_ok=True)
    compare_figure(
        results,
        out / "two_mass_spring-response.png",
        title="Two-mass spring (spring 20 % stiffer than the model), 0.5 N push on cart 1 at 4 s",
        output_unit="m",
        input_unit="N",
    )
    margins = robustness(controllers["RPFC"], real)
    margins.bode(out / "two_mass_spring-bode.png")
    print(margins)
    for name, res in results.items():
        err = np.abs(res.group("yc")[-1] - res.group("y")[-1])
        print(f"{name}: final position errors {err.round(5).tolist()} m")
        print(res.metrics_table())
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("gallery-out"), help="figure folder")
    main(parser.parse_args().out)
