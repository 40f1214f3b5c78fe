"""Design diagnostics: achieved time constants and bandwidth against closed forms, and the
warnings (T has little effect, conditioning, points beyond the plant's dynamics)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpfc import PFC, RPFC, DiscreteModel
from rpfc.control.diagnostics import CONDITION_WARNING, design_diagnostics
from rpfc.control.stability import closed_loop

DT = 0.01
DI = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], DT)


def first_order_pole(a: float, i: int, T: float) -> float:
    """PFC with one point i on y+ = a y + b u: y+ = y + (1 - a) lam / (1 - a^i) (yc - y)."""
    lam = 1.0 - math.exp(-i * DT / T)
    return 1.0 - (1.0 - a) * lam / (1.0 - a**i)


@settings(max_examples=25, deadline=None)
@given(a=st.floats(0.5, 0.99), i=st.integers(1, 40), T=st.floats(0.01, 1.0))
def test_first_order_time_constant_and_bandwidth_closed_form(a, i, T):
    p = first_order_pole(a, i, T)
    c = PFC(DiscreteModel([[a]], [[1.0 - a]], [[1.0]], DT), [i], T, warn_unstable=False)
    d = closed_loop(c).diagnostics
    assert d is not None
    assert d.dominant_time_constant == pytest.approx(-DT / math.log(abs(p)), rel=1e-9)
    # |T(e^jw)| = (1 - p) / |e^jw - p| falls to 1/sqrt(2) of its DC value 1 at
    # cos(w dt) = (1 + p^2 - 2 (1 - p)^2) / (2 p)
    cos_w = (1.0 + p**2 - 2.0 * (1.0 - p) ** 2) / (2.0 * p)
    if p > 0 and -1.0 <= cos_w <= 1.0:
        w3 = math.acos(cos_w) / DT
        assert d.bandwidth[0] == pytest.approx(w3, rel=0.02)  # the grid: 1.3 % a step
    assert d.plant_time_constant == pytest.approx(-DT / math.log(a), rel=1e-9)


def test_paper_points_on_a_double_integrator_say_T_has_no_effect():
    reps = [closed_loop(PFC(DI, (80, 90, 150), T)) for T in (0.01, 0.2)]
    taus = [r.diagnostics.dominant_time_constant for r in reps]
    assert taus[0] == pytest.approx(taus[1], rel=0.01)  # T x 20, the loop keeps its speed
    for r in reps:
        assert [w.code for w in r.diagnostics.warnings] == ["time-constant-no-effect"]
        assert "T has little effect on the closed loop" in str(r.diagnostics)
    # the poles of the finding: 0.9699 +- 0.0176j and 0.9699 +- 0.0160j
    np.testing.assert_allclose(reps[0].eigenvalues[0], 0.96986 + 0.01756j, atol=5e-5)
    np.testing.assert_allclose(reps[1].eigenvalues[0], 0.96987 + 0.01597j, atol=5e-5)


def test_points_at_T_over_dt_make_T_the_loop_speed():
    for T in (0.1, 0.2, 0.5):
        first = round(T / DT)
        d = closed_loop(PFC(DI, (first, round(1.75 * first), round(2.5 * first)), T)).diagnostics
        assert d.warnings == ()
        assert d.dominant_time_constant == pytest.approx(T, rel=0.1)


def test_lambda_threshold_is_0_95_exactly():
    # lambda(i1) = 1 - exp(-i1 dt / T) > 0.95 <=> i1 dt / T > ln 20
    T = 0.2
    i_edge = math.floor(T * math.log(20.0) / DT)  # 59: lambda = 0.9477
    below = closed_loop(PFC(DI, (i_edge, i_edge + 20), T)).diagnostics
    above = closed_loop(PFC(DI, (i_edge + 1, i_edge + 21), T)).diagnostics
    assert "time-constant-no-effect" not in [w.code for w in below.warnings]
    assert "time-constant-no-effect" in [w.code for w in above.warnings]


def test_conditioning_warning_follows_the_stated_threshold():
    for pts in [(1, 2, 3, 4), (1, 2, 3, 4, 5, 6), (10, 50, 90)]:
        c = PFC(DI, pts, 0.2, warn_unstable=False)
        codes = [w.code for w in closed_loop(c).diagnostics.warnings]
        assert ("beta-conditioning" in codes) == (c.design.beta_condition > CONDITION_WARNING)
    c = PFC(DI, (1, 2, 3, 4, 5, 6), 0.2, warn_unstable=False)
    assert c.design.beta_condition > CONDITION_WARNING  # the case above did warn


def test_point_beyond_the_plant_dominant_dynamics():
    a = math.exp(-10.01 * DT)  # the DC motor: tau = 1 / 10.01 s, 3 tau = 29.97 samples
    motor = DiscreteModel([[a]], [[1.0 - a]], [[1.0]], DT)
    late = closed_loop(PFC(motor, (80, 90, 150), 0.2)).diagnostics
    w = [x for x in late.warnings if x.code == "point-beyond-dynamics"]
    assert len(w) == 1
    assert "(80, 90, 150)" in w[0].message
    assert "29 samples" in w[0].message
    early = closed_loop(PFC(motor, (7,), 0.1)).diagnostics
    assert early.warnings == ()
    # an integrating plant has no final value: no such warning
    assert closed_loop(PFC(DI, (20,), 0.2)).diagnostics.plant_time_constant is None


def test_rpfc_sigma_time_constant_and_json():
    c = RPFC(DI, (20, 35, 50), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.2, "decay")
    d = closed_loop(c).diagnostics
    assert [w.code for w in d.warnings] == ["sigma-time-constant-no-effect"]
    assert d.sigma_lambda_first == pytest.approx(1 - math.exp(-100 * DT / 0.2))
    out = closed_loop(c).to_dict()["diagnostics"]
    assert out["warnings"][0]["code"] == "sigma-time-constant-no-effect"
    assert design_diagnostics(c.design).dominant_time_constant == d.dominant_time_constant


def test_rpfc_design_prints_the_diagnostics(tmp_path, capsys):
    import json
    from pathlib import Path

    from rpfc.cli import main

    example = Path(__file__).resolve().parents[2] / "examples" / "tuning" / "dc-motor.toml"
    out = tmp_path / "d.json"
    assert main(["design", str(example), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "Diagnostics:" in text
    assert "warning: T has little effect on the closed loop: lambda(i1)" in text
    assert "lie beyond the plant's dominant dynamics" in text
    codes = [w["code"] for w in json.loads(out.read_text())["diagnostics"]["warnings"]]
    assert codes == ["time-constant-no-effect", "point-beyond-dynamics"]


def test_design_file_points_in_seconds_equal_samples():
    from rpfc.designfile import controller_from_dict
    from rpfc.errors import DesignError

    plant = {"form": "continuous", "A": [[0, 1], [0, 0]], "B": [[0], [1]], "C": [[1, 0]],
             "dt": 0.01}  # fmt: skip
    rpfc = {"kind": "rpfc", "time_constant": 0.2, "switching_matrix": [[1.0, 10.0]],
            "sigma_time_constant": 0.5}  # fmt: skip
    samples = controller_from_dict(
        {
            "plant": plant,
            "controller": {
                **rpfc,
                "coincidence_points": [80, 90, 150],
                "sigma_coincidence_points": [100, 110, 200],
            },
        }
    )
    seconds = controller_from_dict(
        {
            "plant": plant,
            "controller": {
                **rpfc,
                "coincidence_times": [0.8, 0.9, 1.5],
                "sigma_coincidence_times": [1.0, 1.1, 2.0],
            },
        }
    )
    np.testing.assert_array_equal(samples.design.Kx, seconds.design.Kx)  # bit-identical
    np.testing.assert_array_equal(samples.design.Ksigma, seconds.design.Ksigma)
    both = {**rpfc, "coincidence_points": [80], "coincidence_times": [0.8],
            "sigma_coincidence_points": [100]}  # fmt: skip
    with pytest.raises(DesignError, match=r"controller: give coincidence_points .* not both"):
        controller_from_dict({"plant": plant, "controller": both})
    neither = {**rpfc, "sigma_coincidence_points": [100]}
    with pytest.raises(DesignError, match="controller: missing key coincidence_points"):
        controller_from_dict({"plant": plant, "controller": neither})
    with pytest.raises(DesignError, match=r"coincidence_times\[0\] = 0.015 s is not on a sample"):
        controller_from_dict(
            {
                "plant": plant,
                "controller": {
                    **rpfc,
                    "coincidence_times": [0.015],
                    "sigma_coincidence_points": [100],
                },
            }
        )


def test_design_json_schema_needs_points_or_times():
    import jsonschema

    from rpfc.schema import json_schema

    schema = json_schema("design")
    plant = {"A": [[1.0]], "B": [[1.0]], "C": [[1.0]], "dt": 0.01}
    ok = {"kind": "pfc", "coincidence_times": [0.08], "time_constant": 0.2}
    checker = jsonschema.validators.validator_for(schema)
    checker.check_schema(schema)  # once, not for every instance
    validator = checker(schema)
    validator.validate({"plant": plant, "controller": ok})
    for bad in ({"kind": "pfc", "time_constant": 0.2},
                {"kind": "rpfc", "coincidence_points": [8], "time_constant": 0.2,
                 "switching_matrix": [[1.0]], "sigma_time_constant": 0.2}):  # fmt: skip
        with pytest.raises(jsonschema.ValidationError):
            validator.validate({"plant": plant, "controller": bad})
