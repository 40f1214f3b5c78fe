"""Robust tuning of a design file ([mismatch]), the sliding_time_constant knob, infinite
goals, the input-size goal and the knob-at-bound warning."""

from __future__ import annotations

import copy
import math
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rpfc.analysis import closed_loop_matrices, simulate_linear
from rpfc.designfile import controller_from_dict
from rpfc.errors import DesignError, ScenarioError
from rpfc.tuning.mismatch import draw_plants
from rpfc.tuning.problem import linear_goals, sliding_poles
from rpfc.tuning.setup import validate_tune
from rpfc.tuning.study import violations

pytest.importorskip("optuna")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "tuning"


def _qt():
    return tomllib.loads((EXAMPLES / "quadruple-tank.toml").read_text())


def test_factors_scale_the_stated_entries_and_draws_repeat():
    plant = {"form": "discrete", "A": [[0.5, 0.1], [0.0, 0.7]], "B": [[1.0, 0.0], [0.3, 2.0]],
             "C": [[1.0, 0.0], [0.0, 1.0]], "dt": 0.1}  # fmt: skip
    spec = {"factors": {"B[1][0]": {"uniform": [0.8, 1.2]}, "A": {"uniform": [0.9, 0.9]}}}
    five = draw_plants(plant, spec, 5, seed=3)
    three = draw_plants(plant, spec, 3, seed=3)
    for a, b in zip(five[:3], three, strict=True):  # draw j is the same whatever the count
        np.testing.assert_array_equal(a.B, b.B)
    f = [m.B[1, 0] / 0.3 for m in five]
    assert all(0.8 <= v <= 1.2 for v in f)
    assert len(set(f)) == 5  # one factor per draw
    for m in five:
        np.testing.assert_allclose(m.A, 0.9 * np.asarray(plant["A"]), rtol=1e-15)
        assert (m.B[0, 0], m.B[0, 1], m.B[1, 1]) == (1.0, 0.0, 2.0)


def test_listed_plants_and_bad_entries():
    plant = _qt()["plant"]
    listed = draw_plants(plant, {"plants": [{"B": (0.5 * np.asarray(plant["B"])).tolist()}]}, 9, 0)
    assert len(listed) == 1
    with pytest.raises(DesignError, match=r"mismatch\.factors\.A\[7\]\[0\]"):
        draw_plants(plant, {"factors": {"A[7][0]": {"uniform": [1, 1]}}}, 1, 0)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"mismatch": {"factors": {"D": {"uniform": [1, 2]}}}}, "not A, B, C"),
        ({"mismatch": {}}, "factors .* or plants"),
        ({"mismatch": {"factors": {"A": {"uniform": [1, 2]}}, "quantile": 1.5}}, "quantile"),
        (
            {"objectives": ["ise"], "mismatch": {"factors": {"A": {"uniform": [1, 2]}}}},
            "median_ise",
        ),
    ],
)
def test_bad_mismatch_tables_name_the_key(change, match):
    data = {"design": "d.toml", "objectives": ["median_ise"],
            "space": {"time_constant": {"low": 1.0, "high": 2.0}}}  # fmt: skip
    data.update(change)
    with pytest.raises(ScenarioError, match=match):
        validate_tune(data)


def test_mismatch_goals_count_the_unstable_draws_like_an_independent_closed_loop():
    from rpfc.designfile import validate_design
    from rpfc.tuning.problem import TuneProblem, mismatch_goals
    from rpfc.tuning.setup import _loop_base

    data = _qt()
    data["simulation"]["duration"] = 30.0
    data["simulation"]["disturbance"] = [0.0, 0.0]  # its step at 300 s: after the run's end
    spec = {"factors": {f"B[{i}][{j}]": {"uniform": [0.6, 1.4]} for i, j in
                        ((0, 0), (1, 1), (2, 1), (3, 0))}, "draws": 4, "seed": 5}  # fmt: skip
    problem = TuneProblem(kind="linear", target=data, dt=1.0, mismatch=spec,
                          bases={"": _loop_base(validate_design(data).controller)})  # fmt: skip
    goals = mismatch_goals(problem, data, 4, 5)
    c = controller_from_dict(data)
    plants = draw_plants(data["plant"], spec, 4, 5)
    rho = [max(abs(np.linalg.eigvals(closed_loop_matrices(c, p).F))) for p in plants]
    failed = [r >= 1 - 1e-6 for r in rho]
    assert goals["failed_share"] == pytest.approx(np.mean(failed))
    assert goals["worst_spectral_radius"] == pytest.approx(max(rho), rel=1e-9)
    ises = []
    for p, bad in zip(plants, failed, strict=True):
        if bad:
            ises.append(math.inf)
            continue
        r = simulate_linear(c, 30.0, command=[1.0, 0.5], plant=p,
                            disturbance=None)  # fmt: skip
        # the file's disturbance starts at 300 s: none within 30 s
        e = r.group("yc") - r.group("y")
        ises.append(float(np.sum(e**2)))
    assert goals["median_ise"] == pytest.approx(float(np.median(ises)), rel=1e-9)
    assert goals["worst_ise"] == max(ises)


def test_peak_input_goal_is_the_largest_input():
    data = tomllib.loads((EXAMPLES / "dc-motor.toml").read_text())
    goals = linear_goals(data)
    res = simulate_linear(controller_from_dict(data), 3.0, command=1.0)
    assert goals["peak_input"] == pytest.approx(np.max(np.abs(res.column("u[0]"))))


def test_infinite_goals_mean_what_they_say():
    assert violations({"gain_margin": math.inf}, {"gain_margin": (6.0, math.inf)}) == [-1.0]
    assert violations({"gain_margin": math.inf}, {"gain_margin": (-math.inf, 6.0)}) == [1e30]
    assert violations({"ise": math.nan}, {"ise": (-math.inf, 1.0)}) == [1e30]


@pytest.mark.integration  # a small tune (~5 s)
def test_a_gain_margin_minimum_is_met_by_finite_margins(tmp_path):
    """Every trial used to have GM = inf (the z = -1 crossing missed) and to count inf as a
    violation: no feasible trial."""
    from rpfc.tuning import tune

    shutil.copy(EXAMPLES / "dc-motor.toml", tmp_path / "dc-motor.toml")
    data = tomllib.loads((EXAMPLES / "dc-motor-pfc.toml").read_text())
    data.update(trials=4, batch=4, constraints={"gain_margin": {"min": 6.0}})
    res = tune(data, tmp_path / "out", folder=tmp_path)
    assert res.chosen is not None
    gm = res.chosen["goals"]["gain_margin"]
    assert 6.0 <= gm < math.inf


def test_sliding_poles_of_a_siso_plant_with_three_states_are_distinct():
    """n - m = 2 repeated poles cannot be placed with one input: the sliding time
    constant gives two distinct ones (closed form: exp(-dt / T), exp(-1.5 dt / T))."""
    poles = sliding_poles(0.5, 3, 1, 0.05)
    assert len(set(poles)) == 2
    np.testing.assert_allclose(poles, [np.exp(-0.05 / 0.5), np.exp(-0.05 * 1.5 / 0.5)])


@pytest.mark.integration  # a tune of four trials (~1.5 s with optuna's import)
def test_sliding_time_constant_on_a_siso_plant_with_three_states(tmp_path):
    """Every trial used to fail: n - m = 2 repeated poles cannot be placed with one input."""
    from rpfc.tuning import tune

    design = (
        "[plant]\nform = 'continuous'\nA = [[0, 1, 0], [0, 0, 1], [-1, -3, -3]]\n"
        "B = [[0], [0], [1]]\nC = [[1, 0, 0]]\ndt = 0.05\n\n[controller]\nkind = 'rpfc'\n"
        "coincidence_points = [20, 30, 40]\ntime_constant = 1.0\n"
        "switching_matrix = {method = 'place', poles = [0.95, 0.9]}\n"
        "sigma_coincidence_points = [10, 20, 30]\nsigma_time_constant = 0.5\n\n"
        "[simulation]\nduration = 10.0\n"
    )
    (tmp_path / "d.toml").write_text(design)
    data = {"design": "d.toml", "objectives": ["ise"], "trials": 4, "batch": 2, "seed": 0,
            "space": {"sliding_time_constant": {"low": 0.2, "high": 2.0}}}  # fmt: skip
    res = tune(data, tmp_path / "out", folder=tmp_path)
    failed = [t for t in res.study.trials if "error" in t.user_attrs]
    assert failed == []
    assert res.chosen is not None


@pytest.mark.integration  # a robust tune of the quadruple tank (~1 min)
def test_small_robust_tune_reports_its_validation(tmp_path):
    from rpfc.tuning import tune

    shutil.copy(EXAMPLES / "quadruple-tank.toml", tmp_path / "quadruple-tank.toml")
    data = tomllib.loads((EXAMPLES / "quadruple-tank-robust.toml").read_text())
    data = copy.deepcopy(data)
    data.update(trials=8)
    data["mismatch"].update(draws=8, validate_draws=30)
    res = tune(data, tmp_path / "out", folder=tmp_path)
    v = res.validation
    assert v["draws"] == 30
    assert set(v) == {"draws", "seed", "baseline", "chosen"}
    assert 0.0 <= v["baseline"]["failed_share"] <= 1.0
