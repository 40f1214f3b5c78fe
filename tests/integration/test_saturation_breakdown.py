"""examples/saturation/ise_breakdown.py runs (docs/guide/saturation.md) and every vehicle
climbs no faster than the least-ISE climb under its thrust range."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]


def test_breakdown_of_two_vehicles():
    spec = importlib.util.spec_from_file_location(
        "ise_breakdown", ROOT / "examples" / "saturation" / "ise_breakdown.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    res = mod.breakdown(str(ROOT / "campaigns" / "vehicle-monte-carlo-limited.toml"), 2, {})
    bound = res["climb_bound"]
    assert bound.shape == (2,)
    for kind in ("pfc", "rpfc"):
        climb = res["sums"][kind][:, 0, 2]  # z, 0-5 s
        assert np.all(climb >= bound)
    assert "climb bound" in mod.report(res)
    text = mod.report(res)
    assert "RPFC strict bound (least climb + its 20-100 s part)" in text
    assert "outside the climb, per-vehicle medians" in text
    for kind in ("pfc", "rpfc"):  # the limits act in the climb only
        assert np.all(res["last_limit"][kind] < 5.0)
        assert np.all(res["last_limit"][kind] > 0.0)


def _load(name):
    spec = importlib.util.spec_from_file_location(
        name, ROOT / "examples" / "saturation" / f"{name}.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_yaw_hold_scale_against_the_forward_rotor_model():
    import rpfc

    mod = _load("yaw_hold")
    s = rpfc.load_scenario(ROOT / "scenarios" / "realistic-limits.toml")
    v, d = s.vehicle, s.disturbance
    weight = v.mass * v.gravity
    f, m = np.array(d.force), np.array(d.moment)
    body = mod.largest_scale(s, "body")
    inertial = mod.largest_scale(s, "inertial")
    assert 2.79 < body < 2.81
    assert 2.44 < inertial < 2.46
    for frame, scale in (("body", body), ("inertial", inertial)):
        thrust = mod.hover_thrust(scale, f, weight, frame)
        if frame == "body":  # F_d - T e3 in the body frame balances the weight
            assert np.linalg.norm(scale * f - [0.0, 0.0, thrust]) == pytest.approx(weight)
        else:
            assert thrust == pytest.approx(np.linalg.norm(scale * f + [0.0, 0.0, weight]))
        w = mod.fastest_rotor(scale, s, frame)
        assert w == pytest.approx(s.actuators.omega_max, abs=0.05)
    # eqs. 61-62 forward: the squared speeds that give T and -s M_d, independently of the mixer
    L, cl, cd = v.arm_length, v.lift_coefficient, v.drag_coefficient
    a = np.array(
        [[cl, cl, cl, cl], [0, -L * cl, 0, L * cl], [L * cl, 0, -L * cl, 0], [cd, -cd, cd, -cd]]
    )
    sq = np.linalg.solve(a, [mod.hover_thrust(3.0, f, weight, "body"), *(-3.0 * m)])
    assert mod.fastest_rotor(3.0, s, "body") == pytest.approx(np.sqrt(sq.max()), rel=1e-12)
    assert 711.0 < np.sqrt(sq.max()) < 712.0
    assert 4 * cl * sq.max() / weight == pytest.approx(2.064, abs=1e-3)
