"""The hostile-input contract beyond the file catalogue: the budget's configuration, the
error boundary's other exits (internal, environment, warnings), the API's strictness and
the engines' agreement on failures (docs/failures.md)."""

from __future__ import annotations

import asyncio
from concurrent.futures.process import BrokenProcessPool

import pytest

from hostile import DESIGN, SHORT, assert_one_line, run_cli
from rpfc.cli import main
from rpfc.errors import EXIT_BAD_INPUT, EXIT_RESOURCE_BUDGET


def test_budget_is_configurable(tmp_path, capsys, monkeypatch):
    """1 s at dt = 0.01 is 101 samples: refused under a 1 KiB budget, by flag and by env."""
    monkeypatch.delenv("RPFC_MEMORY_BUDGET", raising=False)
    src = tmp_path / "s.toml"
    src.write_text(SHORT)
    got, err = run_cli(["--memory-budget", "1K", "simulate", str(src)], capsys)
    assert got == EXIT_RESOURCE_BUDGET
    assert_one_line(err, "101 samples")
    assert "1 KiB" in err
    import os

    assert "RPFC_MEMORY_BUDGET" not in os.environ  # the flag's value is not left behind
    monkeypatch.setenv("RPFC_MEMORY_BUDGET", "1024")
    got, err = run_cli(["simulate", str(src)], capsys)
    assert got == EXIT_RESOURCE_BUDGET
    assert_one_line(err, "simulation.duration")
    monkeypatch.setenv("RPFC_MEMORY_BUDGET", "lots")
    got, err = run_cli(["simulate", str(src)], capsys)
    assert got == EXIT_BAD_INPUT
    assert_one_line(err, "RPFC_MEMORY_BUDGET")


def test_markup_in_a_name_is_printed_verbatim(tmp_path, capsys):
    src = tmp_path / "s.toml"
    src.write_text('name = "[/][bold]x"\n' + SHORT)
    got, _ = run_cli(["simulate", str(src)], capsys)
    assert got == 0


def test_internal_error_is_one_line_and_debug_shows_it(tmp_path, capsys, monkeypatch):
    import rpfc.designfile

    def boom(*_a, **_k):
        raise KeyError("boom")

    monkeypatch.setattr(rpfc.designfile, "load_design_file", boom)
    src = tmp_path / "d.toml"
    src.write_text(DESIGN)
    got, err = run_cli(["design", str(src)], capsys)
    assert got == 1
    assert_one_line(err, "internal error KeyError: 'boom'")
    with pytest.raises(KeyError):
        main(["--debug", "design", str(src)])


def test_environment_failure_is_exit_8(tmp_path, capsys, monkeypatch):
    import rpfc.io

    def full(*_a, **_k):
        raise OSError(28, "No space left on device", str(tmp_path / "d.json"))

    monkeypatch.setattr(rpfc.io, "write_json", full)
    src = tmp_path / "d.toml"
    src.write_text(DESIGN)
    got, err = run_cli(["design", str(src), "--json", str(tmp_path / "d.json")], capsys)
    assert got == 8
    assert_one_line(err, "No space left on device")


@pytest.mark.integration  # a fresh Python process
def test_warning_is_one_line(tmp_path):
    """A warning raised during a command reaches stderr as one line (a fresh process:
    pytest records warnings in-process)."""
    import subprocess
    import sys

    src = tmp_path / "d.toml"
    src.write_text(DESIGN)
    code = (
        "import sys, warnings, rpfc.designfile as d\n"
        "real = d.load_design_file\n"
        "def warn(*a, **k):\n"
        "    warnings.warn('careful\\nnow', RuntimeWarning, stacklevel=1)\n"
        "    return real(*a, **k)\n"
        "d.load_design_file = warn\n"
        "from rpfc.cli import main\n"
        f"sys.exit(main(['design', {str(src)!r}]))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.strip() == "rpfc design: warning: RuntimeWarning: careful now"


def test_a_broken_core_import_is_exit_1_in_one_line(monkeypatch, capsys):
    from rpfc import _cli_flight

    def fails(args):
        raise ModuleNotFoundError("No module named 'numba'", name="numba")

    monkeypatch.setattr(_cli_flight, "_cmd_reproduce", fails)
    got, err = run_cli(["reproduce"], capsys)
    assert got == 1
    assert_one_line(err, "broken installation: No module named 'numba'")


def _model():
    from rpfc import DiscreteModel

    return DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)


def _pfc(*args, **kwargs):
    from rpfc import PFC

    return PFC(_model(), *args, **kwargs)


def _discrete(dt):
    from rpfc import DiscreteModel

    return DiscreteModel([[1.0]], [[1.0]], [[1.0]], dt)


@pytest.mark.parametrize(
    ("build", "key"),
    [
        (lambda: _pfc((80, 90, 150), time_constant=True), "time_constant"),
        (lambda: _pfc((80, 90, 150), "0.2"), "time_constant"),
        (lambda: _pfc((80, 90, 10**12), 0.2), "coincidence_points"),
        (lambda: _discrete("0.01"), "dt"),
        (lambda: _discrete(True), "dt"),
    ],
    ids=["pfc-T-true", "pfc-T-string", "pfc-points-10**12", "model-dt-string", "model-dt-true"],
)
def test_api_refuses_like_the_files(build, key):
    from rpfc.errors import RpfcError

    with pytest.raises(RpfcError, match=key):
        build()


def test_step_refuses_a_column_state():
    import numpy as np

    from rpfc.errors import DesignError

    c = _pfc((80, 90, 150), 0.2)
    c.reset([0.0, 0.0])
    with pytest.raises(DesignError, match=r"x must have shape \(2,\), got \(2, 1\)"):
        c.step(np.zeros((2, 1)), [1.0])


def test_json_record_replaces_non_finite_by_null():
    """Strict JSON has no NaN: a non-finite metric of a run record becomes null."""
    import json

    from rpfc.io import json_safe as _json_safe

    assert json.dumps(_json_safe({"a": [float("nan"), 1.0]}), allow_nan=False) == (
        '{"a": [null, 1.0]}'
    )


@pytest.mark.parametrize(
    ("text", "code"),
    [
        ('[command]\nkind = "step"\n[limits]\nposition = 1e-9\n', 5),
        ('[command]\nkind = "step"\namplitude = [50.0, 0.0, 0.0]\n[limits]\ntilt = 1e-6\n', 4),
        ("[vehicle]\ngravity = 1e150\n", 5),
    ],
    ids=["position", "tilt", "gravity-1e150"],
)
def test_engines_fail_alike(tmp_path, capsys, text, code):
    """The same failing flight: the same exit code and the same one-line message."""
    src = tmp_path / "s.toml"
    src.write_text(SHORT + text)
    lines = {}
    for engine in ("compiled", "python"):
        got, err = run_cli(["simulate", str(src), "--engine", engine], capsys)
        assert got == code, err
        lines[engine] = err.strip()
    assert lines["compiled"] == lines["python"]
    assert len(lines["python"].splitlines()) == 1


@pytest.mark.parametrize(
    ("exc", "key"),
    [
        (TimeoutError("no scheduler at tcp://10.255.255.1:8786"), "timed out"),
        (asyncio.CancelledError("lost workers"), "--resume"),
        (BrokenProcessPool("dead"), "--resume"),
        (PermissionError(13, "Permission denied", "/ro/out"), "Permission denied: /ro/out"),
    ],
    ids=["scheduler-timeout", "cancelled", "broken-pool", "read-only"],
)
def test_environment_failures_are_exit_8(tmp_path, capsys, monkeypatch, exc, key):
    from rpfc import _cli_flight

    def fails(args):
        raise exc

    monkeypatch.setattr(_cli_flight, "_cmd_reproduce", fails)
    got, err = run_cli(["reproduce", "--out", str(tmp_path / "r")], capsys)
    assert got == 8
    assert_one_line(err, key)
