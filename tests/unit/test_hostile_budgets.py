"""Budgets on every size a user controls: tune trials, flights per trial and validation
draws, a design file's linear simulation, a saved archive (test_hostile_view.py); each is
refused before the work with exit 7 naming the key. And the peak memory of an accepted
run stays within the budget plus the baseline of the same command on a tiny input."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from hostile import DESIGN, ROOT, assert_one_line, run_cli
from rpfc.budget import RUN_BYTES, SAMPLE_BYTES, TRIAL_BYTES, require

TUNING = ROOT / "examples" / "tuning"


def _tune(tmp_path: Path, name: str, **changes) -> Path:
    import tomli_w

    for f in TUNING.glob("*.toml"):
        shutil.copy(f, tmp_path / f.name)
    data = tomllib.loads((TUNING / name).read_text())
    for key, value in changes.items():
        table, _, leaf = key.rpartition(".")
        (data.setdefault(table, {}) if table else data)[leaf] = value
    path = tmp_path / "t.toml"
    path.write_text(tomli_w.dumps(data))
    return path


@pytest.mark.parametrize(
    ("name", "changes", "key"),
    [
        ("dc-motor-pfc.toml", {"trials": 10**9}, "trials asks for 1e+09 trials"),
        ("quadrotor-condition2.toml", {"flights.draws": 10**9}, "flights.draws asks for 1e+09"),
        (
            "quadrotor-condition2.toml",
            {"flights.validate_draws": 10**9},
            "flights.validate_draws asks for 1e+09",
        ),
    ],
)
def test_tune_sizes_are_budgeted_before_the_study(tmp_path, capsys, name, changes, key):
    pytest.importorskip("optuna")
    path = _tune(tmp_path, name, **changes)
    code, err = run_cli(["tune", str(path), "--out", str(tmp_path / "o")], capsys)
    assert code == 7, err
    assert_one_line(err, key)
    assert not (tmp_path / "o").exists()  # refused before the folder or its study


def test_trial_budget_is_the_stated_bytes_per_trial():
    """2 GiB hold exactly 2 GiB / TRIAL_BYTES trials, one more is refused."""
    limit = 2 * 1024**3
    require("trials", limit // TRIAL_BYTES, TRIAL_BYTES, "trials", budget=limit)
    with pytest.raises(Exception, match="trials asks for"):
        require("trials", limit // TRIAL_BYTES + 1, TRIAL_BYTES, "trials", budget=limit)


@pytest.mark.parametrize(
    ("duration", "budget", "code", "key"),
    [
        ("1000.0", "1M", 7, "simulation.duration asks for 1e+05 samples"),
        ("1e300", None, 2, "duration / dt gives 1e+302 samples"),
        ("1e5", None, 2, "at most 10 000 000"),
    ],
)
def test_a_design_files_simulation_is_budgeted(tmp_path, capsys, duration, budget, code, key):
    design = tmp_path / "d.toml"
    design.write_text(DESIGN.replace("duration = 6.0", f"duration = {duration}"))
    argv = (["--memory-budget", budget] if budget else []) + ["simulate", str(design)]
    got, err = run_cli(argv, capsys)
    assert got == code, err
    assert_one_line(err, key)


def _peak_rss_kib(argv: list[str], cwd: Path) -> int:
    """Peak resident memory (KiB) of ``rpfc ARGV`` in a fresh process."""
    code = (
        "import resource, subprocess, sys\n"
        "r = subprocess.run(sys.argv[1:], capture_output=True)\n"
        "assert r.returncode == 0, r.stderr.decode()\n"
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    rpfc = [sys.executable, "-m", "rpfc.cli"]
    out = subprocess.run(
        [sys.executable, "-c", code, *rpfc, *argv],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=900,
        check=True,
    )
    return int(out.stdout.split()[-1])


@pytest.mark.integration
def test_peak_memory_of_an_accepted_flight_stays_within_budget_plus_baseline(tmp_path):
    """The longest flight a 32 MiB budget accepts (its samples x SAMPLE_BYTES just under
    the budget) peaks at most 32 MiB above the same command flying 0.05 s (the baseline:
    the interpreter, numpy and the imports)."""
    budget = 32 * 1024**2
    scenario = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()
    samples = budget // SAMPLE_BYTES - 10
    dt = float(re.search(r"dt = ([0-9.]+)", scenario).group(1))
    for name, duration in (("tiny", 0.05), ("large", (samples - 1) * dt)):
        text = scenario.replace("duration = 100.0", f"duration = {duration!r}")
        (tmp_path / f"{name}.toml").write_text(text)
    flags = ["--memory-budget", str(budget), "simulate"]
    tail = ["--engine", "python", "--json", "r.json"]
    base = _peak_rss_kib([*flags, "tiny.toml", *tail], tmp_path)
    peak = _peak_rss_kib([*flags, "large.toml", *tail], tmp_path)
    print(f"peak RSS: baseline {base / 1024:.0f} MiB, accepted run {peak / 1024:.0f} MiB")
    assert peak <= base + budget // 1024
    # and one sample more than the budget holds is refused before the flight
    text = scenario.replace("duration = 100.0", f"duration = {(samples + 20) * dt!r}")
    (tmp_path / "over.toml").write_text(text)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    r = subprocess.run(
        [sys.executable, "-m", "rpfc.cli", *flags, "over.toml", *tail],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=300,
    )
    assert r.returncode == 7, r.stderr


def _campaign_file(tmp_path: Path, runs: int) -> Path:
    """A campaign of ``runs`` drawn masses on 0.05 s flights."""
    scenario = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()
    (tmp_path / "short.toml").write_text(scenario.replace("duration = 100.0", "duration = 0.05"))
    path = tmp_path / f"c{runs}.toml"
    path.write_text(
        f'name = "mem"\nbase = "short.toml"\nseed = 1\n[random]\ndraws = {runs}\n'
        '"mismatch.mass" = {uniform = [0.8, 1.2]}\n'
    )
    return path


@pytest.mark.integration
def test_peak_memory_of_an_accepted_campaign_stays_within_budget_plus_baseline(tmp_path):
    """The largest campaign a 64 MiB budget accepts (budget // RUN_BYTES runs) peaks at most
    64 MiB above the same campaign of one run (the baseline: the interpreter, the compiled
    kernels, PyArrow, Matplotlib); one run more is refused before any flight."""
    budget = 64 * 1024**2
    runs = budget // RUN_BYTES
    flags = ["--memory-budget", str(budget), "campaign"]
    one = _campaign_file(tmp_path, 1)
    many = _campaign_file(tmp_path, runs)
    base = _peak_rss_kib([*flags, one.name, "--out", "one"], tmp_path)
    peak = _peak_rss_kib([*flags, many.name, "--out", "many"], tmp_path)
    print(f"peak RSS: baseline {base / 1024:.0f} MiB, {runs} runs {peak / 1024:.0f} MiB")
    assert peak <= base + budget // 1024
    over = _campaign_file(tmp_path, runs + 1)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    r = subprocess.run(
        [sys.executable, "-m", "rpfc.cli", *flags, over.name, "--out", "over"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=300,
    )
    assert r.returncode == 7, r.stderr
    assert "campaign size" in r.stderr
    assert not (tmp_path / "over").exists()


# --- overflows and non-finite values ------------------------------------------------------


def test_non_finite_values_never_reach_json(tmp_path):
    """Every JSON rpfc writes is strict: NaN and inf (a design's 1/T for a tiny T, a
    diverged flight's metrics) are written as null, never as NaN/Infinity or a failure."""
    import json

    from rpfc.io import write_json

    data = {"a": float("inf"), "b": [float("nan"), 1.5, -float("inf")], "c": {"d": 2}}
    data["e"] = 1e308 * 10  # Python floats overflow to inf silently
    text = write_json(tmp_path / "x.json", data).read_text()
    got = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-finite {c} in JSON"))
    assert got == {"a": None, "b": [None, 1.5, None], "c": {"d": 2}, "e": None}


def test_an_overflowing_rotor_speed_is_refused_naming_the_key(tmp_path, capsys):
    scenario = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()
    text = scenario.replace("duration = 100.0", "duration = 0.05")
    text += "\n[limits]\nmax_tilt = 30.0\n"
    if "[actuators]" in text:
        text = text.replace("[actuators]\n", "[actuators]\nomega_max = 1e200\n", 1)
    else:
        text += "[actuators]\nomega_max = 1e200\n"
    path = tmp_path / "s.toml"
    path.write_text(text)
    code, err = run_cli(["simulate", str(path)], capsys)
    assert code == 2, err
    assert_one_line(err, "actuators.omega_max = 1e+200")


def test_a_tune_space_past_any_horizon_is_refused_naming_the_key(tmp_path, capsys):
    pytest.importorskip("optuna")
    path = _tune(tmp_path, "dc-motor-pfc.toml")
    data = tomllib.loads(path.read_text())
    data["space"]["first_point"]["high"] = 5e299
    import tomli_w

    path.write_text(tomli_w.dumps(data))
    code, err = run_cli(["tune", str(path), "--out", str(tmp_path / "o")], capsys)
    assert code == 2, err
    assert_one_line(err, "space.first_point.high: 5e+299 s is 5e+301 samples")


@pytest.mark.parametrize("address", ["garbage:::", "inproc://x", "tcp://"])
def test_a_garbage_scheduler_address_is_bad_input(tmp_path, capsys, address):
    pytest.importorskip("distributed")
    campaign = tmp_path / "c.toml"
    campaign.write_text('base = "paper-pfc-condition1"\n')
    argv = ["campaign", str(campaign), "--out", str(tmp_path / "o"), "--scheduler", address]
    code, err = run_cli(argv, capsys)
    assert code == 2, err
    assert_one_line(err, f"--scheduler {address!r} is not a Dask scheduler address")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("exc", "key"),
    [(OverflowError("(34, 'Numerical result out of range')"), "is out of range"),
     (ZeroDivisionError("float division by zero"), "gives a division by zero")],
)  # fmt: skip
def test_an_arithmetic_failure_is_bad_input_naming_the_file(exc, key):
    from rpfc._cli_boundary import failure

    code, message = failure(exc, Path("input.toml"))
    assert code == 2
    assert key in message
    assert "input.toml" in message
