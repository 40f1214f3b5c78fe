"""The staging folder of a command's outputs: everything a command writes into an output
folder is written into a hidden ``.rpfc-staging-PID-XXXXXXXX`` folder there and renamed
into place at the end, so a command killed mid-write shows no partial output, and the
staging folder a killed run left is removed by the next command writing there."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from rpfc.errors import ScenarioError
from rpfc.io import (
    atomic_write_text,
    ensure_dir,
    output_path,
    output_transaction,
    remove_stale_staging,
    write_json,
)


def _visible(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if ".rpfc-" not in str(p))


def test_outputs_are_staged_until_the_command_ends(tmp_path):
    out = tmp_path / "out"
    with output_transaction([out]):
        atomic_write_text(out / "a.txt", "a")
        assert ensure_dir(out / "flights") == out / "flights"  # the real place, staged
        own = output_path(out / "flights" / "raw.bin")  # where a writer of its own writes
        own.write_bytes(b"by a writer of its own")
        assert not (out / "a.txt").exists()  # nothing visible before the end
        staged = [p.name for p in out.iterdir()]
        assert len(staged) == 1
        assert staged[0].startswith(f".rpfc-staging-{os.getpid()}-")
    assert _visible(out) == ["a.txt", "flights", "flights/raw.bin"]
    assert (out / "flights" / "raw.bin").read_bytes() == b"by a writer of its own"
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []


def test_a_replaced_file_keeps_its_old_bytes_until_the_end_and_after_a_failure(tmp_path):
    (tmp_path / "r.json").write_text("old")

    def failing() -> None:
        with output_transaction([tmp_path]):
            write_json(tmp_path / "r.json", {"new": 1})
            assert (tmp_path / "r.json").read_text() == "old"
            raise RuntimeError("the command fails")

    with pytest.raises(RuntimeError):
        failing()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]
    assert (tmp_path / "r.json").read_text() == "old"
    with output_transaction([tmp_path]):
        write_json(tmp_path / "r.json", {"new": 1})
    assert (tmp_path / "r.json").read_text() == '{\n  "new": 1\n}\n'


def test_a_link_that_appears_meanwhile_is_refused_at_commit_and_nothing_moves(tmp_path):
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    out = tmp_path / "out"
    out.mkdir()

    def planted() -> None:
        with output_transaction([out]):
            atomic_write_text(out / "a.txt", "a")
            atomic_write_text(out / "b.txt", "b")
            (out / "b.txt").symlink_to(outside)  # planted while the command runs

    with pytest.raises(ScenarioError, match="symbolic link"):
        planted()
    assert sorted(p.name for p in out.iterdir()) == ["b.txt"]  # a.txt not moved either
    assert outside.read_text() == "keep"


def test_durable_state_is_written_in_place_and_kept_after_a_failure(tmp_path):
    def failing() -> None:
        with output_transaction([tmp_path]):
            ensure_dir(tmp_path / "chunks", durable=True)
            write_json(tmp_path / "manifest.json", {"chunks": {}}, durable=True)
            assert (tmp_path / "manifest.json").exists()  # in place at once
            atomic_write_text(tmp_path / "report.html", "<p>")
            raise RuntimeError("the campaign fails")

    with pytest.raises(RuntimeError):
        failing()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chunks", "manifest.json"]


KILLED = textwrap.dedent(
    """
    import os, signal, sys
    from pathlib import Path
    from rpfc.io import atomic_path, atomic_write_text, output_transaction

    out = Path(sys.argv[1])
    with output_transaction([out]):
        atomic_write_text(out / "whole.txt", "written whole")
        with atomic_path(out / "flights" / "half.npz") as tmp:
            tmp.write_bytes(b"half of it")
            print(os.getpid(), flush=True)
            os.kill(os.getpid(), signal.SIGKILL)  # kill -9 in the middle of a write
    """
)


def test_a_run_killed_mid_write_leaves_no_visible_output_and_its_staging_is_removed(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "kept.txt").write_text("before")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    proc = subprocess.run(
        [sys.executable, "-c", KILLED, str(out)], capture_output=True, text=True, env=env
    )
    assert proc.returncode == -9, proc.stderr
    pid = int(proc.stdout.split()[0])
    assert _visible(out) == ["kept.txt"]  # neither the whole file nor the half one
    stale = [p.name for p in out.iterdir() if p.name != "kept.txt"]
    assert len(stale) == 1
    assert stale[0].startswith(f".rpfc-staging-{pid}-")
    with output_transaction([out]):  # the next command writing there removes it
        atomic_write_text(out / "next.txt", "n")
    assert sorted(p.name for p in out.iterdir()) == ["kept.txt", "next.txt"]


def test_the_staging_folder_of_a_running_process_is_left_alone(tmp_path):
    live = tmp_path / f".rpfc-staging-{os.getppid()}-x"  # our parent runs
    dead = tmp_path / ".rpfc-staging-999999999-x"
    other = tmp_path / ".rpfc-staging-notapid"
    for d in (live, dead, other):
        d.mkdir()
    (dead / "half.txt").write_text("half")
    assert remove_stale_staging(tmp_path) == [dead]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, other.name])


def test_a_stale_staging_link_is_not_followed(tmp_path):
    target = tmp_path / "elsewhere"
    target.mkdir()
    (target / "keep.txt").write_text("keep")
    out = tmp_path / "out"
    out.mkdir()
    (out / ".rpfc-staging-999999999-x").symlink_to(target)
    assert remove_stale_staging(out) == []
    assert (target / "keep.txt").read_text() == "keep"


def test_a_command_reads_back_what_it_staged_by_the_real_path(tmp_path):
    from rpfc.io import current_glob, current_path

    (tmp_path / "old.png").write_bytes(b"old")
    with output_transaction([tmp_path]):
        folder = ensure_dir(tmp_path)
        assert folder == tmp_path  # the real place: paths built on it name real outputs
        assert write_json(folder / "new.png", [1]) == tmp_path / "new.png"
        assert current_glob(tmp_path, "*.png") == [tmp_path / "new.png", tmp_path / "old.png"]
        assert current_path(tmp_path / "new.png").read_text() == "[\n  1\n]\n"
        assert current_path(tmp_path / "old.png") == tmp_path / "old.png"


def test_no_output_names_the_staging_folder(tmp_path, capsys):
    from hostile import ROOT, run_cli

    scenario = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()
    (tmp_path / "s.toml").write_text(scenario.replace("duration = 100.0", "duration = 0.05"))
    out = tmp_path / "out"
    argv = ["simulate", str(tmp_path / "s.toml"), "--engine", "python"]
    code, err = run_cli(
        [*argv, "--html", str(out / "f.html"), "--json", str(out / "f.json")], capsys
    )
    assert code == 0, err
    printed = capsys.readouterr().out + err
    files = sorted(p for p in out.rglob("*") if p.is_file())
    assert {"f.html", "f.json", "f.npz"} <= {p.name for p in files}
    for text in [printed, *(p.read_bytes().decode("latin-1") for p in files)]:
        assert "rpfc-staging" not in text
