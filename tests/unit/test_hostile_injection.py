"""Injection through user-supplied strings: terminal control sequences in a file name, a
key or a scenario name never reach the terminal raw (they are shown escaped); HTML in a
campaign's results never reaches report.html as markup; a name that looks like TeX is a
figure title, not mathtext."""

from __future__ import annotations

import json
import shutil
import tomllib
from pathlib import Path

import pytest

from hostile import ROOT, assert_one_line, run_cli
from rpfc._cli_boundary import clean

SCENARIO = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()
SHORT = SCENARIO.replace("duration = 100.0", "duration = 0.05")
PWN = "\x1b]0;PWN\x07\x1b[2J\x9b31m\u202e"


def _named(name: str) -> str:
    return SHORT.replace('name = "paper-pfc-condition1"', f"name = {json.dumps(name)}")


def _no_raw_controls(text: str) -> None:
    for seq in ("\x1b", "\x07", "\x9b", "\u202e"):
        assert seq not in text, repr(text)


@pytest.mark.parametrize(
    "text",
    ["plain", "a\x1b[2Jb", "\x00\x08\x7f", "tab\tand\nnewline", "\u202egnp.exe", "\x85"],
)
def test_clean_leaves_no_control_character(text):
    out = clean(text)
    assert all(c in "\t\n" or (c.isprintable() and c != "\u202e") for c in out), repr(out)
    if text.isprintable():
        assert out == text


def test_a_scenario_name_does_not_drive_the_terminal(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(_named(f"x{PWN}y"))
    from rpfc.cli import main

    assert main(["simulate", str(path), "--engine", "python"]) == 0
    out, err = capsys.readouterr()
    _no_raw_controls(out + err)
    assert "x\\x1b]0;PWN\\x07\\x1b[2J" in out


def test_a_file_name_does_not_drive_the_terminal(tmp_path, capsys):
    code, err = run_cli(["simulate", str(tmp_path / f"missing{PWN}.toml")], capsys)
    assert code == 2
    _no_raw_controls(err)
    assert_one_line(err, "missing\\x1b]0;PWN")


def test_a_key_does_not_drive_the_terminal(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(f"{json.dumps('k' + PWN)} = 1\n" + SHORT)
    code, err = run_cli(["simulate", str(path)], capsys)
    assert code == 2
    _no_raw_controls(err)
    assert_one_line(err, "unknown key")


def _campaign(folder: Path, status: str, controller: str, title: str) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from rpfc.campaign.summary import METRICS_SUMMARIZED, summarize

    folder.mkdir()
    cells = [("pfc", "ok", 1.0), (controller, status, 1.1), ("pfc", "ok", 1.2)]
    rows = [
        {
            "run": i,
            "seed": i,
            "controller": c,
            "status": s,
            "mismatch.mass": m,
            **dict.fromkeys(METRICS_SUMMARIZED, 0.5),
        }
        for i, (c, s, m) in enumerate(cells)
    ]
    pq.write_table(pa.Table.from_pylist(rows), folder / "results.parquet")
    summary = summarize(rows)
    summary["campaign"] = title
    (folder / "summary.json").write_text(json.dumps(summary))


def test_html_in_a_campaigns_results_is_text_in_its_page(tmp_path, capsys):
    payload = "</script><script>alert(1)</script>"
    _campaign(tmp_path / "clean", "position_diverged", "rpfc", "c")
    _campaign(tmp_path / "hostile", payload, "<img src=x onerror=alert(2)>", "<b>c</b>")
    pages = {}
    for name in ("clean", "hostile"):
        code, err = run_cli(["view", str(tmp_path / name)], capsys)
        assert code == 0, err
        pages[name] = (tmp_path / name / "report.html").read_text()
    page = pages["hostile"]
    assert "<script>alert" not in page
    assert "<img src=x" not in page
    assert "<b>c</b>" not in page
    assert page.count("<script") == pages["clean"].count("<script")  # no tag added
    assert "&lt;/script&gt;&lt;script&gt;alert(1)" in page  # shown, as text


@pytest.mark.parametrize("name", [r"a $\frac{ b", r"$x^$"])
def test_a_tex_looking_name_is_a_plain_title(tmp_path, capsys, name):
    path = tmp_path / "s.toml"
    path.write_text(_named(name))
    argv = ["simulate", str(path), "--engine", "python", "--plot", str(tmp_path / "f.png")]
    code, err = run_cli(argv, capsys)
    assert code == 0, err
    assert (tmp_path / "f.png").stat().st_size > 1000


@pytest.mark.integration  # two flights and a comparison figure (~1.5 s)
def test_a_tex_looking_name_is_a_plain_comparison_title(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(_named(r"a $\frac{ b"))
    argv = ["compare", str(path), "--controllers", "pfc", "--out", str(tmp_path / "c")]
    code, err = run_cli(argv, capsys)
    assert code == 0, err
    assert (tmp_path / "c" / "compare.png").exists()


@pytest.mark.integration
def test_a_tex_looking_tune_name_is_a_plain_title(tmp_path, capsys):
    pytest.importorskip("optuna")
    import tomli_w

    tuning = ROOT / "examples" / "tuning"
    shutil.copy(tuning / "dc-motor.toml", tmp_path / "dc-motor.toml")
    data = tomllib.loads((tuning / "dc-motor-pfc.toml").read_text())
    data.update(trials=4, name=r"a $\frac{ b")
    (tmp_path / "t.toml").write_text(tomli_w.dumps(data))
    code, err = run_cli(["tune", str(tmp_path / "t.toml"), "--out", str(tmp_path / "o")], capsys)
    assert code == 0, err
    assert (tmp_path / "o" / "pareto.png").exists()
