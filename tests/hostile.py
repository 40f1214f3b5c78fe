"""Shared helpers of the hostile-input tests (tests/unit/test_hostile_*.py): the shipped
inputs they start from, running ``rpfc`` in-process, and the one-line contract."""

from __future__ import annotations

from pathlib import Path

import pytest

from rpfc.cli import main

ROOT = Path(__file__).resolve().parents[1]
DESIGN = (ROOT / "examples" / "double_integrator.toml").read_text()
SHORT = "[simulation]\nduration = 1.0\n"
CAMPAIGN = 'base = "paper-pfc-condition1"\n'


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    """``rpfc ARGV`` in-process: (exit code, stderr)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # a usage error: argparse exits 2
        code = int(exc.code or 0)
    return code, capsys.readouterr().err


def assert_one_line(err: str, key: str) -> None:
    """stderr is exactly one line, holds ``key`` and no traceback."""
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    assert key in lines[0], lines[0]
