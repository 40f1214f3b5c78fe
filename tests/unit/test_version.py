"""The version comes from one place: the installed package metadata (pyproject.toml)."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest

import rpfc
from rpfc.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_version_is_the_metadata_version_and_pyproject_version():
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert rpfc.__version__ == version("rpfc") == declared


def test_cli_version_prints_the_metadata_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"rpfc {version('rpfc')}"


@pytest.mark.integration  # a fresh interpreter (~2 s): kept out of the quick unit run
@pytest.mark.parametrize("module", ["rpfc.cli", "rpfc"])
def test_console_script_version_in_a_fresh_process(module):
    out = subprocess.run(
        [sys.executable, "-m", module, "--version"], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == f"rpfc {version('rpfc')}"
