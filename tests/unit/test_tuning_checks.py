"""What a tune file is checked for before its study (a knob the target has not, a missing
target), a resumed study's space and constraints, the knob values reported against the
tuned file, the units of the goals, and the tuning guide's quote of ``rpfc design``."""

from __future__ import annotations

import json
import math
import re
import shutil
import tomllib
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import tomli_w

from rpfc.cli import main
from rpfc.errors import ScenarioError, TuneError
from rpfc.schema.tune import KnobSpace, TuneFile
from rpfc.tuning.setup import build_problem, knobs_for, validate_tune
from rpfc.tuning.space import LoopBase, held_values, knobs_of
from rpfc.tuning.validation import bound_warnings

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "tuning"


def small_tune(tmp_path: Path, trials: int = 4, **changes) -> dict:
    shutil.copy(EXAMPLES / "dc-motor.toml", tmp_path / "dc-motor.toml")
    data = tomllib.loads((EXAMPLES / "dc-motor-pfc.toml").read_text())
    data.update(trials=trials, **changes)
    return data


# -- a knob the target has not, a missing target ------------------------------------------


def test_a_knob_the_pfc_design_has_not_is_refused_before_anything_is_written(tmp_path, capsys):
    data = small_tune(tmp_path, space={"sigma_time_constant": {"low": 0.01, "high": 0.5}})
    path = tmp_path / "t.toml"
    path.write_text(tomli_w.dumps(data))
    out = tmp_path / "out"
    assert main(["tune", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1  # one line, no traceback
    assert re.search(
        r"space\.sigma_time_constant: the design file's controller \(kind pfc\) has no key "
        r"sigma_time_constant .*its knobs are first_point, point_spread, time_constant",
        err[0],
    ), err[0]
    assert not out.exists()  # no study, no pareto, no summary
    pytest.importorskip("optuna")
    from rpfc.tuning import tune

    with pytest.raises(TuneError, match=r"space\.sigma_time_constant"):
        tune(data, out, folder=tmp_path)
    assert not out.exists()


def test_a_knob_the_pfc_scenario_loop_has_not_is_refused():
    data = {
        "scenario": "paper-pfc-condition2",
        "objectives": ["median_ise"],
        "space": {"translational": {"sliding_time_constant": {"low": 0.1, "high": 1.0}}},
    }
    declared = validate_tune(data)
    with pytest.raises(TuneError, match=r"space\.translational\.sliding_time_constant: .*"
                       r"\(kind pfc\) has no key switching_matrix"):  # fmt: skip
        build_problem(declared, ROOT)
    data["space"] = {"translational": {"max_downward_force": {"low": 0.1, "high": 0.9}}}
    with pytest.raises(TuneError, match=r"space\.translational\.max_downward_force: .*"
                       r"no key anti_windup"):  # fmt: skip
        build_problem(validate_tune(data), ROOT)


def test_the_rpfc_knobs_of_an_rpfc_target_are_kept():
    space = {k: {"low": 0.1, "high": 1.0} for k in ("sigma_time_constant",
             "sliding_time_constant", "time_constant")}  # fmt: skip
    declared = validate_tune({"design": str(ROOT / "examples" / "double_integrator.toml"),
                              "objectives": ["ise"], "space": space})  # fmt: skip
    names = {k.name for k in knobs_for(declared, build_problem(declared, ROOT))}
    assert names == set(space)
    q = {"scenario": "paper-rpfc-condition2", "objectives": ["median_ise"],
         "space": {"translational": {"max_downward_force": {"low": 0.1, "high": 0.9}}}}  # fmt: skip
    declared = validate_tune(q)
    (knob,) = knobs_for(declared, build_problem(declared, ROOT))
    assert knob.name == "translational.max_downward_force"


def test_a_tune_file_with_no_target_says_it_is_missing():
    data = {"objectives": ["ise"], "space": {"time_constant": {"low": 0.1, "high": 1.0}}}
    with pytest.raises(TuneError, match=r"the target is missing: give design .* or scenario"):
        validate_tune(data)
    with pytest.raises(TuneError) as err:
        validate_tune(data)
    assert "not both" not in str(err.value)


# -- resuming another tune's study --------------------------------------------------------


def _declared(**changes) -> TuneFile:
    data = {"design": "d.toml", "objectives": ["effort", "ise"],
            "space": {"time_constant": {"low": 0.01, "high": 0.5}},
            "constraints": {"overshoot": {"max": 2.0}}}  # fmt: skip
    data.update(changes)
    return validate_tune(data)


def test_a_study_records_its_tune_and_refuses_another_space_or_constraint(tmp_path):
    optuna = pytest.importorskip("optuna")
    from rpfc.tuning.study import _same_tune

    study = optuna.create_study(directions=["minimize", "minimize"])
    where = tmp_path / "study.sqlite3"
    _same_tune(study, _declared(), where)  # a new study: recorded
    assert study.user_attrs["space"] == {"time_constant": {"low": 0.01, "high": 0.5, "log": True}}
    assert study.user_attrs["constraints"] == {"overshoot": {"max": 2.0}}
    _same_tune(study, _declared(), where)  # the same tune resumes
    cases = [
        ({"space": {"time_constant": {"low": 0.01, "high": 0.3}}},
         r"space\.time_constant\.high: 0\.5 -> 0\.3"),
        ({"space": {"time_constant": {"low": 0.01, "high": 0.5},
                    "first_point": {"low": 1, "high": 9}}},
         r"space\.first_point: \(none\) -> \{'low': 1\.0, 'high': 9\.0, 'log': True\}"),
        ({"constraints": {"overshoot": {"max": 1.0}}},
         r"constraints\.overshoot\.max: 2\.0 -> 1\.0"),
        ({"constraints": {}}, r"constraints\.overshoot: \{'max': 2\.0\} -> \(none\)"),
        ({"objectives": ["ise", "effort"]}, r"objectives: \['effort', 'ise'\] -> \['ise', "),
    ]  # fmt: skip
    for change, match in cases:
        with pytest.raises(ScenarioError, match=match) as err:
            _same_tune(study, _declared(**change), where)
        assert "use another --out or name" in str(err.value)
        assert str(where) in str(err.value)
    assert study.user_attrs["space"]["time_constant"]["high"] == 0.5  # the record kept


@pytest.mark.integration  # three short tunes of the DC motor
def test_rerunning_a_changed_space_into_the_same_out_is_refused(tmp_path):
    pytest.importorskip("optuna")
    from rpfc.tuning import tune

    data = small_tune(tmp_path, trials=4)
    out = tmp_path / "out"
    first = [t.params for t in tune(data, out, folder=tmp_path).study.trials]
    summary = (out / "summary.json").read_bytes()
    changed = small_tune(tmp_path, trials=8)
    changed["space"] = {**data["space"], "time_constant": {"low": 0.01, "high": 0.3}}
    with pytest.raises(ScenarioError, match=r"space\.time_constant\.high: 0\.5 -> 0\.3"):
        tune(changed, out, folder=tmp_path)
    assert (out / "summary.json").read_bytes() == summary  # no output rewritten
    again = tune(small_tune(tmp_path, trials=8), out, folder=tmp_path)  # unchanged: resumes
    assert again.evaluated == 4
    assert [t.params for t in again.study.trials[:4]] == first
    assert all(0.01 <= t.params["time_constant"] <= 0.5 for t in again.study.trials)


# -- the knobs as the tuned file holds them -----------------------------------------------


def test_held_values_are_the_points_the_controller_gets():
    base = LoopBase((80, 90, 150), 0.2, (100, 110, 200), 0.5)
    # three increasing whole-sample points from 1 cannot spread less than (1, 2, 3)
    held = held_values(base, {"first_point": 1, "point_spread": 2.089, "time_constant": 0.03})
    assert held == {"first_point": 1, "point_spread": 3.0, "time_constant": 0.03}
    # first 10, spread 1.87 -> last round(18.7) = 19, the points (10, 14, 19)
    assert held_values(base, {"first_point": 10, "point_spread": 1.87})["point_spread"] == 1.9
    # the sigma points: the base's first 100 with spread 1.234 -> last 123
    sig = held_values(base, {"loop.sigma_point_spread": 1.234}, "loop.")
    assert sig == {"loop.sigma_point_spread": 1.23}


def test_a_point_at_one_sample_is_not_advised_below_it():
    (first,) = knobs_of(KnobSpace(first_point={"low": 0.01, "high": 0.5, "unit": "s"}), 0.01)
    assert (first.low, first.high, first.least) == (1, 50, 1)
    (note,) = bound_warnings([first], {"first_point": 1})
    assert (
        note
        == "first_point = 1 sits at the low bound 1 of the space, the smallest value it can take"
    )
    (spread,) = knobs_of(KnobSpace(point_spread={"low": 1.0, "high": 3.0}), 0.01)
    (note,) = bound_warnings([spread], {"point_spread": 1.001}, {"point_spread": 3.0})
    assert note.startswith("point_spread = 1.001 (the tuned controller holds 3) sits at the low")
    assert "widen" not in note
    # a low bound above the smallest value: widening below it is the advice
    (later,) = knobs_of(KnobSpace(first_point={"low": 5, "high": 50}), 0.01)
    (note,) = bound_warnings([later], {"first_point": 5})
    assert note.endswith("the best may lie below; widen [space] first_point")


@pytest.mark.integration  # a short tune of the DC motor
def test_the_reported_spread_is_the_tuned_file_s(tmp_path, capsys):
    pytest.importorskip("optuna")
    data = small_tune(tmp_path, trials=4)
    # every sampled spread (<= 1.5) is below what 3 whole-sample points from 1 or 2 hold
    data["space"] = {"first_point": {"low": 1, "high": 2}, "point_spread": {"low": 1.0,
                     "high": 1.5}, "time_constant": {"low": 0.01, "high": 0.5}}  # fmt: skip
    data["constraints"] = {}
    path = tmp_path / "t.toml"
    path.write_text(tomli_w.dumps(data))
    assert main(["tune", str(path), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    tuned = tomllib.loads((tmp_path / "o" / "tuned.toml").read_text())
    pts = tuned["controller"]["coincidence_points"]
    spread = pts[-1] / pts[0]
    assert spread >= 2.0
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    sampled = summary["chosen"]["params"]["point_spread"]
    assert sampled <= 1.5
    assert summary["chosen"]["knobs"]["point_spread"] == spread
    assert summary["chosen"]["knobs"]["first_point"] == pts[0]
    line = next(ln for ln in out.splitlines() if ln.startswith("  knobs: "))
    assert f"point_spread = {spread:.4g} (ratio; sampled {sampled:.4g}," in line
    header = (tmp_path / "o" / "tuned.toml").read_text()
    assert f"point_spread = {spread:.4g} (ratio; sampled {sampled:.4g}," in header
    row = (tmp_path / "o" / "pareto.md").read_text().splitlines()[3].split(" | ")
    assert f"{spread:.4g}" in row


# -- the units of the goals ---------------------------------------------------------------


def test_a_flight_ise_is_a_sum_over_samples_and_a_linear_ise_an_integral():
    from rpfc.analysis.metrics import step_metrics
    from rpfc.sim.metrics import ise
    from rpfc.tuning.outputs import goal_unit

    # a constant error of 0.5 m over 40 samples: 40 * 0.25 = 10 m², whatever dt
    flown = ise(np.full((40, 1), 0.5), np.zeros((40, 1)), keys=("x",))
    assert flown == {"x": 10.0}
    for goal in ("median_ise", "p95_ise"):
        assert goal_unit(goal, "position") == "m²"
        assert goal_unit(goal, "attitude") == "rad²"
    # the linear ISE of the same error at dt = 0.01 s: 40 * 0.25 * 0.01 = 0.1 output² s
    t = np.arange(40) * 0.01
    s = step_metrics(t, np.full(40, 0.5), np.ones(40), np.zeros(40))
    assert math.isclose(s.ise, 0.1, rel_tol=1e-12)
    assert goal_unit("ise") == goal_unit("median_ise") == goal_unit("worst_ise") == "output² s"
    assert goal_unit("failed_share") == goal_unit("failed_share", "position") == "fraction"


def test_a_flight_tune_names_one_unit_for_both_of_its_ise_goals():
    from rpfc.tuning.outputs import _header, _table
    from rpfc.tuning.problem import TuneProblem

    space = {"rotational": {"time_constant": {"low": 0.1, "high": 1.0}}}
    declared = validate_tune({"scenario": "paper-rpfc-condition2",
                              "objectives": ["median_ise", "p95_ise"], "space": space})  # fmt: skip
    base = LoopBase((80, 90, 150), 0.2)
    problem = TuneProblem(kind="flights", target="paper-rpfc-condition2",
                          bases={"rotational": base}, dt=0.01)  # fmt: skip
    goals = {"median_ise": 132.1, "p95_ise": 185.0}
    chosen = {"number": 3, "params": {"rotational.time_constant": 0.3}, "goals": goals}
    study = SimpleNamespace(study_name="q", trials=[0] * 4)
    text = _header(study, declared, problem, chosen, {"median_ise": 200.0, "p95_ise": 210.0},
                   None)  # fmt: skip
    assert "Goals: median_ise = 132.1 m², p95_ise = 185 m²." in text
    assert "Base design: median_ise = 200 m², p95_ise = 210 m²." in text
    head = _table([chosen], goals, declared, "position").splitlines()[0]
    assert head.startswith("| trial | median_ise (m²) | p95_ise (m²) |")
    assert "(rad²)" in _table([chosen], goals, declared, "attitude").splitlines()[0]


# -- the guide quotes what rpfc design prints ---------------------------------------------


def test_the_tuning_guide_quotes_the_diagnostics_rpfc_design_prints(capsys, monkeypatch):
    text = (ROOT / "docs" / "guide" / "tuning.md").read_text()
    block = text.split("$ rpfc design examples/double_integrator.toml\n", 1)[1].split("```")[0]
    quoted = [ln for ln in block.splitlines() if ln.strip() not in ("", "...")]
    assert len(quoted) >= 4
    assert quoted[0] == "Diagnostics:"
    monkeypatch.chdir(ROOT)
    assert main(["design", "examples/double_integrator.toml"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert [ln for ln in quoted if ln not in printed] == []
