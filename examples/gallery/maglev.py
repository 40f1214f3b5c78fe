"""An unstable magnetic-levitation-like plant: PFC against RPFC under a force step.

Run:  python examples/gallery/maglev.py --out gallery-out

Linearised about its operating gap, a levitated ball is ``x'' = a x + b u`` with an
unstable pole at ``+sqrt(a)`` (here 20 rad/s): x is the gap deviation (mm), u the coil
current deviation (A). The real magnet is 10 % weaker than the model, and at t = 1 s a
force step equivalent to 0.3 A pushes the ball (input-matched). The figures: responses
and the Nyquist plot of the RPFC loop, which must encircle -1 once (one unstable pole).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rpfc import PFC, RPFC, DiscreteModel
from rpfc.analysis import Step, robustness, simulate_linear
from rpfc.analysis.plots import compare_figure

A_UNSTABLE, B_GAIN, DT = 400.0, 10.0, 0.005  # 1/s^2, mm/s^2 per A, s


def plant(gain: float) -> DiscreteModel:
    """The ball with input gain ``gain`` (mm/s^2 per A); state (gap mm, speed mm/s)."""
    return DiscreteModel.from_continuous([[0, 1], [A_UNSTABLE, 0]], [[0], [gain]], [[1, 0]], DT)


def main(out: Path) -> dict[str, object]:
    """Design, fly and plot; return the results by controller name."""
    model, real = plant(B_GAIN), plant(0.9 * B_GAIN)
    points = {"coincidence_times": [0.05, 0.1, 0.2], "time_constant": 0.05}
    controllers = {
        "PFC": PFC(model, **points),
        "RPFC": RPFC(
            model,
            **points,
            switching_matrix=[[20.0, 1.0]],
            sigma_coincidence_times=[0.05, 0.1, 0.2],
            sigma_time_constant=0.05,
        ),
    }
    force = Step(0.3, at=1.0)  # A
    results = {
        name: simulate_linear(c, 2.0, command=1.0, plant=real, disturbance=force)
        for name, c in controllers.items()
    }
    out.mkdir(parents=True, exist_ok=True)
    compare_figure(
        results,
        out / "maglev-response.png",
        title="Maglev-like unstable plant (magnet 10 % weaker), 0.3 A force at 1 s",
        output_unit="mm",
        input_unit="A",
    )
    margins = robustness(controllers["RPFC"], real)
    margins.nyquist(out / "maglev-nyquist.png")
    print(margins)
    for name, res in results.items():
        print(f"{name}: gap at the end {res.column('y[0]')[-1]:.4f} mm")
        print(res.metrics_table())
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("gallery-out"), help="figure folder")
    main(parser.parse_args().out)
