"""A campaign's output folder is refused before any work (check_out_folder), as
run_campaign would refuse it: the command prints nothing of the campaign first."""

from __future__ import annotations

import pytest

from rpfc.campaign import load_campaign
from rpfc.campaign.runner import _manifest, check_out_folder
from rpfc.errors import ScenarioError, SimulationError
from rpfc.io import write_json


def _spec(seed: int = 1):
    return load_campaign({"name": "c", "base": "paper-rpfc-condition2", "grid": {}, "seed": seed})


def _started(out, spec) -> None:
    """A folder where ``spec`` was started (its manifest, no chunk yet)."""
    (out / "chunks").mkdir(parents=True)
    write_json(out / "manifest.json", {**_manifest(spec, 250, "vector"), "chunks": {}})


def test_a_started_campaign_needs_resume_and_the_same_campaign(tmp_path):
    spec = _spec()
    check_out_folder(spec, tmp_path / "new")  # absent: fine, and nothing is made
    assert not (tmp_path / "new").exists()
    _started(tmp_path / "out", spec)
    with pytest.raises(SimulationError, match="pass --resume"):
        check_out_folder(spec, tmp_path / "out")
    check_out_folder(spec, tmp_path / "out", resume=True)
    with pytest.raises(SimulationError, match=r"the campaign changed .*\(digest"):
        check_out_folder(_spec(seed=2), tmp_path / "out", resume=True)
    with pytest.raises(SimulationError, match=r"\(chunk_size 250 -> 10\)"):
        check_out_folder(spec, tmp_path / "out", resume=True, chunk_size=10)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ScenarioError, match="exists and is not a folder"):
        check_out_folder(spec, tmp_path / "file")


def test_the_command_refuses_a_changed_campaign_before_printing_it(tmp_path, capsys):
    from rpfc.cli import main

    _started(tmp_path / "out", _spec(seed=2))
    camp = tmp_path / "c.toml"
    camp.write_text('name = "c"\nbase = "paper-rpfc-condition2"\nseed = 1\n')
    code = main(["campaign", str(camp), "--out", str(tmp_path / "out"), "--resume"])
    out, err = capsys.readouterr()
    assert code == 2
    assert "cannot resume: the campaign changed" in err
    assert "flights" not in out
    assert "compiling" not in out
