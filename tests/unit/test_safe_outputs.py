"""Safe outputs: atomic writes replace only regular files and clean up after killed runs;
export names are whole, unreserved C identifiers; C comments and literals cannot be broken
out of; campaign names are folder names; terminal tables never parse markup."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpfc.codegen.escape import c_comment, c_string, check_c_name
from rpfc.errors import DesignError, ScenarioError
from rpfc.io import atomic_write_text, remove_stale_temporaries, write_json

# --- atomic writes refuse what is not a regular file -------------------------------------


def test_fifo_is_refused_and_left_a_fifo(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(ScenarioError, match=r"pipe: it is a FIFO, not a regular file"):
        write_json(fifo, {"a": 1})
    assert fifo.is_fifo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]  # no temporary left


def test_fifo_is_replaced_only_when_asked(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    write_json(fifo, {"a": 1}, replace_special=True)
    assert not fifo.is_fifo()
    assert fifo.read_text() == '{\n  "a": 1\n}\n'


def test_symlink_is_refused_and_its_target_untouched(tmp_path):
    target = tmp_path / "real.json"
    target.write_text("keep")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    with pytest.raises(ScenarioError, match=r"link.json: it is a symbolic link"):
        atomic_write_text(link, "new")
    assert link.is_symlink()
    assert target.read_text() == "keep"


def test_directory_is_refused_even_when_asked(tmp_path):
    d = tmp_path / "out.json"
    d.mkdir()
    for flag in (False, True):
        with pytest.raises(ScenarioError, match=r"out.json: it is a directory"):
            write_json(d, {}, replace_special=flag)
    assert d.is_dir()
    assert list(d.iterdir()) == []


def test_regular_file_is_replaced(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("old")
    atomic_write_text(p, "new")
    assert p.read_text() == "new"


# --- temporaries of killed runs are removed by the next run --------------------------------


_WRITER = """
import sys, time
from rpfc.io import atomic_path
with atomic_path(sys.argv[1]) as tmp:
    tmp.write_bytes(b"x" * 1_000_000)
    print("ready", flush=True)
    time.sleep(60)
"""


@pytest.mark.integration  # a fresh Python process
def test_temporary_of_a_killed_writer_is_removed_by_the_next_write(tmp_path):
    target = tmp_path / "r.csv"
    proc = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(target)], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "ready"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.stdout.close()
    left = [p for p in tmp_path.iterdir() if p.name != "r.csv"]
    assert len(left) == 1
    assert left[0].name.startswith(f".r.csv.rpfc-{proc.pid}-")
    assert left[0].stat().st_size == 1_000_000
    assert not target.exists()  # the kill left no half file under the final name
    atomic_write_text(target, "whole")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv"]
    assert target.read_text() == "whole"


def test_temporary_of_a_live_writer_is_kept(tmp_path):
    mine = tmp_path / f".r.csv.rpfc-{os.getpid()}-abc.tmp"  # this process is alive
    mine.write_text("in progress")
    other = tmp_path / ".other.csv.rpfc-999999999-abc.tmp"  # another target's temporary
    other.write_text("x")
    assert remove_stale_temporaries(tmp_path / "r.csv") == []
    assert mine.exists()
    assert other.exists()


def test_dead_pid_temporary_is_removed(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()  # a pid that has certainly exited (reuse within the test is negligible)
    stale = tmp_path / f".r.csv.rpfc-{proc.pid}-q1w2.tmp"
    stale.write_text("half")
    assert remove_stale_temporaries(tmp_path / "r.csv") == [stale]
    assert not stale.exists()


# --- export names -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "why"),
    [
        ("foo\n", "C identifier"),
        ("1abc", "C identifier"),
        ("a-b", "C identifier"),
        ("", "C identifier"),
        ("é", "C identifier"),
        ("example_main", "another generated file"),
        ("example", "another generated file"),
        ("Makefile", "another generated file"),
        ("main", "C keyword or C library name"),
        ("sqrt", "C keyword or C library name"),
        ("int", "C keyword or C library name"),
        ("_Bool", "C keyword or C library name"),
        ("__x", "reserved to the C implementation"),
        ("_Foo", "reserved to the C implementation"),
        ("_private", "reserved to the C implementation"),  # _private_reset, _PRIVATE_NX
        ("_", "reserved to the C implementation"),
        ("a" * 32, "at most 31 characters"),
    ],
)
def test_bad_export_names_are_refused_naming_the_option(name, why):
    with pytest.raises(DesignError, match=why) as info:
        check_c_name(name)
    assert "--name" in str(info.value)


@pytest.mark.parametrize("name", ["di", "rpfc_flight", "a_", "a" * 31, "Example_main2"])
def test_good_export_names_pass(name):
    assert check_c_name(name) == name


def test_export_c_refuses_trailing_newline_name(tmp_path):
    from rpfc import PFC, DiscreteModel
    from rpfc.codegen import export_c

    m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    with pytest.raises(DesignError, match="--name"):
        export_c(PFC(m, (80, 90, 150), 0.2), tmp_path, name="foo\n")
    assert list(tmp_path.iterdir()) == []


# --- C comments and literals --------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=300))
def test_comment_text_cannot_leave_or_extend_the_comment(text):
    out = c_comment(text, indent=" * ")
    for bad in ("*/", "/*", "??", "\\", "\r", "\0"):
        assert bad not in out
    assert out.isascii()
    # every output line after the first is a comment continuation
    lines = out.split("\n")
    assert all(line.startswith(" * ") for line in lines[1:])
    assert all(c.isprintable() for line in lines for c in line)


def test_string_literal_is_cut_at_a_character_boundary():
    # "é" is 2 bytes: 2047 of them are 4094 bytes, the 2048th would cross the 4095 limit
    assert _decode_c_literal(c_string("é" * 3000)) == ("é" * 2047).encode()
    assert _decode_c_literal(c_string("a" * 5000)) == b"a" * 4095
    assert _decode_c_literal(c_string("a" * 10, limit=4)) == b"aaaa"


def test_comment_keeps_plain_text_and_cuts_very_long_text():
    assert c_comment("PFC, n = 6, dt = 0.01 s (a, b) [1, 2]") == (
        "PFC, n = 6, dt = 0.01 s (a, b) [1, 2]"
    )
    long = c_comment("a" * 10_000)
    assert len(long) == 2003
    assert long.endswith("...")


def _decode_c_literal(lit: str) -> bytes:
    """An independent decoder of the escapes C99 6.4.4.4 gives (octal, \\\\ \\" \\?)."""
    assert lit[0] == lit[-1] == '"'
    body, out, i = lit[1:-1], bytearray(), 0
    while i < len(body):
        c = body[i]
        assert c not in '"\n'
        assert c.isascii()
        if c != "\\":
            out.append(ord(c))
            i += 1
        elif body[i + 1] in "01234567":
            out.append(int(body[i + 1 : i + 4], 8))
            i += 4
        else:
            out.append(ord(body[i + 1]))
            i += 2
    return bytes(out)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200))
def test_string_literal_holds_the_exact_bytes(text):
    lit = c_string(text)
    assert "??" not in lit
    assert "\n" not in lit
    assert _decode_c_literal(lit) == text.encode("utf-8", "surrogatepass")


# --- campaign names -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "name", ["../../x", "/abs/path", "a/b", "..", ".hidden", "", "a\nb", "x" * 101, "a b"]
)
def test_campaign_name_that_is_not_a_folder_name_is_refused(name):
    from rpfc.campaign import load_campaign

    with pytest.raises(ScenarioError, match="campaign name must be a folder name"):
        load_campaign({"name": name, "base": "paper-pfc-condition1"})


def test_campaign_name_from_an_unsafe_file_stem_is_refused(tmp_path):
    from rpfc.campaign import load_campaign

    path = tmp_path / "..toml"  # stem "."
    path.write_text('base = "paper-pfc-condition1"\n')
    with pytest.raises(ScenarioError, match=r"got '\.'; set name"):
        load_campaign(path)


# --- rich markup --------------------------------------------------------------------------


def test_rich_table_prints_brackets_as_text():
    from rich.console import Console

    from rpfc.report.tables import rich_table

    con = Console(record=True, width=200, color_system=None)
    con.print(rich_table([], 5, "[/] [bold]x[/bold] [red"))
    assert "[/] [bold]x[/bold] [red" in con.export_text()


def test_cli_refuses_a_fifo_as_json_before_flying(tmp_path, capsys):
    """The CLI checks an output target before any work, with the atomic writer's rule."""
    import os

    from rpfc.cli import main

    fifo = tmp_path / "out.json"
    os.mkfifo(fifo)
    scenario = tmp_path / "s.toml"
    scenario.write_text("[simulation]\nduration = 0.05\n")
    code = main(["simulate", str(scenario), "--json", str(fifo)])
    out, err = capsys.readouterr()
    assert code == 2
    assert err.count("\n") == 1
    assert "it is a FIFO, not a regular file" in err
    assert "flying" not in out  # refused before the flight (a flight prints "flying ...")
    assert fifo.exists()
    assert not fifo.is_file()  # still the FIFO, not replaced
