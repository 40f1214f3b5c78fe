"""The paper's Tables 5-6 and qualitative claims on the real six flights (docs/fidelity.md).

Tolerances are the project's fidelity targets, defined once in
:mod:`rpfc.report.paper` and restated here: PFC ISE cells >= 0.1 within 1 %; RPFC x, y
within 5 %, z within 10 %, attitude cells >= 0.1 within 25 %; cells printed below 0.1
within 0.05 absolute; every MSV cell within 0.01 %.
"""

from __future__ import annotations

import pytest

from rpfc.report.paper import PAPER_ISE, PAPER_MSV
from rpfc.report.tables import comparison_cells, table_markdown

pytestmark = pytest.mark.integration

OUTPUTS = ("x", "y", "z", "phi", "theta", "psi")
ROTORS = ("omega1", "omega2", "omega3", "omega4")


def _target(ctrl: str, key: str, paper: float) -> tuple[str, float]:
    if paper < 0.1:
        return "abs", 0.05
    if ctrl == "pfc":
        return "rel", 0.01
    return "rel", {"x": 0.05, "y": 0.05, "z": 0.10}.get(key, 0.25)


@pytest.mark.parametrize("ctrl", ["rpfc", "pfc"])
@pytest.mark.parametrize("cond", [1, 2, 3])
def test_table5_ise(paper_flights, ctrl, cond):
    r = paper_flights[(ctrl, cond)]
    assert r.ok
    for key in OUTPUTS:
        paper = PAPER_ISE[ctrl][cond][key]
        kind, tol = _target(ctrl, key, paper)
        ours = r.ise[key]
        if kind == "abs":
            assert abs(ours - paper) <= tol, (key, ours, paper)
        else:
            assert ours == pytest.approx(paper, rel=tol), (key, ours, paper)


@pytest.mark.parametrize("ctrl", ["rpfc", "pfc"])
@pytest.mark.parametrize("cond", [1, 2, 3])
def test_table6_msv(paper_flights, ctrl, cond):
    r = paper_flights[(ctrl, cond)]
    for key in ROTORS:
        assert r.msv[key] == pytest.approx(PAPER_MSV[ctrl][cond][key], rel=1e-4), key


@pytest.mark.parametrize("cond", [2, 3])
def test_rpfc_beats_pfc_under_disturbance(paper_flights, cond):
    rp, pf = paper_flights[("rpfc", cond)], paper_flights[("pfc", cond)]
    for key in OUTPUTS:
        if PAPER_ISE["pfc"][cond][key] > 0:
            assert rp.ise[key] < pf.ise[key], key


def test_nominal_rpfc_and_pfc_within_ten_percent_on_positions(paper_flights):
    rp, pf = paper_flights[("rpfc", 1)], paper_flights[("pfc", 1)]
    for key in ("x", "y", "z"):
        assert rp.ise[key] == pytest.approx(pf.ise[key], rel=0.10), key


@pytest.mark.parametrize("cond", [2, 3])
def test_rpfc_msv_exceeds_pfc_by_less_than_001_percent(paper_flights, cond):
    rp, pf = paper_flights[("rpfc", cond)], paper_flights[("pfc", cond)]
    for key in ROTORS:
        assert abs(rp.msv[key] - pf.msv[key]) / pf.msv[key] < 1e-4, key


def test_print_tables(paper_flights, capsys):
    cells = comparison_cells({k: {"ise": r.ise, "msv": r.msv} for k, r in paper_flights.items()})
    with capsys.disabled():
        print("\n" + table_markdown(cells, 5) + "\n" + table_markdown(cells, 6))
    assert all(c.passed for c in cells), [c for c in cells if not c.passed]
