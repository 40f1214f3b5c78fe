"""Every gallery script runs, writes its figures and shows RPFC removing the disturbance."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest

GALLERY = Path(__file__).resolve().parents[2] / "examples" / "gallery"
SCRIPTS = {
    "dc_motor": ["dc_motor-response.png", "dc_motor-bode.png"],
    "two_mass_spring": ["two_mass_spring-response.png", "two_mass_spring-bode.png"],
    "maglev": ["maglev-response.png", "maglev-nyquist.png"],
}


@pytest.mark.integration  # each script flies PFC and RPFC and writes figures
@pytest.mark.parametrize("name", list(SCRIPTS))
def test_gallery_script(name, tmp_path, capsys):
    module = runpy.run_path(str(GALLERY / f"{name}.py"), run_name="gallery")
    results = module["main"](tmp_path)
    for fig in SCRIPTS[name]:
        assert (tmp_path / fig).stat().st_size > 20_000, fig
    assert "RPFC" in capsys.readouterr().out
    err = {k: np.abs(r.group("yc")[-1] - r.group("y")[-1]).max() for k, r in results.items()}
    assert err["PFC"] > 1e-3  # the disturbance (and the mismatch) leave an offset
    assert err["RPFC"] < 0.01 * err["PFC"]
    assert all(r.status == "ok" for r in results.values())


@pytest.mark.parametrize("name", list(SCRIPTS))
def test_gallery_command_is_in_the_docs(name):
    page = (GALLERY.parents[1] / "docs" / "guide" / "own-plant.md").read_text()
    command = f"python examples/gallery/{name}.py --out gallery-out"
    assert command in (GALLERY / f"{name}.py").read_text()
    assert command in page


@pytest.mark.integration  # six designs, their margins three ways (~7 s)
def test_margins_gallery_agrees_with_its_oracle_and_is_the_one_in_the_docs():
    module = runpy.run_path(str(GALLERY / "margins.py"), run_name="gallery")
    rows = module["rows"]()
    assert len(rows) == 7
    for r in rows:
        assert r["verdict"] == "STABLE"
        assert r["rpfc_gm"] == pytest.approx(r["oracle_gm"], abs=1e-6)
        assert r["rpfc_pm"] == pytest.approx(r["oracle_pm"], abs=1e-6)
        assert r["rpfc_dm"] <= r["control_dm"] + 1e-12  # the grid alone finds no worse point
    page = (GALLERY.parents[1] / "docs" / "guide" / "own-plant.md").read_text()
    shown = page.split("<!-- gallery-margins -->\n")[1].split("\n<!-- /gallery-margins -->")[0]
    assert shown == module["table"](rows)
