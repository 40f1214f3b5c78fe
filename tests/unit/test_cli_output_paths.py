"""The output files of the command line: written whole even when standard output is
closed by its reader (exit 141), a write error names the user's path (never rpfc's hidden
staging folder), ``--plot`` writes the format its suffix names (or is refused before the
flight), two options naming one file are refused, and a printed shell command can be
pasted whatever the path."""

from __future__ import annotations

import errno
import json
import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from matplotlib.figure import Figure

from hostile import DESIGN, ROOT
from rpfc._cli_boundary import failure
from rpfc.cli import main
from rpfc.errors import EnvironmentFailureError
from rpfc.io import FIGURE_FORMATS, atomic_write_text, output_transaction, real_place
from rpfc.report.plots import save_figure

SCENARIO = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()
SHORT = SCENARIO.replace("duration = 100.0", "duration = 0.5")  # 51 samples at dt = 0.01


def _scenario(tmp_path: Path) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(SHORT)
    return path


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


# ---------------------------------------------------------------- a closed standard output


def _closed_stdout(argv: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    """``python -m rpfc ARGV`` whose standard output is a pipe nobody reads (its read end
    closed before the start: every write to it fails with EPIPE, as after ``| head -1``)."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    try:
        return subprocess.run(
            [sys.executable, "-m", "rpfc", *argv],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            cwd=cwd,
            env=env,
            timeout=300,
            check=False,
        )
    finally:
        os.close(write_end)


def test_design_with_a_closed_stdout_writes_its_json_and_exits_141(tmp_path):
    (tmp_path / "d.toml").write_text(DESIGN)
    proc = _closed_stdout(["design", "d.toml", "--json", "closed.json"], tmp_path)
    assert (proc.returncode, proc.stderr) == (141, "")
    assert main(["design", str(tmp_path / "d.toml"), "--json", str(tmp_path / "open.json")]) == 0
    assert (tmp_path / "closed.json").read_bytes() == (tmp_path / "open.json").read_bytes()


def test_simulate_with_a_closed_stdout_writes_every_output_and_exits_141(tmp_path):
    _scenario(tmp_path)
    argv = ["simulate", "s.toml", "--engine", "python", "--json", "r.json", "--csv", "r.csv"]
    proc = _closed_stdout(argv, tmp_path)
    assert (proc.returncode, proc.stderr) == (141, "")
    run = json.loads((tmp_path / "r.json").read_text())["runs"][0]
    assert (run["name"], run["status"]) == ("paper-pfc-condition1", "ok")
    rows = (tmp_path / "r.csv").read_text().splitlines()
    assert rows[0].startswith("t,x,y,z,")
    assert len(rows) == 1 + 51  # the header and 0.5 s at dt = 0.01, both ends
    units = json.loads((tmp_path / "r.units.json").read_text())
    assert [f["name"] for f in units["fields"]] == rows[0].split(",")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "r.csv",
        "r.json",
        "r.units.json",
        "s.toml",
    ]


def test_a_closed_stdout_keeps_an_error_and_its_code(tmp_path):
    proc = _closed_stdout(["simulate", "missing.toml"], tmp_path)
    assert proc.returncode == 2
    assert proc.stderr == "rpfc simulate: error: scenario file not found: missing.toml\n"


def test_schema_to_a_closed_stdout_exits_141_quietly(tmp_path):
    proc = _closed_stdout(["schema", "scenario"], tmp_path)
    assert (proc.returncode, proc.stderr) == (141, "")


# ------------------------------------------------------------ write errors name the user's path


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
@pytest.mark.parametrize("option", ["--json", "--csv"])
def test_a_file_in_a_folder_that_takes_none_is_named_by_its_path(tmp_path, capsys, option):
    target = f"/proc/x{option.replace('--', '.')}"
    argv = ["simulate", str(_scenario(tmp_path)), "--engine", "python", option, target]
    code, _, err = _run(argv, capsys)
    assert code == 8
    assert err == (
        f"rpfc simulate: error: cannot write {target}: making a file in /proc failed: "
        "No such file or directory\n"
    )


def test_a_staging_folder_that_cannot_be_made_names_the_target(tmp_path, monkeypatch):
    def full(*args: object, **kwargs: object) -> str:
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / ".rpfc-staging-1-x"))

    monkeypatch.setattr(tempfile, "mkdtemp", full)
    target = tmp_path / "r.json"
    with pytest.raises(EnvironmentFailureError) as info, output_transaction([tmp_path]):
        atomic_write_text(target, "{}")
    assert str(info.value) == (
        f"cannot write {target}: making a file in {tmp_path.resolve()} failed: "
        "No space left on device"
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("name", "real"),
    [
        ("/o/.rpfc-staging-12-ab_3xk9q/r.json", "/o/r.json"),
        (
            "/o/.rpfc-staging-12-ab_3xk9q/flights/.pfc.npz.rpfc-12-k2j4h6g8.tmp",
            "/o/flights/pfc.npz",
        ),
        ("/o/.a.rpfc-1-b.json.rpfc-99-x1y2z3w4.bak.tmp", "/o/a.rpfc-1-b.json"),
        ("/o/.rpfc-staging-12-ab_3xk9q", "/o"),
        ("/o/r.json", "/o/r.json"),
        ("/o/.rpfc-staging-notapid/r.json", "/o/.rpfc-staging-notapid/r.json"),
    ],
)
def test_an_error_naming_a_staged_file_is_shown_with_its_real_place(name, real):
    assert real_place(name) == real
    code, message = failure(PermissionError(errno.EACCES, "Permission denied", name))
    assert (code, message) == (8, f"Permission denied: {real}")


# ---------------------------------------------------------------------- --plot and its format

#: The first bytes of each figure format (from the formats' specifications).
MAGIC = {
    "png": (b"\x89PNG\r\n\x1a\n",),
    "pdf": (b"%PDF-",),
    "svg": (b"<?xml",),
    "svgz": (b"\x1f\x8b",),  # gzip
    "eps": (b"%!PS-Adobe",),
    "ps": (b"%!PS-Adobe",),
    "jpg": (b"\xff\xd8\xff",),
    "jpeg": (b"\xff\xd8\xff",),
    "tif": (b"II*\x00", b"MM\x00*"),
    "tiff": (b"II*\x00", b"MM\x00*"),
    "webp": (b"RIFF",),
}


def test_every_figure_format_has_its_magic_listed():
    assert sorted(MAGIC) == sorted(FIGURE_FORMATS)


@pytest.mark.parametrize("fmt", FIGURE_FORMATS)
def test_save_figure_writes_the_format_its_suffix_names(tmp_path, fmt):
    fig = Figure(figsize=(1, 1))
    fig.subplots().plot([0, 1], [1, 0])
    data = save_figure(fig, tmp_path / f"f.{fmt.upper()}", dpi=20).read_bytes()
    assert data.startswith(MAGIC[fmt]), data[:12]
    if fmt == "webp":
        assert data[8:12] == b"WEBP"
    if fmt == "svg":
        assert b"<svg" in data


@pytest.mark.parametrize(
    ("name", "magic"), [("f.pdf", b"%PDF-"), ("f.svg", b"<?xml"), ("f", b"\x89PNG")]
)
def test_simulate_plot_writes_the_format_its_suffix_names(tmp_path, capsys, name, magic):
    plot = tmp_path / name
    argv = ["simulate", str(_scenario(tmp_path)), "--engine", "python", "--plot", str(plot)]
    code, _, err = _run(argv, capsys)
    assert (code, err) == (0, "")
    assert plot.read_bytes().startswith(magic)


@pytest.mark.parametrize("source", ["scenario", "design"])
def test_an_unknown_plot_suffix_is_refused_before_flying(tmp_path, capsys, source):
    if source == "design":
        path = tmp_path / "d.toml"
        path.write_text(DESIGN)
    else:
        path = _scenario(tmp_path)
    code, out, err = _run(["simulate", str(path), "--plot", str(tmp_path / "out.xyz")], capsys)
    assert code == 2
    assert err.startswith("rpfc simulate: error: --plot out.xyz: .xyz is not a figure format")
    assert ".png, .pdf, .svg" in err
    assert out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


def test_the_design_file_plot_follows_its_suffix(tmp_path, capsys):
    (tmp_path / "d.toml").write_text(DESIGN)
    plot = tmp_path / "loop.svg"
    code, _, _ = _run(["simulate", str(tmp_path / "d.toml"), "--plot", str(plot)], capsys)
    assert code == 0
    assert plot.read_bytes().startswith(b"<?xml")


# ------------------------------------------------------------------- outputs naming one file


def test_json_and_csv_naming_one_file_are_refused_before_flying(tmp_path, capsys):
    same = tmp_path / "same.out"
    other = tmp_path / "d" / ".." / "same.out"
    argv = ["simulate", str(_scenario(tmp_path)), "--json", str(same), "--csv", str(other)]
    code, out, err = _run(argv, capsys)
    assert code == 2
    assert err == (
        f"rpfc simulate: error: --json and --csv name the same file {same.resolve()}; give "
        "each output its own path\n"
    )
    assert out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


def test_a_link_to_the_folder_of_another_output_is_the_same_file(tmp_path, capsys):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    argv = ["simulate", str(_scenario(tmp_path)), "--json", str(tmp_path / "real" / "a")]
    code, _, err = _run([*argv, "--plot", str(tmp_path / "link" / "a")], capsys)
    assert code == 2
    assert "--json and --plot name the same file" in err


def test_a_hard_link_of_another_output_is_the_same_file(tmp_path, capsys):
    (tmp_path / "a.csv").write_text("old")
    os.link(tmp_path / "a.csv", tmp_path / "b.csv")
    argv = ["simulate", str(_scenario(tmp_path)), "--csv", str(tmp_path / "a.csv")]
    code, _, err = _run([*argv, "--json", str(tmp_path / "b.csv")], capsys)
    assert code == 2
    assert "--json and --csv name the same file" in err
    assert (tmp_path / "a.csv").read_text() == "old"


def test_a_csv_named_like_the_pages_own_csv_is_refused(tmp_path, capsys):
    argv = ["simulate", str(_scenario(tmp_path)), "--csv", str(tmp_path / "p.csv")]
    code, _, err = _run([*argv, "--html", str(tmp_path / "p.html")], capsys)
    assert code == 2
    assert "--csv and --html (its .csv beside it) name the same file" in err


def test_view_out_and_animation_naming_one_file_are_refused(tmp_path, capsys):
    argv = ["view", str(tmp_path), "--out", str(tmp_path / "v.gif")]
    code, _, err = _run([*argv, "--animation", str(tmp_path / "v.gif")], capsys)
    assert code == 2
    assert "--animation and --out name the same file" in err


def test_distinct_outputs_are_all_written(tmp_path, capsys):
    argv = ["simulate", str(_scenario(tmp_path)), "--engine", "python"]
    argv += ["--json", str(tmp_path / "r.json"), "--csv", str(tmp_path / "r.csv")]
    code, _, err = _run(argv, capsys)
    assert (code, err) == (0, "")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "r.csv",
        "r.json",
        "r.units.json",
        "s.toml",
    ]


@pytest.mark.parametrize("csv", ["r.csv", "r.csv.gz"])
def test_json_named_like_the_csvs_units_sidecar_is_refused(tmp_path, capsys, csv):
    argv = ["simulate", str(_scenario(tmp_path)), "--csv", str(tmp_path / csv)]
    code, _, err = _run([*argv, "--json", str(tmp_path / "r.units.json")], capsys)
    assert code == 2
    assert "--json and --csv (its .units.json beside it) name the same file" in err


# --------------------------------------------------------------- printed commands to paste


def _hint(out: str, prefix: str) -> list[str]:
    line = next(ln for ln in out.splitlines() if ln.startswith(prefix))
    return shlex.split(line.removeprefix(prefix))


@pytest.mark.parametrize("folder", ["sp ace/q'x", "plain", "-dash", "$(touch pwned)"])
def test_export_c_build_hint_quotes_the_folder(tmp_path, capsys, monkeypatch, folder):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "d.toml").write_text(DESIGN)
    code, out, _ = _run(["export-c", "d.toml", f"--out={folder}"], capsys)
    assert code == 0
    shown = f"./{folder}" if folder.startswith("-") else folder
    assert _hint(out, "build: ") == ["make", "-C", shown, "example", "&&", f"{shown}/example"]
    assert _hint(out, "bare metal (Cortex-M4F): ") == ["make", "-C", shown, "firmware"]
    # pasted into a shell (make a function printing its arguments): the same words, and
    # nothing in the folder's name is run
    line = next(ln for ln in out.splitlines() if ln.startswith("bare metal"))
    script = 'make() { printf "%s\\n" "$@"; }; ' + line.removeprefix("bare metal (Cortex-M4F): ")
    shell = subprocess.run(["sh", "-c", script], capture_output=True, text=True, check=True)
    assert shell.stdout.splitlines() == ["-C", shown, "firmware"]
    assert not (tmp_path / "pwned").exists()


def test_crazyflie_export_build_hint_quotes_the_folder(tmp_path, capsys):
    out_dir = tmp_path / "my app's dir"
    argv = ["export-c", "--target", "crazyflie", "--vehicle", "cf21B_500", "--out", str(out_dir)]
    code, out, err = _run(argv, capsys)
    assert (code, err) == (0, "")
    expected = ["make", "-C", str(out_dir), "CRAZYFLIE_BASE=/path/to/crazyflie-firmware"]
    assert _hint(out, "build: ") == expected


@pytest.mark.parametrize(
    "argv",
    [
        ["reproduce"],
        ["campaign", str(ROOT / "campaigns" / "vehicle-monte-carlo.toml")],
        ["compare", "--vehicle", "cf21B_500", "--controllers", "rpfc", "--monte-carlo", "0"],
        ["tune", str(ROOT / "examples" / "tuning" / "dc-motor-pfc.toml")],
    ],
)
def test_an_out_folder_below_a_file_is_refused_before_any_work(tmp_path, capsys, argv):
    """``--out afile/sub``: the folder can never be made; said before the first flight
    (compare --vehicle used to fly every controller, then fail at the write, exit 8)."""
    (tmp_path / "afile").write_text("")
    out = tmp_path / "afile" / "sub"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"cannot make the folder {out}: {tmp_path / 'afile'} is not a folder" in err
    assert (tmp_path / "afile").read_text() == ""
