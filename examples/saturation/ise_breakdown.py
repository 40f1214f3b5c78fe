"""Where the position ISE of a Monte Carlo campaign comes from: per axis and time window,
PFC against RPFC, with the least ISE any controller can have in the initial climb.

Run:  python examples/saturation/ise_breakdown.py campaigns/vehicle-monte-carlo-limited.toml \
          --vehicles 200 [--set actuators.omega_max=783]

The first ``--vehicles`` paired vehicles of the campaign (at the ``--set`` value of a grid
key, else at its first value) fly with both controllers; their error ``zeta_c - zeta`` is
summed per axis over the windows 0-5 s (the climb), 5-20 s and 20-100 s (m^2, as the
flight metrics).
The climb bound is :func:`rpfc.quadrotor.bounds.climb_ise_bound` for each vehicle's mass
(rounded down to 5 g: the bound rises with the mass)
under the scenario's thrust range, with a constant disturbance's body-z force pushing
down (Condition 2: 0.5 N)
(docs/guide/saturation.md).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
from collections.abc import Sequence

import numpy as np

from rpfc import simulate
from rpfc.campaign.spec import apply_parameters, load_campaign
from rpfc.quadrotor.bounds import climb_accelerations, climb_ise_bound

WINDOWS = ((0.0, 5.0), (5.0, 20.0), (20.0, 100.0))


def _value(text: str) -> object:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


@functools.cache
def _bound(mass: float, hi: float, lo: float, push: float, g: float, dt: float) -> float:
    up, down = climb_accelerations(mass, hi, lo, push, g)
    return climb_ise_bound(2.0, up, down, dt) if up > 0 else math.inf


def breakdown(campaign: str, vehicles: int, changes: dict[str, object]) -> dict[str, object]:
    """Per-vehicle window sums (vehicles, 3 windows, 3 axes) by controller, the masses
    and the climb bounds."""
    spec = load_campaign(campaign)
    runs = spec.runs()
    first = {  # the grid point: the --set value of a grid key, else its first value
        k: changes.get(k, runs[0].parameters[k]) for k in spec.grid if k != "controller.kind"
    }
    sums: dict[str, np.ndarray] = {}
    failed: dict[str, int] = {}
    last: dict[str, np.ndarray] = {}
    masses = np.empty(0)
    bounds = np.empty(0)
    for kind in ("pfc", "rpfc"):
        chosen = [
            r
            for r in runs
            if r.parameters["controller.kind"] == kind
            and all(r.parameters[k] == v for k, v in first.items())
        ][:vehicles]
        out = np.empty((len(chosen), len(WINDOWS), 3))
        fails = 0
        ms, bs, lt = [], [], []
        for i, run in enumerate(chosen):
            s = apply_parameters(spec.scenario(run), changes) if changes else spec.scenario(run)
            r = simulate(s)
            fails += not r.flown  # stopped early (a criteria status flew the whole flight)
            lt.append(last_limit_time(r))
            e2 = (r.position_command - r.position) ** 2
            for w, (a, b) in enumerate(WINDOWS):
                out[i, w] = e2[(r.t >= a) & (r.t < b)].sum(axis=0)
            if kind == "pfc":
                cl = s.flight_controller().limits
                v = s.plant_vehicle
                if cl is None:  # no thrust cap, no bound
                    ms.append(v.mass)
                    bs.append(math.nan)
                    continue
                push = float(s.disturbance.force[2]) if s.disturbance.kind == "constant" else 0.0
                ms.append(v.mass)
                bs.append(
                    _bound(
                        math.floor(v.mass * 200) / 200,  # B rises with the mass: still a bound
                        cl.max_thrust,
                        cl.min_thrust,
                        max(push, 0.0),
                        v.gravity,
                        s.simulation.dt,
                    )
                )
        sums[kind] = out
        failed[kind] = fails
        last[kind] = np.array(lt)
        if kind == "pfc":
            masses, bounds = np.array(ms), np.array(bs)
    return {
        "sums": sums,
        "failed": failed,
        "mass": masses,
        "climb_bound": bounds,
        "last_limit": last,
    }


def report(res: dict[str, object]) -> str:
    """A Markdown table of the medians and the ratios."""
    sums: dict[str, np.ndarray] = res["sums"]  # type: ignore[assignment]
    bound: np.ndarray = res["climb_bound"]  # type: ignore[assignment]
    P, R = sums["pfc"], sums["rpfc"]
    lines = ["| part | PFC median | RPFC median |", "|---|---|---|"]
    for w, (a, b) in enumerate(WINDOWS):
        for ax, name in enumerate("xyz"):
            lines.append(
                f"| {name}, {a:g}-{b:g} s | {np.median(P[:, w, ax]):.1f} "
                f"| {np.median(R[:, w, ax]):.1f} |"
            )
    tp, tr = P.sum(axis=(1, 2)), R.sum(axis=(1, 2))
    rest_p, rest_r = tp - P[:, 0, 2], tr - R[:, 0, 2]
    lines += [
        f"| total | {np.median(tp):.1f} | {np.median(tr):.1f} |",
        "",
        f"failed: {res['failed']}",
        f"RPFC / PFC (ratio of medians): {np.median(tr) / np.median(tp):.3f}",
    ]
    if np.isnan(bound).any():
        return "\n".join([*lines, "no thrust cap: no climb bound"])
    lines += [
        f"climb bound (z, 0-5 s), median: {np.median(bound):.1f}",
        f"climb z ISE / bound (median): PFC {np.median(P[:, 0, 2] / bound):.3f}, "
        f"RPFC {np.median(R[:, 0, 2] / bound):.3f}",
        "RPFC with the least climb / PFC as flown: "
        f"{np.median(bound + rest_r) / np.median(tp):.3f}",
        f"both with the least climb: {np.median(bound + rest_r) / np.median(bound + rest_p):.3f}",
        # the strict bound: only the least climb and the part after 20 s, the same under
        # every anti-windup mode (no limit acts there, see "last limit action")
        "RPFC strict bound (least climb + its 20-100 s part) / PFC as flown: "
        f"{np.median(bound + R[:, 2, :].sum(axis=1)) / np.median(tp):.3f}",
        f"outside the climb, per-vehicle medians: PFC {np.median(rest_p):.1f}, "
        f"RPFC {np.median(rest_r):.1f}; a shared climb cost C gives 60 % for C <= "
        f"{(0.6 * np.median(rest_p) - np.median(rest_r)) / 0.4:.1f}",
    ]
    last: dict[str, np.ndarray] = res.get("last_limit", {})  # type: ignore[assignment]
    for kind, t in last.items():
        lines.append(f"last limit action, {kind}: latest over the vehicles t = {np.max(t):.2f} s")
    return "\n".join(lines)


def last_limit_time(r: object) -> float:
    """The last time (s) any limit acted in a flight: a rotor command at omega_min /
    omega_max, the mixer giving up part of the moment not counted (no per-sample record),
    or the cascade's tilt limit / thrust bounds changing the force f_u."""
    from rpfc.quadrotor.limits import limit_force_into

    s = r.scenario  # type: ignore[attr-defined]
    act, cascade = s.actuators, s.cascade_limits()
    cmd = r.rotor_command  # type: ignore[attr-defined]
    acted = np.zeros(cmd.shape[0], dtype=bool)
    if math.isfinite(act.omega_max):
        acted |= (cmd >= act.omega_max - 1e-9).any(axis=1)
    if act.omega_min > 0:
        acted |= (cmd <= act.omega_min + 1e-9).any(axis=1)
    if cascade is not None:
        p = s.vehicle.as_vector()
        f_a = np.empty(3)
        for k, f_u in enumerate(r.force):  # type: ignore[attr-defined]
            limit_force_into(f_u, p, cascade.max_tilt, cascade.min_thrust, cascade.max_thrust, f_a)
            acted[k] |= bool(np.any(f_a != f_u))
    idx = np.flatnonzero(acted)
    return float(r.t[idx[-1]]) if idx.size else 0.0  # type: ignore[attr-defined]


def main(argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign")
    ap.add_argument("--vehicles", type=int, default=200)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    changes = {k: _value(v) for k, v in (item.split("=", 1) for item in args.set)}
    print(report(breakdown(args.campaign, args.vehicles, changes)))


if __name__ == "__main__":
    main()
