"""Margins of six textbook loops: rpfc, python-control and an eigenvalue oracle side by side.

Run:  python examples/gallery/margins.py

Each plant gets a PFC or RPFC design; each loop is broken at the plant input (channel by
channel for the 2x2 quadruple tank, the other channel closed). Three columns per margin:

* rpfc: :func:`rpfc.analysis.robustness` (the whole unit circle, z = 1 and z = -1 included);
* python-control: ``control.stability_margins`` (which stops short of the Nyquist
  frequency pi / dt);
* oracle: the eigenvalues of the loop closed with a gain ``k`` (``A - k B C``) scanned from
  1 upwards until one reaches the unit circle (the upper gain margin), and of the loop
  rotated by ``e^{-j theta}`` scanned from 0 (the phase margin) - no frequency response.

It prints a Markdown table (the one in docs/guide/own-plant.md).
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import scipy.optimize

from rpfc import PFC, RPFC, DiscreteModel, UnstableDesignWarning
from rpfc.analysis import robustness


def dc_motor() -> tuple[str, object]:
    # J dw/dt = (Kt/R) V - (b + Kt Ke/R) w; J = 0.01, b = 0.1, Kt = Ke = 0.01, R = 1
    m = DiscreteModel.from_continuous([[-10.01]], [[1.0]], [[1.0]], 0.01)
    return "DC motor (RPFC)", RPFC(
        m, time_constant=0.1, coincidence_times=[0.1], switching_matrix=[[1.0]],
        sigma_time_constant=0.05, sigma_coincidence_times=[0.05],
    )  # fmt: skip


def mass_spring_damper() -> tuple[str, object]:
    # m x'' + c x' + k x = u: m = 1 kg, k = 100 N/m, c = 0.2 N s/m (damping ratio 0.01)
    m = DiscreteModel.from_continuous([[0, 1], [-100.0, -0.2]], [[0], [1]], [[1, 0]], 0.01)
    return "mass-spring-damper, zeta = 0.01 (PFC)", PFC(m, (10, 20, 30), 0.1)


def maglev() -> tuple[str, object]:
    # x'' = 400 x + 10 u: an open-loop pole at +20 rad/s
    m = DiscreteModel.from_continuous([[0, 1], [400, 0]], [[0], [10]], [[1, 0]], 0.005)
    return "maglev, unstable (PFC)", PFC(m, (10, 20, 40), 0.05)


def quadruple_tank() -> tuple[str, object]:
    # Johansson's quadruple tank, minimum-phase point (examples/tuning/quadruple-tank.toml)
    A = [[-0.015949, 0, 0.041858, 0], [0, -0.011069, 0, 0.033339],
         [0, 0, -0.041858, 0], [0, 0, 0, -0.033339]]  # fmt: skip
    B = [[0.08325, 0], [0, 0.062813], [0, 0.047857], [0.031219, 0]]
    C = [[0.5, 0, 0, 0], [0, 0.5, 0, 0]]
    m = DiscreteModel.from_continuous(A, B, C, 1.0)
    return "quadruple tank 2x2 (PFC)", PFC(m, (20, 40, 80), 20.0)


def non_minimum_phase() -> tuple[str, object]:
    # (1 - s) / (s + 1)^2: a right-half-plane zero at s = 1
    A = [[0, 1], [-1, -2]]
    m = DiscreteModel.from_continuous(A, [[0], [1]], [[1, -1]], 0.05)
    return "non-minimum-phase (1 - s)/(s + 1)^2 (PFC)", PFC(m, (40, 60, 80), 2.0)


def cart_pendulum() -> tuple[str, object]:
    # linearised pendulum on a cart, output the pendulum angle, force input:
    # M = 1 kg, m = 0.1 kg, l = 0.5 m; theta'' = (M + m) g / (M l) theta - u / (M l)
    g, M, mp, ell = 9.81, 1.0, 0.1, 0.5
    a = (M + mp) * g / (M * ell)
    m = DiscreteModel.from_continuous([[0, 1], [a, 0]], [[0], [-1 / (M * ell)]], [[1, 0]], 0.01)
    return "cart-pendulum, angle (RPFC)", RPFC(
        m, (10, 20, 30), 0.1, [[5.0, 1.0]], (10, 20, 30), 0.05
    )


PLANTS = (dc_motor, mass_spring_damper, maglev, quadruple_tank, non_minimum_phase, cart_pendulum)


def _rho(A, B, C, f):
    return float(np.max(np.abs(np.linalg.eigvals(A - f * (B @ C)))))


def _first(fun, lo, hi, points, geometric):
    xs = np.geomspace(lo, hi, points) if geometric else np.linspace(lo, hi, points)
    for a, b in itertools.pairwise(xs):
        if fun(b) >= 0.0:
            return float(scipy.optimize.brentq(fun, a, b, xtol=1e-15, rtol=1e-14))
    return None


def oracle(L):
    """(upper gain margin dB, phase margin deg) from eigenvalue scans of the loop."""
    up = _first(lambda k: _rho(L.A, L.B, L.C, k) - 1.0, 1.0, 1e6, 3000, True)

    def rotated(sign: float):
        return lambda t: _rho(L.A, L.B, L.C, np.exp(-1j * sign * t)) - 1.0

    pms = [_first(rotated(s), 0.0, np.pi, 3000, False) for s in (1.0, -1.0)]
    pms = [p for p in pms if p is not None]
    return (
        np.inf if up is None else 20 * np.log10(up),
        np.inf if not pms else float(np.degrees(min(pms))),
    )


def rows() -> list[dict[str, object]]:
    """One row per loop channel."""
    import control

    out = []
    for make in PLANTS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UnstableDesignWarning)
            name, ctrl = make()
        rep = robustness(ctrl)
        for i, ch in enumerate(rep.channels):
            Li = rep.loop.channel(i)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                gm, pm, _, wpc, _, _ = control.stability_margins(Li.to_statespace())
            ogm, opm = oracle(Li) if rep.meaningful else (np.nan, np.nan)
            dm = control.disk_margins(Li.to_statespace(), rep.omega)[0]
            out.append({
                "plant": name if rep.loop.m == 1 else f"{name}, channel {i}",
                "verdict": rep.verdict,
                "rpfc_gm": ch.upper_gain_margin_db,
                "rpfc_low": ch.lower_gain_margin_db if ch.lower_gain_margin > 0 else None,
                "rpfc_wpc": ch.phase_crossover,
                "control_gm": 20 * np.log10(gm) if np.isfinite(gm) else np.inf,
                "control_wpc": wpc,
                "oracle_gm": ogm,
                "rpfc_pm": abs(ch.phase_margin),
                "control_pm": abs(pm),
                "oracle_pm": opm,
                "delay": ch.delay_margin_samples,
                "rpfc_dm": ch.disk_margin,
                "control_dm": dm,
            })  # fmt: skip
    return out


def _f(v: object, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return "-"
    x = float(v)  # type: ignore[arg-type]
    return "inf" if np.isinf(x) else f"{x:.{digits}g}"


def table(data: list[dict[str, object]]) -> str:
    """The Markdown table."""
    head = (
        "| loop | verdict | upper GM rpfc (dB) | at (rad/s) | oracle (dB) | lower GM rpfc (dB) "
        "| python-control GM (dB) | PM rpfc (deg) | python-control PM | oracle PM "
        "| delay margin (samples) | disk margin rpfc | python-control (grid) |\n|" + "---|" * 13
    )
    lines = [head]
    for r in data:
        lines.append(
            f"| {r['plant']} | {r['verdict']} | {_f(r['rpfc_gm'], 6)} | {_f(r['rpfc_wpc'])} "
            f"| {_f(r['oracle_gm'], 6)} | {_f(r['rpfc_low'], 6)} | {_f(r['control_gm'], 6)} "
            f"| {_f(r['rpfc_pm'], 6)} "
            f"| {_f(r['control_pm'], 6)} | {_f(r['oracle_pm'], 6)} | {_f(r['delay'])} "
            f"| {_f(r['rpfc_dm'])} | {_f(r['control_dm'])} |"
        )
    return "\n".join(lines)


def main() -> str:
    """Print and return the table."""
    text = table(rows())
    print(text)
    return text


if __name__ == "__main__":
    main()
