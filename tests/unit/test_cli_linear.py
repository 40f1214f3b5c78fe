"""rpfc design / rpfc simulate on a design file with [simulation]."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from rpfc import UnstableDesignWarning
from rpfc.analysis import Step, simulate_linear
from rpfc.cli import main
from rpfc.designfile import load_design_file

EXAMPLE = Path("examples/double_integrator.toml")


def test_simulate_a_design_file_writes_json_csv_and_a_figure(tmp_path, capsys):
    out = tmp_path / "di"
    rc = main(
        [
            "simulate",
            str(EXAMPLE),
            "--json",
            f"{out}.json",
            "--csv",
            f"{out}.csv",
            "--plot",
            f"{out}.png",
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "settling time 2 % [s]" in text
    assert "Robustness (loop broken at the plant input)" in text
    assert Path(f"{out}.png").stat().st_size > 20_000
    data = json.loads(Path(f"{out}.json").read_text())
    # the table: 6 s, unit command step, 0.5 input step at 3 s (examples/double_integrator.toml)
    ref = simulate_linear(
        load_design_file(EXAMPLE), 6.0, command=1.0, disturbance=Step(0.5, at=3.0)
    )
    np.testing.assert_allclose(data["linear"]["columns"]["y[0]"], ref.column("y[0]"))
    assert data["linear"]["metrics"][0] == ref.metrics[0].to_dict()
    # RPFC rejects the matched disturbance: back at the command at the end
    assert abs(data["linear"]["metrics"][0]["steady_state_error"]) < 2e-3
    assert data["robustness"]["channels"][0]["phase_margin_deg"] > 30
    header = Path(f"{out}.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["t", "yc[0]", "y[0]", "u[0]"]
    assert {"u0[0]", "u1[0]", "sigma[0]"} <= set(header)


def test_design_prints_the_step_metrics(tmp_path, capsys):
    assert main(["design", str(EXAMPLE), "--json", str(tmp_path / "d.json")]) == 0
    assert "Step response ([simulation], 6 s, status ok)" in capsys.readouterr().out
    d = json.loads((tmp_path / "d.json").read_text())
    assert d["verdict"] == "STABLE"
    assert d["simulation"]["metrics"][0]["rise_time"] == pytest.approx(0.8)


def _without_simulation(tmp_path: Path) -> Path:
    text = EXAMPLE.read_text().split("[simulation]")[0]
    p = tmp_path / "plain.toml"
    p.write_text(text)
    return p


def test_design_file_without_simulation(tmp_path, capsys):
    p = _without_simulation(tmp_path)
    assert main(["design", str(p)]) == 0
    assert "Step response" not in capsys.readouterr().out
    assert main(["simulate", str(p)]) == 2
    assert "has no [simulation] table" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("table", "message"),
    [
        (
            "[simulation]\nduration = 1.0\ncommand = [1.0, 2.0, 3.0]\n",
            "simulation.command must hold 1",
        ),
        ("[simulation]\nduration = 1.0\ncomand = [1.0]\n", "unknown key simulation.comand"),
        ("[simulation]\nduration = -1.0\n", "simulation.duration"),
        ("[simulation]\ncommand = [1.0]\n", "missing the key 'duration'"),
    ],
)
def test_bad_simulation_tables_name_the_key(tmp_path, capsys, table, message):
    p = _without_simulation(tmp_path)
    p.write_text(p.read_text() + "\n" + table)
    assert main(["simulate", str(p)]) == 2
    assert message in capsys.readouterr().err


def test_a_diverging_linear_loop_exits_5(tmp_path, capsys):
    # non-minimum-phase plant, first point at 1: spectral radius 2 (docs/failures.md)
    p = tmp_path / "nmp.toml"
    p.write_text(
        "[plant]\nform = 'discrete'\nA = [[0.5, 0.0], [0.0, 0.8]]\nB = [[1.0], [1.0]]\n"
        "C = [[5.0, -4.0]]\ndt = 0.1\n\n[controller]\nkind = 'pfc'\n"
        "coincidence_points = [1, 5, 10]\ntime_constant = 0.3\n\n"
        "[simulation]\nduration = 300.0\n"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableDesignWarning)
        assert main(["design", str(p)]) == 3
        assert main(["simulate", str(p)]) == 5
    captured = capsys.readouterr()
    assert "diverged" in captured.err
    assert "no margins: this closed loop is UNSTABLE" in captured.out
