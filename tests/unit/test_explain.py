"""Run variants and the rendering of the gap decomposition (fast: short flights, synthetic
tables; the real six flights are in tests/integration/test_explain.py)."""

from __future__ import annotations

import dataclasses
import re
from html.parser import HTMLParser

import numpy as np
import pytest

from rpfc.cli import main
from rpfc.errors import ScenarioError
from rpfc.report.explain import (
    RUN_VARIANTS,
    GapExplanation,
    RunVariant,
    explain_html,
    explain_markdown,
    explain_rich,
    run_variant,
)
from rpfc.report.html import render_report
from rpfc.report.paper import PAPER_ISE
from rpfc.report.reproduce import reproduce, run_paper_flights
from rpfc.sim.runner import simulate
from rpfc.sim.scenario import SimulationSettings, paper_scenario


@pytest.mark.parametrize("bad", ["as-run", "", "PAPER", 3, None])
def test_unknown_variant_names_the_parameter_and_the_choices(bad):
    with pytest.raises(ScenarioError) as info:
        run_variant(bad)
    msg = str(info.value)
    assert msg.startswith("variant must be one of")
    for name in RUN_VARIANTS:
        assert repr(name) in msg


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("extra_initial_samples", -1),
        ("extra_initial_samples", 1.5),
        ("extra_initial_samples", True),
        ("translational_time_constant", 0.0),
        ("translational_time_constant", float("nan")),
        ("translational_time_constant", "0.2"),
        ("name", ""),
    ],
)
def test_custom_variant_fields_are_checked(field, value):
    with pytest.raises(ScenarioError, match=f"RunVariant.{field}"):
        RunVariant(**{"name": "mine", "description": "", field: value})


def test_a_custom_variant_is_accepted():
    v = RunVariant("mine", "T only", translational_time_constant=0.21)
    assert run_variant(v) is v
    assert v.scenario("rpfc", 1).controller.translational.time_constant == 0.21


def test_reproduce_refuses_an_unknown_variant_before_any_flight(tmp_path):
    out = tmp_path / "never"
    with pytest.raises(ScenarioError, match="variant must be one of"):
        reproduce(out, variant="rpfc-as-flown")
    assert not out.exists()
    with pytest.raises(ScenarioError, match="variant must be one of"):
        run_paper_flights(variant="bogus")


def test_cli_refuses_an_unknown_variant(capsys):
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "--variant", "bogus"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "--variant" in err
    assert "rpfc-as-run" in err


def test_variant_scenarios_change_the_rpfc_translational_t_only():
    v = run_variant("rpfc-as-run")
    for cond in (1, 2, 3):
        assert v.scenario("pfc", cond) == paper_scenario("pfc", cond)
        s, base = v.scenario("rpfc", cond), paper_scenario("rpfc", cond)
        assert s.controller.translational.time_constant == 0.2142
        back = dataclasses.replace(s.controller.translational, time_constant=0.2)
        assert back == base.controller.translational
        assert s.controller.rotational == base.controller.rotational
        assert (
            s.replace(name=base.name, description=base.description, controller=base.controller)
            == base
        )
    assert run_variant("paper").scenario("rpfc", 2) == paper_scenario("rpfc", 2)
    assert run_variant("rpfc-as-run-samples").scenario("rpfc", 2) == paper_scenario("rpfc", 2)


def test_extra_samples_add_three_times_the_first_squared_error():
    s = paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=0.2))
    r = simulate(s, engine="python")  # a unit test never pays the kernels' compilation
    # independent e(0): the command at t = 0 is (0, 0, -c_z) (eq. 90), the start is the origin
    e0 = np.array([0.0, 0.0, -s.command.amplitude[2]])
    plain, counted = r.ise, run_variant("rpfc-as-run-samples").ise(r)
    for i, k in enumerate(("x", "y", "z")):
        assert counted[k] - plain[k] == pytest.approx(3 * e0[i] ** 2, abs=1e-12)
    for k in ("phi", "theta", "psi"):  # eta_c(0) = eta(0) = 0
        assert counted[k] == plain[k]
    short = SimulationSettings(duration=0.2)
    pfc = simulate(paper_scenario("pfc", 2).replace(simulation=short), engine="python")
    assert run_variant("rpfc-as-run").ise(pfc) == pfc.ise  # PFC runs are never changed


def _synthetic(shift: float) -> GapExplanation:
    """Ours = paper - shift on every cell; the pieces add 3 e_z(0)^2 = 12 and T nothing."""
    text = {c: {k: v - shift for k, v in PAPER_ISE["rpfc"][c].items()} for c in (1, 2, 3)}
    samples = {c: {**t, "z": t["z"] + 12.0} for c, t in text.items()}
    e0 = {c: np.array([0.0, 0.0, -2.0, 0.0, 0.0, 0.0]) for c in (1, 2, 3)}
    pfc = {c: dict(PAPER_ISE["pfc"][c]) for c in (1, 2, 3)}
    return GapExplanation(text, samples, text, samples, pfc, dict(pfc), e0)


def test_synthetic_explanation_numbers():
    g = _synthetic(0.5)
    assert g.offset(1, "x") == pytest.approx(0.5)
    assert g.spread("z") == pytest.approx(0.0, abs=1e-12)
    assert g.predicted_excess(3) == 12.0
    assert g.pfc_unchanged()


class _Tables(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tables, self.text = 0, []

    def handle_starttag(self, tag, attrs):
        self.tables += tag == "table"

    def handle_data(self, data):
        self.text.append(data)


def test_explain_renderings():
    g = _synthetic(0.5)
    frag = explain_html(g)
    p = _Tables()
    p.feed(frag)
    assert p.tables == 4
    assert "+0.500" in "".join(p.text)
    md = explain_markdown(g)
    assert md.count("\n## ") == 4
    assert "| Condition 1 | +0.500 | +0.500 | +0.500 |" in md
    assert len(explain_rich(g)) == 5  # the intro and four tables


def test_render_report_extra_sections_escape_the_title_only():
    page = render_report(
        title="t",
        tables=[],
        figures=[],
        settings={},
        errata=[],
        extra_sections=[("Gap <decomposed>", "<p>trusted <b>fragment</b></p>")],
    )
    assert "<h2>Gap &lt;decomposed&gt;</h2><p>trusted <b>fragment</b></p>" in page
    link = re.search(r'<a href="#([A-Za-z0-9_-]+)">Gap &lt;decomposed&gt;</a>', page)
    assert link is not None, "the section is linked from the page's navigation"
    assert f'<section id="{link.group(1)}"><h2>Gap &lt;decomposed&gt;</h2>' in page
