"""The hostile-input catalogue: each bad input ends in one documented exit code and ONE
line on stderr naming the key or the path, never a traceback, with nothing written to
the output folder (docs/failures.md)."""

from __future__ import annotations

import asyncio
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import pytest

from rpfc.cli import main
from rpfc.errors import EXIT_BAD_INPUT, EXIT_RESOURCE_BUDGET

ROOT = Path(__file__).resolve().parents[2]
DESIGN = (ROOT / "examples" / "double_integrator.toml").read_text()
SHORT = "[simulation]\nduration = 1.0\n"
CAMPAIGN = 'base = "paper-pfc-condition1"\n'


def _nines(n: int) -> str:
    return "9" * n


# (case id, command, file text (str/bytes) or None, extra argv, exit code, key in message)
CASES = [
    (
        "huge-int",
        "simulate",
        SHORT + f"[vehicle]\nmass = {_nines(5000)}\n",
        [],
        2,
        "input.toml has more than 4300 digits",
    ),
    ("non-utf8", "simulate", b'name = "\xff"\n', [], 2, "input.toml is not UTF-8 text"),
    (
        "nested-too-deeply",
        "simulate",
        "a = " + "[" * 100_000 + "]" * 100_000 + "\n",
        [],
        2,
        "input.toml is nested too deeply",
    ),
    (
        "cp-1e12-float",
        "design",
        DESIGN.replace("[80, 90, 150]", "[80, 90, 1e12]"),
        [],
        2,
        "controller.coincidence_points[2]",
    ),
    (
        "cp-10**12",
        "design",
        DESIGN.replace("[80, 90, 150]", "[80, 90, 1000000000000]"),
        [],
        7,
        "coincidence_points",
    ),
    (
        "sigma-cp-10**12",
        "design",
        DESIGN.replace("[100, 110, 200]", "[100, 110, 1000000000000]"),
        [],
        7,
        "sigma_coincidence_points",
    ),
    ("duration-1e9", "simulate", "[simulation]\nduration = 1e9\n", [], 7, "simulation.duration"),
    ("delay-1e12", "simulate", SHORT + "[actuators]\ndelay = 1e12\n", [], 7, "actuators.delay"),
    (
        "mpc-horizon-1e8",
        "simulate",
        SHORT + '[controller]\nkind = "mpc"\n[controller.translational]\nhorizon = 100000000\n',
        [],
        7,
        "controller.translational.horizon",
    ),
    (
        "dryden-length",
        "simulate",
        SHORT + '[wind]\nturbulence = "moderate"\nairspeed = 1e-300\n',
        [],
        7,
        "wind.turbulence",
    ),
    ("tilt-time-inf", "simulate", SHORT + "[limits]\ntilt_time = inf\n", [], 2, "limits.tilt_time"),
    ("sensor-seed-negative", "simulate", SHORT + "[sensors]\nseed = -1\n", [], 2, "sensors.seed"),
    ("wind-seed-negative", "simulate", SHORT + "[wind]\nseed = -1\n", [], 2, "wind.seed"),
    (
        "command-start-nan",
        "simulate",
        SHORT + '[command]\nkind = "step"\nstart = nan\n',
        [],
        2,
        "command.start",
    ),
    (
        "gust-start-nan",
        "simulate",
        SHORT + "[wind]\ngusts = [{start = nan, length = 1.0, amplitude = [1.0, 0.0, 0.0]}]\n",
        [],
        2,
        "wind.gusts[0].start",
    ),
    ("wind-drag-nan", "simulate", SHORT + "[wind]\ndrag = nan\n", [], 2, "wind.drag"),
    ("condition-7", "simulate", "condition = 7\n" + SHORT, [], 2, "condition"),
    (
        "gravity-1e308-compiled",
        "simulate",
        SHORT + "[vehicle]\ngravity = 1e308\n",
        ["--engine", "compiled", "--json", "{out}/r.json"],
        2,
        "vehicle.gravity",
    ),
    (
        "gravity-1e308-python",
        "simulate",
        SHORT + "[vehicle]\ngravity = 1e308\n",
        ["--engine", "python", "--json", "{out}/r.json"],
        2,
        "vehicle.gravity",
    ),
    ("design-dt-true", "design", DESIGN.replace("dt = 0.01", "dt = true"), [], 2, "plant.dt"),
    ("design-dt-string", "design", DESIGN.replace("dt = 0.01", 'dt = "0.01"'), [], 2, "plant.dt"),
    (
        "draws-1e9",
        "campaign",
        CAMPAIGN + '[random]\ndraws = 1000000000\n"mismatch.mass" = {uniform = [0.9, 1.1]}\n',
        ["--out", "{out}/c"],
        7,
        "campaign size",
    ),
    (
        "grid-2x3000x3000",
        "campaign",
        CAMPAIGN + '[grid]\n"controller.kind" = ["pfc", "rpfc"]\n'
        f'"mismatch.mass" = [{", ".join(["1.0"] * 3000)}]\n'
        f'"mismatch.inertia" = [{", ".join(["1.0"] * 3000)}]\n',
        ["--out", "{out}/c"],
        7,
        "campaign size",
    ),
    (
        "uniform-strings",
        "campaign",
        CAMPAIGN + '[random]\n"mismatch.mass" = {uniform = ["a","b"]}\n',
        ["--out", "{out}/c"],
        2,
        "random.mismatch.mass.uniform[0]",
    ),
    (
        "normal-negative-std",
        "campaign",
        CAMPAIGN + '[random]\n"mismatch.mass" = {normal = [1, -1]}\n',
        ["--out", "{out}/c"],
        2,
        "random.mismatch.mass.normal",
    ),
    (
        "loguniform-negative",
        "campaign",
        CAMPAIGN + '[random]\n"mismatch.mass" = {loguniform = [-1, 1]}\n',
        ["--out", "{out}/c"],
        2,
        "random.mismatch.mass.loguniform",
    ),
    (
        "uniform-reversed",
        "campaign",
        CAMPAIGN + '[random]\n"mismatch.mass" = {uniform = [1.2, 0.8]}\n',
        ["--out", "{out}/c"],
        2,
        "random.mismatch.mass.uniform",
    ),
    (
        "uniform-nan",
        "campaign",
        CAMPAIGN + '[random]\n"mismatch.mass" = {uniform = [nan, 1]}\n',
        ["--out", "{out}/c"],
        2,
        "random.mismatch.mass.uniform[0]",
    ),
    (
        "grid-wrong-type",
        "campaign",
        CAMPAIGN + '[grid]\n"mismatch.mass" = ["x"]\n',
        ["--out", "{out}/c"],
        2,
        "mismatch.mass",
    ),
    (
        "grid-condition-2.7",
        "campaign",
        CAMPAIGN + "[grid]\ncondition = [2.7]\n",
        ["--out", "{out}/c"],
        2,
        "condition",
    ),
    (
        "grid-condition-7",
        "campaign",
        CAMPAIGN + "[grid]\ncondition = [7]\n",
        ["--out", "{out}/c"],
        2,
        "condition",
    ),
    (
        "campaign-seed-negative",
        "campaign",
        CAMPAIGN + "seed = -1\n",
        ["--out", "{out}/c"],
        2,
        "seed",
    ),
    (
        "ragged-matrix",
        "design",
        DESIGN.replace("A = [[0.0, 1.0], [0.0, 0.0]]", "A = [[0.0, 1.0], [0.0]]"),
        [],
        2,
        "plant.A",
    ),
    (
        "overflowing-plant",
        "design",
        DESIGN.replace("B = [[0.0], [1.0]]", "B = [[0.0], [1e308]]"),
        [],
        2,
        "non-finite",
    ),
    (
        "overflowing-hold",
        "design",
        DESIGN.replace("A = [[0.0, 1.0], [0.0, 0.0]]", "A = [[1e12, 1.0], [0.0, 0.0]]"),
        [],
        2,
        "zero-order hold",
    ),
    (
        "dryden-airspeed-overflow",
        "simulate",
        SHORT + '[wind]\nturbulence = "moderate"\nairspeed = 1e308\n',
        [],
        2,
        "wind.airspeed",
    ),
    (
        "name-is-markup-flight-fails",
        "simulate",
        'name = "[/]"\n' + SHORT + '[command]\nkind = "step"\n[limits]\nposition = 1e-9\n',
        ["--json", "{out}/../r.json"],
        5,
        "position_diverged",
    ),
    (
        "choice-wrong-type",
        "campaign",
        CAMPAIGN + '[random]\n"mismatch.mass" = {choice = [1.0, "heavy"]}\n',
        ["--out", "{out}/c"],
        2,
        "random.mismatch.mass.choice[1]",
    ),
    ("workers-0", "campaign", CAMPAIGN, ["--out", "{out}/c", "--workers", "0"], 2, "--workers"),
    ("json-is-a-folder", "simulate", SHORT, ["--json", "{out}"], 2, "is a folder"),
    ("out-is-a-file", "campaign", CAMPAIGN, ["--out", "{out}/existing.txt"], 2, "is not a folder"),
    (
        "export-out-is-a-file",
        "export-c",
        DESIGN,
        ["--out", "{out}/existing.txt"],
        2,
        "is not a folder",
    ),
]


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # a usage error: argparse exits 2
        code = int(exc.code or 0)
    return code, capsys.readouterr().err


def _assert_one_line(err: str, key: str) -> None:
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    assert key in lines[0], lines[0]


@pytest.mark.parametrize(
    ("command", "text", "extra", "code", "key"),
    [c[1:] for c in CASES],
    ids=[c[0] for c in CASES],
)
def test_hostile_file(tmp_path, capsys, command, text, extra, code, key):
    out = tmp_path / "out"
    out.mkdir()
    (out / "existing.txt").write_text("keep")
    src = tmp_path / "input.toml"
    src.write_bytes(text if isinstance(text, bytes) else text.encode())
    argv = [command, str(src), *(a.replace("{out}", str(out)) for a in extra)]
    got, err = _run(argv, capsys)
    assert got == code, err
    _assert_one_line(err, key)
    assert sorted(p.name for p in out.iterdir()) == ["existing.txt"]  # nothing written
    assert (out / "existing.txt").read_text() == "keep"


@pytest.mark.parametrize("special", ["folder", "/proc/self/mem"])
def test_input_that_is_not_a_regular_readable_file(tmp_path, capsys, special):
    path = str(tmp_path) if special == "folder" else special
    if not Path(path).exists():
        pytest.skip("no /proc")
    got, err = _run(["simulate", path], capsys)
    assert got == EXIT_BAD_INPUT
    _assert_one_line(err, path)


def test_budget_is_configurable(tmp_path, capsys, monkeypatch):
    """1 s at dt = 0.01 is 101 samples: refused under a 1 KiB budget, by flag and by env."""
    monkeypatch.delenv("RPFC_MEMORY_BUDGET", raising=False)
    src = tmp_path / "s.toml"
    src.write_text(SHORT)
    got, err = _run(["--memory-budget", "1K", "simulate", str(src)], capsys)
    assert got == EXIT_RESOURCE_BUDGET
    _assert_one_line(err, "101 samples")
    assert "1 KiB" in err
    import os

    assert "RPFC_MEMORY_BUDGET" not in os.environ  # the flag's value is not left behind
    monkeypatch.setenv("RPFC_MEMORY_BUDGET", "1024")
    got, err = _run(["simulate", str(src)], capsys)
    assert got == EXIT_RESOURCE_BUDGET
    _assert_one_line(err, "simulation.duration")
    monkeypatch.setenv("RPFC_MEMORY_BUDGET", "lots")
    got, err = _run(["simulate", str(src)], capsys)
    assert got == EXIT_BAD_INPUT
    _assert_one_line(err, "RPFC_MEMORY_BUDGET")


def test_markup_in_a_name_is_printed_verbatim(tmp_path, capsys):
    src = tmp_path / "s.toml"
    src.write_text('name = "[/][bold]x"\n' + SHORT)
    got, _ = _run(["simulate", str(src)], capsys)
    assert got == 0


def test_internal_error_is_one_line_and_debug_shows_it(tmp_path, capsys, monkeypatch):
    import rpfc.designfile

    def boom(*_a, **_k):
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(rpfc.designfile, "load_design_file", boom)
    src = tmp_path / "d.toml"
    src.write_text(DESIGN)
    got, err = _run(["design", str(src)], capsys)
    assert got == 1
    _assert_one_line(err, "internal error ZeroDivisionError: boom")
    with pytest.raises(ZeroDivisionError):
        main(["--debug", "design", str(src)])


def test_environment_failure_is_exit_8(tmp_path, capsys, monkeypatch):
    import rpfc.io

    def full(*_a, **_k):
        raise OSError(28, "No space left on device", str(tmp_path / "d.json"))

    monkeypatch.setattr(rpfc.io, "write_json", full)
    src = tmp_path / "d.toml"
    src.write_text(DESIGN)
    got, err = _run(["design", str(src), "--json", str(tmp_path / "d.json")], capsys)
    assert got == 8
    _assert_one_line(err, "No space left on device")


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
    got, err = _run(["reproduce"], capsys)
    assert got == 1
    _assert_one_line(err, "broken installation: No module named 'numba'")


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

    from rpfc.sim.result import _json_safe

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
        got, err = _run(["simulate", str(src), "--engine", engine], capsys)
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
    got, err = _run(["reproduce", "--out", str(tmp_path / "r")], capsys)
    assert got == 8
    _assert_one_line(err, key)
