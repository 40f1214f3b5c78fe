"""``rpfc compare``'s options: an integer option out of range, an empty or repeated
controller list, a scenario with ``--vehicle`` and a Crazyflie option without it are
refused with exit 2 naming the option, before the banner; the table names RPFC as what
the ratios divide by only when RPFC was flown."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from hostile import ROOT
from rpfc.cli import main
from rpfc.errors import ScenarioError
from rpfc.report.compare import check_controller_kinds

SCENARIO = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()


def _short(tmp_path: Path, duration: str = "0.3") -> Path:
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.replace("duration = 100.0", f"duration = {duration}"))
    return path


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """``rpfc ARGV`` in-process: (exit code, stdout, stderr)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # a usage error: argparse exits 2
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def _refused(argv: list[str], capsys: pytest.CaptureFixture[str], *named: str) -> str:
    code, out, err = _run(argv, capsys)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("rpfc compare: error:"), lines[0]
    assert "internal error" not in lines[0]
    for text in named:
        assert text in lines[0], lines[0]
    assert "flying" not in out
    assert "comparing" not in out
    return lines[0]


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--seed", "-1"),
        ("--seed", "1.5"),
        ("--seed", "x"),
        ("--monte-carlo", "-1"),
        ("--monte-carlo", "2.0"),
    ],
)
def test_a_crazyflie_integer_option_out_of_range_is_refused_at_parsing(option, value, capsys):
    argv = ["compare", "--vehicle", "cf21B_500", "--controllers", "rpfc", "--monte-carlo", "1"]
    line = _refused([*argv, option, value], capsys, f"argument {option}", "whole number >= 0")
    assert value in line


@pytest.fixture
def fake_crazyflie(monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    """compare_crazyflie and the firmware check replaced: what the CLI hands them."""
    import rpfc.crazyflie.compare as cf_compare
    import rpfc.crazyflie.firmware as cf_firmware

    seen: dict[str, Any] = {}

    def fake(vehicle: str, names: list[str], firmware: Any, **kw: Any) -> Any:
        seen.update(vehicle=vehicle, names=names, firmware=firmware, **kw)
        return cf_compare.CrazyflieComparison(vehicle=vehicle, monte_carlo=kw["monte_carlo"])

    monkeypatch.setattr(cf_compare, "compare_crazyflie", fake)
    monkeypatch.setattr(cf_firmware, "resolve_firmware", lambda firmware=None: Path("."))
    return seen


@pytest.mark.parametrize(
    ("extra", "monte_carlo", "seed"),
    [([], 500, 0), (["--monte-carlo", "0", "--seed", "7"], 0, 7), (["--seed", "0"], 500, 0)],
)
def test_crazyflie_integer_options_and_their_defaults_reach_the_comparison(
    fake_crazyflie, tmp_path, capsys, extra, monte_carlo, seed
):
    argv = ["compare", "--vehicle", "cf21B_500", "--controllers", "rpfc, pfc"]
    code, out, err = _run([*argv, "--out", str(tmp_path / "o"), *extra], capsys)
    assert (code, err) == (0, "")
    assert fake_crazyflie["names"] == ["rpfc", "pfc"]
    assert (fake_crazyflie["monte_carlo"], fake_crazyflie["seed"]) == (monte_carlo, seed)
    assert f"(Monte Carlo of {monte_carlo} vehicles, seed {seed})" in out
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["crazyflie.csv", "crazyflie.md"]


@pytest.mark.parametrize(
    ("controllers", "named"),
    [
        ("pfc,pfc", "--controllers names pfc twice"),
        ("pfc, rpfc,pfc,rpfc", "--controllers names pfc, rpfc twice"),
        ("", "--controllers is empty"),
        (" , ", "--controllers is empty"),
        ("pfc,,rpfc", "holds an empty name"),
        ("pfc,", "holds an empty name"),
    ],
)
def test_a_loose_controller_list_is_refused(tmp_path, capsys, controllers, named):
    _refused(["compare", str(_short(tmp_path)), "--controllers", controllers], capsys, named)


@pytest.mark.parametrize("controllers", ["rpfc,rpfc", ""])
def test_a_loose_crazyflie_controller_list_is_refused_before_the_banner(
    fake_crazyflie, capsys, controllers
):
    _refused(["compare", "--vehicle", "cf21B_500", "--controllers", controllers], capsys)
    assert fake_crazyflie == {}


def test_the_library_refuses_a_controller_given_twice():
    with pytest.raises(ScenarioError, match="controllers: pfc given twice"):
        check_controller_kinds(["pfc", "rpfc", "pfc"])


def test_a_scenario_and_a_vehicle_together_are_refused(tmp_path, capsys):
    argv = ["compare", str(_short(tmp_path)), "--vehicle", "cf21B_500"]
    _refused(argv, capsys, "give a SCENARIO.toml", "--vehicle NAME", "not both")


def test_neither_a_scenario_nor_a_vehicle_is_refused(capsys):
    _refused(["compare"], capsys, "name a SCENARIO.toml file, or a Crazyflie --vehicle")


@pytest.mark.parametrize(
    ("extra", "named"),
    [
        (["--monte-carlo", "5"], "--monte-carlo: only with --vehicle"),
        (["--seed", "3"], "--seed: only with --vehicle"),
        (["--firmware", "."], "--firmware: only with --vehicle"),
        (["--monte-carlo", "5", "--seed", "3"], "--monte-carlo, --seed: only with --vehicle"),
    ],
)
def test_a_crazyflie_option_without_a_vehicle_is_refused(tmp_path, capsys, extra, named):
    _refused(["compare", str(_short(tmp_path)), "--controllers", "pfc", *extra], capsys, named)


def test_json_with_a_vehicle_is_refused(fake_crazyflie, tmp_path, capsys):
    argv = ["compare", "--vehicle", "cf21B_500", "--json", str(tmp_path / "c.json")]
    _refused(argv, capsys, "--json: only with a SCENARIO.toml")
    assert list(tmp_path.iterdir()) == []


def test_without_rpfc_the_table_claims_no_ratio(tmp_path, capsys):
    out_dir = tmp_path / "o"
    argv = ["compare", str(_short(tmp_path)), "--controllers", "pfc,pid", "--out", str(out_dir)]
    code, out, err = _run(argv, capsys)
    assert (code, err) == (0, "")
    assert "paper-pfc-condition1: value (no ratio: RPFC not flown)" in out
    assert "ratio to RPFC" not in out
    assert "x)" not in out  # no cell holds a ratio
    markdown = (out_dir / "compare.md").read_text()
    assert markdown.endswith("(values; no ratios: RPFC was not flown)\n")
    assert "Metrics: value (no ratio: RPFC not flown)" in (out_dir / "compare.html").read_text()


def test_with_rpfc_the_ratios_name_rpfc(tmp_path, capsys):
    argv = ["compare", str(_short(tmp_path)), "--controllers", "pfc,rpfc"]
    code, out, err = _run(argv, capsys)
    assert (code, err) == (0, "")
    assert "paper-pfc-condition1: value (ratio to RPFC)" in out
    ise_x = next(line for line in out.splitlines() if "ISE x" in line)
    assert ise_x.count("x)") == 2  # both cells carry their ratio, RPFC's is 1x
    assert "(1x)" in ise_x
