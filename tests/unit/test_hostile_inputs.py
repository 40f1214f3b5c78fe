"""The hostile-input catalogue: each bad input ends in one documented exit code and ONE
line on stderr naming the key or the path, never a traceback, with nothing written to
the output folder (docs/failures.md)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hostile import CAMPAIGN, DESIGN, SHORT, assert_one_line, run_cli
from rpfc.errors import EXIT_BAD_INPUT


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
    ("json-is-a-folder", "simulate", SHORT, ["--json", "{out}"], 2, "it is a directory"),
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
    got, err = run_cli(argv, capsys)
    assert got == code, err
    assert_one_line(err, key)
    assert sorted(p.name for p in out.iterdir()) == ["existing.txt"]  # nothing written
    assert (out / "existing.txt").read_text() == "keep"


@pytest.mark.parametrize("special", ["folder", "/proc/self/mem"])
def test_input_that_is_not_a_regular_readable_file(tmp_path, capsys, special):
    path = str(tmp_path) if special == "folder" else special
    if not Path(path).exists():
        pytest.skip("no /proc")
    got, err = run_cli(["simulate", path], capsys)
    assert got == EXIT_BAD_INPUT
    assert_one_line(err, path)
