"""The output writer of every command: a link, FIFO or device named like an output (or
on the way to one) inside an output folder is refused with exit 2 naming the path, never
followed or replaced; a command that fails takes back every file and folder it wrote
(a campaign keeps only its resumable state: the manifest, chunks and lock)."""

from __future__ import annotations

import errno
import os
import shutil
import tomllib
from pathlib import Path

import pytest

from hostile import DESIGN, ROOT, assert_one_line, run_cli
from rpfc.io import atomic_path, atomic_write_text, output_transaction, write_json

SCENARIO = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()
SHORT_SCENARIO = SCENARIO.replace("duration = 100.0", "duration = 0.5")


def _outside(tmp_path: Path, name: str, folder: bool = False) -> Path:
    """A file (or empty folder) outside the output folder that a link points at."""
    target = tmp_path / "outside" / name
    target.parent.mkdir(parents=True, exist_ok=True)
    if folder:
        target.mkdir()
    else:
        target.write_text("keep")
    return target


def _tune_file(tmp_path: Path) -> Path:
    import tomli_w

    tuning = ROOT / "examples" / "tuning"
    shutil.copy(tuning / "dc-motor.toml", tmp_path / "dc-motor.toml")
    data = tomllib.loads((tuning / "dc-motor-pfc.toml").read_text())
    data["trials"] = 2
    path = tmp_path / "t.toml"
    path.write_text(tomli_w.dumps(data))
    return path


@pytest.mark.parametrize(
    "name", ["pareto.csv", "pareto.md", "tuned.toml", "pareto.png", "study.sqlite3"]
)
def test_tune_refuses_a_link_named_like_an_output(tmp_path, capsys, name):
    pytest.importorskip("optuna")
    out = tmp_path / "out"
    out.mkdir()
    target = _outside(tmp_path, name)
    (out / name).symlink_to(target)
    code, err = run_cli(["tune", str(_tune_file(tmp_path)), "--out", str(out)], capsys)
    assert code == 2
    assert_one_line(err, f"{out / name}: it is a symbolic link")
    assert target.read_text() == "keep"
    assert sorted(p.name for p in out.iterdir()) == [name]  # refused before the study


def test_tune_does_not_write_through_a_link_to_dev_full(tmp_path, capsys):
    pytest.importorskip("optuna")
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").symlink_to("/dev/full")
    code, err = run_cli(["tune", str(_tune_file(tmp_path)), "--out", str(out)], capsys)
    assert code == 2
    assert_one_line(err, "summary.json: it is a symbolic link")
    assert (out / "summary.json").is_symlink()


def test_campaign_refuses_a_link_named_chunks(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    target = _outside(tmp_path, "chunks", folder=True)
    (out / "chunks").symlink_to(target)
    campaign = tmp_path / "c.toml"
    campaign.write_text('base = "paper-pfc-condition1"\n')
    code, err = run_cli(["campaign", str(campaign), "--out", str(out)], capsys)
    assert code == 2
    assert_one_line(err, f"{out / 'chunks'} is a symbolic link, not a folder")
    assert list(target.iterdir()) == []
    assert not (out / "manifest.json").exists()


def test_export_refuses_a_link_named_baremetal_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    target = _outside(tmp_path, "bm", folder=True)
    (out / "baremetal").symlink_to(target)
    design = tmp_path / "d.toml"
    design.write_text(DESIGN)
    code, err = run_cli(["export-c", str(design), "--out", str(out)], capsys)
    assert code == 2
    assert_one_line(err, f"{out / 'baremetal'} is a symbolic link, not a folder")
    assert list(target.iterdir()) == []
    assert sorted(p.name for p in out.iterdir()) == ["baremetal"]  # the .h/.c taken back


def test_compare_refuses_a_link_named_flights_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    target = _outside(tmp_path, "fl", folder=True)
    (out / "flights").symlink_to(target)
    scenario = tmp_path / "s.toml"
    scenario.write_text(SHORT_SCENARIO)
    argv = ["compare", str(scenario), "--controllers", "pfc", "--out", str(out)]
    code, err = run_cli(argv, capsys)
    assert code == 2
    assert_one_line(err, f"{out / 'flights'} is a symbolic link, not a folder")
    assert list(target.iterdir()) == []
    assert sorted(p.name for p in out.iterdir()) == ["flights"]


def test_a_fifo_named_like_the_video_is_refused_and_kept(tmp_path, capsys):
    fifo = tmp_path / "a.gif"
    os.mkfifo(fifo)
    scenario = tmp_path / "s.toml"
    scenario.write_text(SHORT_SCENARIO)
    code, err = run_cli(["simulate", str(scenario), "--animation", str(fifo)], capsys)
    assert code == 2
    assert_one_line(err, f"{fifo}: it is a FIFO")
    assert fifo.exists()
    assert not fifo.is_file()


def test_a_failing_command_takes_back_its_files(tmp_path, capsys, monkeypatch):
    """simulate --json --csv --plot whose figure fails: the JSON and CSV it wrote are
    removed, an older CSV there is restored byte for byte, no folder is left."""
    import rpfc.report.plots as plots

    def full_disk(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "new" / "f.png"))

    monkeypatch.setattr(plots, "save_figure", full_disk)
    (tmp_path / "old.csv").write_text("the old table")
    scenario = tmp_path / "s.toml"
    scenario.write_text(SHORT_SCENARIO)
    argv = [
        "simulate",
        str(scenario),
        "--engine",
        "python",
        "--json",
        str(tmp_path / "new" / "r.json"),
    ]
    argv += ["--csv", str(tmp_path / "old.csv"), "--plot", str(tmp_path / "new" / "f.png")]
    code, err = run_cli(argv, capsys)
    assert code == 8
    assert_one_line(err, "No space left on device: " + str(tmp_path / "new" / "f.png"))
    assert not (tmp_path / "new").exists()
    assert (tmp_path / "old.csv").read_text() == "the old table"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.csv", "s.toml"]


def test_transaction_keeps_durable_files_and_removes_the_rest(tmp_path):
    def command() -> None:
        with output_transaction([tmp_path]):
            write_json(tmp_path / "state" / "manifest.json", {"chunks": {}}, durable=True)
            atomic_write_text(tmp_path / "results.csv", "x")
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        command()
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["manifest.json", "state"]


def test_transaction_commits_on_success_without_backups(tmp_path):
    (tmp_path / "a.txt").write_text("old")
    with output_transaction([tmp_path]):
        atomic_write_text(tmp_path / "a.txt", "new")
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]  # no backup left
    assert (tmp_path / "a.txt").read_text() == "new"


def test_a_link_deeper_inside_the_output_folder_is_not_followed(tmp_path):
    outside = _outside(tmp_path, "elsewhere", folder=True)
    out = tmp_path / "out"
    (out / "a").mkdir(parents=True)
    (out / "a" / "b").symlink_to(outside)
    with (
        pytest.raises(Exception, match="is a symbolic link, not a folder"),
        output_transaction([out]),
    ):
        atomic_write_text(out / "a" / "b" / "c.txt", "x")
    assert list(outside.iterdir()) == []


def test_a_linked_output_folder_itself_is_the_users_choice(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real)
    with output_transaction([tmp_path / "link"]):
        atomic_write_text(tmp_path / "link" / "sub" / "a.txt", "x")
    assert (real / "sub" / "a.txt").read_text() == "x"


def test_longest_valid_file_name_is_written(tmp_path):
    name = "n" * 251 + ".txt"  # 255 bytes: the longest name a Linux file system takes
    assert atomic_write_text(tmp_path / name, "x").read_text() == "x"
    assert [p.name for p in tmp_path.iterdir()] == [name]


def test_a_write_error_names_the_path(tmp_path):
    target = tmp_path / "r.bin"
    with pytest.raises(OSError, match=r"r\.bin") as info, atomic_path(target):
        raise OSError(errno.ENOSPC, "No space left on device")
    assert info.value.filename == str(target)
    assert list(tmp_path.iterdir()) == []
