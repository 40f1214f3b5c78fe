"""DC-motor speed control under a load-torque step: PFC against RPFC.

Run:  python examples/gallery/dc_motor.py --out gallery-out

Neglecting the armature inductance, a DC motor is the first-order plant

    J dw/dt = (Kt / R) V - (b + Kt Ke / R) w - T_load

(w speed in rad/s, V armature voltage in V). The load torque enters like the input, so it
is an input-matched disturbance of ``-T_load R / Kt`` volts: RPFC's sliding part removes
it, PFC's state feedback leaves an offset. The figures show the speed and the voltage.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rpfc import PFC, RPFC, DiscreteModel
from rpfc.analysis import Step, robustness, simulate_linear
from rpfc.analysis.plots import compare_figure

J, B_FRICTION, KT, KE, R = 0.01, 0.1, 0.01, 0.01, 1.0  # kg m^2, N m s, N m/A, V s, ohm
DT = 0.01  # s
T_LOAD = 0.005  # N m, from t = 2 s


def main(out: Path) -> dict[str, object]:
    """Design, fly and plot; return the results by controller name."""
    a = -(B_FRICTION + KT * KE / R) / J  # 1/s
    b = KT / (R * J)  # rad/s^2 per V
    model = DiscreteModel.from_continuous([[a]], [[b]], [[1.0]], DT)
    controllers = {
        "PFC": PFC(model, time_constant=0.1, coincidence_times=[0.1]),
        "RPFC": RPFC(
            model,
            time_constant=0.1,
            coincidence_times=[0.1],
            switching_matrix=[[1.0]],
            sigma_time_constant=0.05,
            sigma_coincidence_times=[0.05],
        ),
    }
    load = Step(-T_LOAD * R / KT, at=2.0)  # V, the load torque seen at the input
    results = {
        name: simulate_linear(c, 5.0, command=1.0, disturbance=load)
        for name, c in controllers.items()
    }
    out.mkdir(parents=True, exist_ok=True)
    compare_figure(
        results,
        out / "dc_motor-response.png",
        title=f"DC motor: 1 rad/s speed step, {T_LOAD} N m load torque at 2 s",
        output_unit="rad/s",
        input_unit="V",
    )
    robustness(controllers["RPFC"]).bode(out / "dc_motor-bode.png")
    for name, res in results.items():
        print(f"{name}: speed at the end {res.column('y[0]')[-1]:.4f} rad/s")
        print(res.metrics_table())
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("gallery-out"), help="figure folder")
    main(parser.parse_args().out)
