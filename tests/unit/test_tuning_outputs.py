"""The tune outputs a person reads: tuned.toml compact (one matrix row per line) with a
header naming the tune, seed and goals; units on the knobs, the table and the figure's
axes; round-off near zero printed as 0."""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from rpfc.cli import main
from rpfc.schema.tune import FLIGHT_OBJECTIVES, KNOBS, LINEAR_OBJECTIVES
from rpfc.tuning.outputs import compact_toml, goal_unit, knob_text, number

pytest.importorskip("optuna")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "tuning"


def test_number_floors_round_off_and_keeps_four_digits():
    assert number(8.881784197001252e-14) == "0"
    assert number(-9.99e-10) == "0"
    assert number(1.0e-9) == "1e-09"  # the floor itself is kept
    assert number(0.0361789) == "0.03618"
    assert number(float("inf")) == "inf"


def test_knob_text_states_the_unit_and_seconds_of_a_point():
    assert knob_text("first_point", 4, 0.01) == "first_point = 4 samples (0.04 s)"
    assert knob_text("rotational.sigma_first_point", 15, 0.01) == (
        "rotational.sigma_first_point = 15 samples (0.15 s)"
    )
    assert knob_text("point_spread", 1.8534, 0.01) == "point_spread = 1.853 (ratio)"
    assert knob_text("time_constant", 0.0615437, 0.01) == "time_constant = 0.06154 s"


def test_every_goal_has_a_unit():
    for goal in LINEAR_OBJECTIVES:
        assert goal_unit(goal), goal
    for goal in FLIGHT_OBJECTIVES:
        assert goal_unit(goal, "position"), goal
    assert goal_unit("median_ise", "attitude") == "rad²"  # a sum over samples (no dt)
    assert goal_unit("overshoot") == "%"


_finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 4),
    cols=st.integers(1, 4),
    data=st.data(),
)
def test_compact_toml_reads_back_equal(rows, cols, data):
    matrix = [data.draw(st.lists(_finite, min_size=cols, max_size=cols)) for _ in range(rows)]
    table = {
        "plant": {"form": "discrete", "A": matrix, "dt": data.draw(_finite)},
        "controller": {
            "kind": "rpfc",
            "coincidence_points": data.draw(st.lists(st.integers(1, 500), min_size=1)),
            "switching_matrix": {"method": "place", "poles": [0.5, 0.25]},
            "sigma_reference": 'a "quoted" name',
        },
    }
    text = compact_toml(table, "header line\nsecond")
    assert tomllib.loads(text) == table
    assert text.startswith("# header line\n# second\n")


@pytest.mark.integration  # runs a tuning study
def test_tuned_file_is_compact_with_a_header(tmp_path, capsys, monkeypatch):
    from matplotlib.figure import Figure

    labels: list[tuple[str, str]] = []
    save = Figure.savefig

    def record(fig, *args, **kwargs):
        labels.extend((ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes)
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", record)
    shutil.copy(EXAMPLES / "dc-motor.toml", tmp_path / "dc-motor.toml")
    data = tomllib.loads((EXAMPLES / "dc-motor-pfc.toml").read_text())
    data["trials"] = 8
    path = tmp_path / "t.toml"
    path.write_text(tomli_w.dumps(data))
    assert main(["tune", str(path), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    knobs_line = next(ln for ln in out.splitlines() if ln.startswith("  knobs: "))
    assert "first_point = " in knobs_line
    first = int(knobs_line.split("first_point = ")[1].split()[0])
    assert f"first_point = {first} samples ({number(first * 0.01)} s)" in knobs_line

    text = (tmp_path / "o" / "tuned.toml").read_text()
    tuned = tomllib.loads(text)
    assert tuned["controller"]["coincidence_points"][0] == first
    lines = text.splitlines()
    assert "A = [[-10.01]]" in lines  # not one scalar per line
    assert f"coincidence_points = {tuned['controller']['coincidence_points']}" in lines
    header = [ln for ln in lines if ln.startswith("#")]
    assert header[0].startswith("# Tuned by rpfc tune: study 'dc-motor-pfc'")
    assert str(path) in header[0]
    assert "seed 1" in header[0]
    assert any(ln.startswith("# Goals: effort = ") and " input² s" in ln for ln in header)
    assert any(ln.startswith("# Knobs: first_point = ") for ln in header)

    table = (tmp_path / "o" / "pareto.md").read_text().splitlines()
    assert table[0].startswith("| trial | effort (input² s) | ise (output² s) |")
    assert "first_point (samples)" in table[0]
    assert "e-1" not in "\n".join(table)  # no 8.9e-14 % overshoot
    assert set(KNOBS) >= {"first_point", "point_spread", "time_constant"}
    assert labels == [("effort (input² s)", "ise (output² s)")]  # pareto.png
