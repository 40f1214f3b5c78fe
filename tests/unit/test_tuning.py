"""rpfc.tune on a design file: seeded, resumable, the chosen design meets its constraints
(checked with python-control), and the outputs; the tune file's schema and errors."""

from __future__ import annotations

import itertools
import json
import math
import shutil
import tomllib
import warnings
from importlib import metadata
from pathlib import Path

import control
import jsonschema
import numpy as np
import pytest

from rpfc.cli import main
from rpfc.designfile import load_design_file
from rpfc.errors import DesignError, ScenarioError
from rpfc.schema import json_schema
from rpfc.tuning import tune
from rpfc.tuning.setup import build_problem, knobs_for, validate_tune
from rpfc.tuning.space import evenly_spread

pytest.importorskip("optuna")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "tuning"


def small_tune(tmp_path: Path, trials: int = 8, **changes) -> dict:
    shutil.copy(EXAMPLES / "dc-motor.toml", tmp_path / "dc-motor.toml")
    data = tomllib.loads((EXAMPLES / "dc-motor-pfc.toml").read_text())
    data.update(trials=trials, **changes)
    return data


def test_example_tune_files_follow_the_json_schema():
    schema = json_schema("tune")
    checker = jsonschema.validators.validator_for(schema)
    checker.check_schema(schema)  # once, not for every file
    validator = checker(schema)
    for path in sorted(EXAMPLES.glob("*-*.toml")):
        data = tomllib.loads(path.read_text())
        if "objectives" in data:
            validator.validate(data)
            validate_tune(data)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"scenario": "paper-rpfc-condition2"}, "design .* or scenario .*, not both"),
        ({"objectives": ["median_ise"]}, "'median_ise' is not a goal of a design file"),
        ({"space": {"first_point": {"low": 0.5, "high": 0.1}}}, "needs low <= high"),
        ({"space": {"firstpoint": {"low": 1, "high": 2}}}, "space.firstpoint"),
        ({"space": {}}, "names no knob"),
        ({"sampler": "cmaes"}, "sampler must be one of"),
        ({"constraints": {"overshoot": {"maximum": 1}}}, "constraints.overshoot.maximum"),
    ],
)
def test_bad_tune_files_name_the_key(change, match):
    data = {"design": "d.toml", "objectives": ["ise"], "space": {"time_constant": {"low": 0.1,
            "high": 1.0}}}  # fmt: skip
    data.update(change)
    with pytest.raises(ScenarioError, match=match):
        validate_tune(data)


def test_evenly_spread_points_are_increasing_and_end_at_the_spread():
    for first in (1, 5, 80):
        for spread in (1.0, 1.5, 3.0):
            for count in (1, 2, 3, 5):
                pts = evenly_spread(first, spread, count)
                assert len(pts) == count
                assert pts[0] == first
                assert all(b > a for a, b in itertools.pairwise(pts))
                if count > 1:
                    assert pts[-1] == max(round(first * spread), first + count - 1)


@pytest.mark.integration  # runs a tuning study
def test_same_seed_same_trials_serial(tmp_path):
    data = small_tune(tmp_path, trials=4)
    a = tune(data, tmp_path / "a", folder=tmp_path)
    b = tune(data, tmp_path / "b", folder=tmp_path)
    assert [t.params for t in a.study.trials] == [t.params for t in b.study.trials]
    assert [t.values for t in a.study.trials] == [t.values for t in b.study.trials]


@pytest.mark.parametrize("sampler", ["tpe", "nsga2", "random"])
def test_making_a_sampler_warns_nothing(tmp_path, sampler):
    """rpfc chooses the sampler's arguments (Optuna 4.x called multivariate and
    constraints_func experimental and warned once a batch: 30 lines in a small tune)."""
    import optuna

    from rpfc.tuning.study import _sampler

    declared = validate_tune(small_tune(tmp_path, sampler=sampler))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        made = _sampler(optuna, declared, lambda trial: [0.0], 8)
    assert isinstance(made, optuna.samplers.BaseSampler)


def test_point_bounds_in_seconds_become_samples(tmp_path):
    """The knobs a tune asks Optuna for (the whole tune: the integration test below)."""
    data = small_tune(tmp_path, trials=4)
    data["space"] = {"first_point": {"low": 0.05, "high": 0.05, "unit": "s"}}
    declared = validate_tune(data)
    (knob,) = knobs_for(declared, build_problem(declared, tmp_path))
    assert (knob.name, knob.low, knob.high, knob.integer) == ("first_point", 5, 5, True)
    data["space"] = {"first_point": {"low": 0.051, "high": 0.059, "unit": "s"}}
    declared = validate_tune(data)
    with pytest.raises(DesignError, match="holds no sample"):
        knobs_for(declared, build_problem(declared, tmp_path))


@pytest.mark.integration  # two tunes (~2 s): the knobs alone are checked in the quick run
def test_a_tune_samples_point_bounds_in_seconds_as_samples(tmp_path):
    data = small_tune(tmp_path, trials=4)
    data["space"] = {"first_point": {"low": 0.05, "high": 0.05, "unit": "s"}}
    res = tune(data, tmp_path / "out", folder=tmp_path)
    assert {t.params["first_point"] for t in res.study.trials} == {5}  # 0.05 s / 0.01 s
    data["space"] = {"first_point": {"low": 0.051, "high": 0.059, "unit": "s"}}
    with pytest.raises(DesignError, match="holds no sample"):
        tune(data, tmp_path / "out2", folder=tmp_path)


@pytest.mark.integration
def test_same_seed_same_result_and_resume(tmp_path):
    data = small_tune(tmp_path, trials=8)
    a = tune(data, tmp_path / "a", folder=tmp_path)
    b = tune(data, tmp_path / "b", folder=tmp_path, workers=2)  # other workers, same trials
    assert [t.params for t in a.study.trials] == [t.params for t in b.study.trials]
    assert a.chosen == b.chosen
    # resume: 4 trials, then the same study to 8 gives the 8 trials of one run
    c1 = tune(data, tmp_path / "c", folder=tmp_path, trials=4)
    assert len(c1.study.trials) == 4
    c2 = tune(data, tmp_path / "c", folder=tmp_path, trials=8)
    assert c2.evaluated == 4
    assert len(c2.study.trials) == 8
    assert [t.params for t in c2.study.trials] == [t.params for t in a.study.trials]


@pytest.mark.integration
def test_tuned_pfc_meets_the_spec_by_python_control(tmp_path):
    data = small_tune(tmp_path, trials=24)
    res = tune(data, tmp_path / "out", folder=tmp_path)
    assert res.chosen is not None
    tuned = load_design_file(res.files["tuned.toml"])
    tuned_text = res.files["tuned.toml"].read_text()
    d = tuned.design
    # the closed loop yc -> y: x+ = (A + B Kx) x + B Kc yc, y = C x
    sys = control.ss(d.model.A + d.model.B @ d.Kx, d.model.B @ d.Kc, d.model.C, 0, d.model.dt)
    info = control.step_info(sys, T=np.arange(0, 3.0, d.model.dt), SettlingTimeThreshold=0.02)
    assert info["SettlingTime"] <= 0.25 + d.model.dt  # the spec of dc-motor-pfc.toml
    assert info["Overshoot"] <= 2.0
    # the base design (the paper-style points) misses the settling spec
    base = load_design_file(tmp_path / "dc-motor.toml").design
    sb = control.ss(base.model.A + base.model.B @ base.Kx, base.model.B @ base.Kc,
                    base.model.C, 0, base.model.dt)  # fmt: skip
    assert control.step_info(sb, T=np.arange(0, 3.0, 0.01))["SettlingTime"] > 0.25
    summary = json.loads(res.files["summary.json"].read_text())
    assert summary["chosen"]["number"] == res.chosen["number"]
    # the trials depend on these releases (Optuna's samplers ask others from one to the next)
    made = {"rpfc": metadata.version("rpfc"), "optuna": metadata.version("optuna")}
    assert summary["versions"] == made
    assert f"(rpfc {made['rpfc']}, Optuna {made['optuna']})." in tuned_text.splitlines()[0]
    assert set(summary["importance"]) <= {"first_point", "point_spread", "time_constant"}
    assert math.isclose(sum(summary["importance"].values()), 1.0, rel_tol=1e-6)
    table = res.files["pareto.md"].read_text().splitlines()
    assert table[2].startswith("| base |")
    assert len(table) == 3 + len(res.pareto)


@pytest.mark.integration  # runs a tuning study
def test_cli_tune_and_its_errors(tmp_path, capsys):
    data = small_tune(tmp_path, trials=4)
    import tomli_w

    path = tmp_path / "t.toml"
    path.write_text(tomli_w.dumps(data))
    assert main(["tune", str(path), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "chosen (trial" in out
    assert "wrote" in out
    assert "tuned.toml" in out
    bad = tmp_path / "bad.toml"
    bad.write_text('design = "dc-motor.toml"\nobjectives = ["ise"]\n[space]\nT = {low = 1}\n')
    assert main(["tune", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "space.T" in err[0]
    assert main(["schema", "tune"]) == 0
    assert json.loads(capsys.readouterr().out)["title"] == "rpfc tune file"


def test_knob_values_become_controller_keys(tmp_path):
    from rpfc.control.hypersurface import sliding_dynamics
    from rpfc.designfile import controller_from_dict
    from rpfc.tuning.problem import TuneProblem, design_dict, scenario_parameters
    from rpfc.tuning.space import LoopBase

    # a design file: the sliding time constant places the n - m sliding poles at exp(-dt/tau)
    design = tomllib.loads((EXAMPLES.parent / "double_integrator.toml").read_text())
    base = LoopBase((80, 90, 150), 0.2, (100, 110, 200), 0.5)
    problem = TuneProblem(kind="linear", target=design, bases={"": base}, dt=0.01)
    data = design_dict(problem, {"first_point": 20, "sliding_time_constant": 0.5})
    c = controller_from_dict(data)
    # the base spread 150 / 80 kept: last = round(20 * 1.875) = 38, evenly spaced
    assert c.design.pfc.coincidence_points == (20, 29, 38)
    eig = np.linalg.eigvals(sliding_dynamics(c.model, c.design.switching_matrix))
    np.testing.assert_allclose(eig, [math.exp(-0.01 / 0.5)], rtol=1e-9)
    # a scenario: S = [I, tau I] and the z force bound as a fraction of M g
    weight = 0.5 * 9.80665
    q = TuneProblem(kind="flights", target="paper-rpfc-condition2",
                    bases={"translational": base}, dt=0.01, weight=weight)  # fmt: skip
    keys = scenario_parameters(q, {"translational.sliding_time_constant": 2.0,
                                   "translational.max_downward_force": 0.5})  # fmt: skip
    S = np.array(keys["controller.translational.switching_matrix"])
    np.testing.assert_array_equal(S, np.hstack([np.eye(3), 2.0 * np.eye(3)]))
    lo, hi = keys["controller.translational.input_limits"]
    assert hi[2] == pytest.approx(0.5 * weight)
    assert max(lo) < -1e5
    assert min(hi[:2]) > 1e5
    assert keys["controller.translational.anti_windup"] == "applied"


def test_max_downward_force_is_refused_off_the_translational_loop(tmp_path):
    data = small_tune(tmp_path, trials=2)
    data["space"] = {"max_downward_force": {"low": 0.1, "high": 0.5}}
    with pytest.raises(DesignError, match="only the translational loop"):
        tune(data, tmp_path / "o", folder=tmp_path)
