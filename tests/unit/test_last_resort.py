"""The last resort of the command boundary: an arithmetic or recursion failure that
escapes a command (an overflow, a zero division, too deep a nesting) is bad input, exit 2,
one line naming the input file, never a traceback."""

from __future__ import annotations

import pytest

import rpfc.sim.scenario
from hostile import ROOT, assert_one_line, run_cli

SCENARIO = ROOT / "scenarios" / "paper-pfc-condition1.toml"


@pytest.mark.parametrize(
    ("exc", "says"),
    [
        (OverflowError("math range error"), "is out of range"),
        (ZeroDivisionError("float division by zero"), "gives a division by zero"),
        (RecursionError("maximum recursion depth exceeded"), "is nested too deeply"),
    ],
)
def test_an_escaping_failure_is_exit_2_naming_the_input(monkeypatch, capsys, exc, says):
    def broken(*_, **__):
        raise exc

    monkeypatch.setattr(rpfc.sim.scenario, "load_scenario", broken)
    code, err = run_cli(["simulate", str(SCENARIO), "--engine", "python"], capsys)
    assert code == 2
    assert_one_line(err, says)
    assert str(SCENARIO) in err
    assert err.startswith("rpfc simulate: error: ")


def test_a_deeply_nested_file_is_exit_2_naming_it(tmp_path, capsys):
    path = tmp_path / "deep.toml"
    path.write_text("a = " + "[" * 50_000 + "]" * 50_000 + "\n")
    code, err = run_cli(["simulate", str(path)], capsys)
    assert code == 2
    assert_one_line(err, f"{path} is nested too deeply")


def test_with_debug_the_traceback_is_shown(monkeypatch, capsys):
    def broken(*_, **__):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(rpfc.sim.scenario, "load_scenario", broken)
    with pytest.raises(ZeroDivisionError):
        run_cli(["--debug", "simulate", str(SCENARIO)], capsys)
