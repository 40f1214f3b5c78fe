"""The ``rpfc`` command always has every subcommand, and a missing optional extra gives
a one-line message naming the extra (exit 2), never a missing command or a traceback."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import pytest

import rpfc
from rpfc import _cli_flight
from rpfc.cli import build_parser, main
from rpfc.sim.scenario import SimulationSettings, scenario_to_toml


def _subcommands(parser: argparse.ArgumentParser) -> set[str]:
    (action,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return set(action.choices)


def test_every_subcommand_is_registered() -> None:
    expected = {"design", "export-c", "simulate", "reproduce", "compare", "campaign"}
    assert expected <= _subcommands(build_parser())


def _short_scenario(tmp_path: Path, kind: str) -> Path:
    base = rpfc.paper_scenario("rpfc", 1)
    s = base.replace(
        simulation=SimulationSettings(duration=0.05),
        controller=dataclasses.replace(base.controller, kind=kind),
    )
    path = tmp_path / f"{kind}.toml"
    path.write_text(scenario_to_toml(s))
    return path


def _one_line_error(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err, err
    assert "Traceback" not in err
    return err


def test_mpc_without_osqp_names_the_baselines_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _short_scenario(tmp_path, "mpc")
    monkeypatch.setitem(sys.modules, "osqp", None)  # "import osqp" raises ImportError
    assert main(["simulate", str(path), "--engine", "python"]) == 2
    err = _one_line_error(capsys)
    assert err.startswith("rpfc simulate: error:")
    assert "pip install 'rpfc[baselines]'" in err


def test_dask_campaign_without_dask_names_the_distributed_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _short_scenario(tmp_path, "pfc")
    campaign = tmp_path / "c.toml"
    campaign.write_text('name = "c"\nbase = "pfc.toml"\n\n[grid]\n"controller.kind" = ["pfc"]\n')
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    code = main(
        [
            "campaign",
            str(campaign),
            "--out",
            str(tmp_path / "out"),
            "--dask-local",
            "1",
            "--no-plots",
        ]
    )
    assert code == 2
    assert "pip install 'rpfc[distributed]'" in _one_line_error(capsys)


@pytest.mark.parametrize(
    ("module", "extra"),
    [
        ("osqp", "baselines"),
        ("dask.array", "distributed"),
        ("distributed", "distributed"),
        ("control", "control"),
    ],
)
def test_an_import_error_of_an_extra_anywhere_is_a_one_line_exit_2(
    module: str,
    extra: str,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    def fails(args: argparse.Namespace) -> int:
        raise ModuleNotFoundError(f"No module named {module!r}", name=module)

    monkeypatch.setattr(_cli_flight, "_cmd_reproduce", fails)
    assert main(["reproduce"]) == 2
    err = _one_line_error(capsys)
    assert err == (
        f"rpfc reproduce: error: this needs the optional module {module!r}: "
        f"pip install 'rpfc[{extra}]'"
    )


def test_an_import_error_of_a_core_module_is_not_swallowed(monkeypatch: pytest.MonkeyPatch) -> None:
    def fails(args: argparse.Namespace) -> int:
        raise ModuleNotFoundError("No module named 'numba'", name="numba")

    monkeypatch.setattr(_cli_flight, "_cmd_reproduce", fails)
    with pytest.raises(ModuleNotFoundError, match="numba"):
        main(["--debug", "reproduce"])


SWEEP = Path(__file__).resolve().parents[2] / "campaigns" / "paper-disturbance-sweep.toml"


@pytest.mark.parametrize("option", ["--connect-timeout", "--worker-wait"])
@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "soon"])
def test_campaign_dask_waits_must_be_positive_seconds(option, value, capsys):
    from rpfc.cli import main

    with pytest.raises(SystemExit) as exc:  # a usage error: argparse exits
        main(["campaign", str(SWEEP), option, value])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert option in err
    assert err.count("\n") == 1


def test_campaign_dask_waits_reach_run_campaign(monkeypatch, tmp_path):
    import rpfc.campaign

    seen = {}

    def fake_run_campaign(spec, out, **kw):
        seen.update(kw)
        raise KeyboardInterrupt  # stop before any work

    monkeypatch.setattr(rpfc.campaign, "run_campaign", fake_run_campaign)
    from rpfc.cli import main

    main(
        [
            "campaign",
            str(SWEEP),
            "--out",
            str(tmp_path / "o"),
            "--connect-timeout",
            "2.5",
            "--worker-wait",
            "7",
        ]
    )
    assert seen["connect_timeout"] == 2.5
    assert seen["worker_wait"] == 7.0
