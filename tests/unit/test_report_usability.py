"""What a newcomer sees: replay titles and slider, the campaign table, compare and
reproduce labels, help texts, errors before banners, compressed CSV files."""

from __future__ import annotations

import gzip
import json
import re
from pathlib import Path

import numpy as np
import pytest

import rpfc
from rpfc.cli import main
from rpfc.report.campaign_page import grid_point_table_html
from rpfc.report.html import STYLESHEET
from rpfc.report.replay import round_frame_indices
from rpfc.report.replay_view import replay_html
from rpfc.report.reproduce import run_label
from rpfc.sim.scenario import SimulationSettings

ROOT = Path(__file__).resolve().parents[2]
KINDS = ("pfc", "rpfc", "mpc", "pid", "ismc", "ismc-bl")


@pytest.fixture(scope="module")
def flight():
    s = rpfc.paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=3.0))
    return rpfc.simulate(s)


def _short_scenario(tmp_path: Path, duration: float = 0.3, **edits: str) -> Path:
    text = (ROOT / "scenarios" / "paper-rpfc-condition2.toml").read_text(encoding="utf-8")
    text = re.sub(r"duration = [0-9.]+", f"duration = {duration}", text)
    for old, new in edits.items():
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "short.toml"
    path.write_text(text, encoding="utf-8")
    return path


# ----------------------------------------------------------------------------- replay


def test_replay_frames_sit_on_a_round_step_and_end_at_the_last_sample(flight):
    # 3 s at dt = 0.01 s, at most 20 frames: 3/19 = 0.158 s -> the round step 0.2 s
    t = flight.t[round_frame_indices(flight, 20)]
    np.testing.assert_allclose(t, np.arange(16) * 0.2, atol=1e-9)
    frag = replay_html({"rpfc": flight}, max_frames=20)
    labels = re.findall(r'"label":"([0-9.]+)"', frag)
    assert labels == [f"{0.2 * k:.1f}" for k in range(16)]  # 0.0, 0.2, ..., 3.0


def test_replay_of_a_stopped_flight_ends_at_its_last_sample():
    s = rpfc.paper_scenario("pfc", 1, "as-printed-command").replace(
        simulation=SimulationSettings(duration=1.5)
    )
    r = rpfc.simulate(s)
    assert not r.ok
    idx = round_frame_indices(r, 5)
    assert idx[-1] == r.t.size - 1
    assert np.all(np.diff(idx[:-1]) == idx[1] - idx[0])


def test_replay_title_of_six_controllers_has_two_a_line(flight):
    frag = replay_html(dict.fromkeys(KINDS, flight), max_frames=3)
    found = re.findall(r'"title":\{"text":"(t = [^"]+)"', frag)
    assert found, "no frame titles"
    for title in (json.loads(f'"{t}"') for t in found):  # the page's JSON escapes
        first, *rows = title.split("<br>")
        assert re.fullmatch(r"t = [0-9.]+ s", first)
        assert len(rows) == 3
        assert all(row.count("Φ") == 2 for row in rows)


# ----------------------------------------------------------------------------- campaign


def test_campaign_table_wraps_dotted_headers_and_may_use_the_page_width():
    summary = {
        "grid_parameters": ["controller.translational.anti_windup", "disturbance.scale"],
        "runs": 4,
        "grid_points": [
            {
                "parameters": {
                    "controller.translational.anti_windup": "applied",
                    "disturbance.scale": 0.5,
                },
                "controllers": {
                    "rpfc": {
                        "runs": 4,
                        "ok": 3,
                        "metrics": {},
                        "statuses": {"ok": 3, "tilt_exceeded": 1},
                    }
                },
            }
        ],
    }
    tab = grid_point_table_html(summary)
    heads = re.findall(r"<th(?: [^>]*)?>(.*?)</th>", tab)
    assert heads[0] == "controller.<br>translational.<br>anti_windup"
    assert heads[2:7] == ["controller", "runs", "ok", "failed", "statuses"]
    assert "25 %" in tab  # 1 of 4 failed
    assert ".wide {" in STYLESHEET


# ----------------------------------------------------------------------------- CLI


def test_compare_refuses_an_unknown_kind_before_its_banner(tmp_path, capsys):
    assert main(["compare", str(_short_scenario(tmp_path)), "--controllers", "pfc,lqr"]) == 2
    out, err = capsys.readouterr()
    assert "comparing" not in out
    assert "unknown controller(s) lqr" in err


def test_simulate_refuses_bad_coincidence_points_before_its_banner(tmp_path, capsys):
    path = _short_scenario(
        tmp_path, **{"coincidence_points = [80, 90, 150]": "coincidence_points = [90, 80, 150]"}
    )
    assert main(["simulate", str(path)]) == 2
    out, err = capsys.readouterr()
    assert "flying" not in out
    assert "coincidence_points must be strictly increasing" in err


def test_compare_terminal_table_has_the_documented_labels(tmp_path, capsys):
    assert main(["compare", str(_short_scenario(tmp_path)), "--controllers", "pfc,rpfc"]) == 0
    out = capsys.readouterr().out
    docs = (ROOT / "docs" / "guide" / "compare.md").read_text(encoding="utf-8")
    for label in ("TV rotor, rad/s^2", "TV force, N/s"):
        assert label in out
        assert f"| {label} |" in docs


def test_help_texts_show_the_default_kinds_and_describe_view(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    assert "default: pfc,rpfc,mpc,pid,ismc" in " ".join(capsys.readouterr().out.split())
    with pytest.raises(SystemExit):
        main(["view", "--help"])
    assert "interactive HTML page of saved results" in " ".join(capsys.readouterr().out.split())


def test_reproduce_labels_a_variant_run_with_its_time_constant(flight):
    assert run_label("rpfc", 2, flight) == "RPFC condition 2"


# ----------------------------------------------------------------------------- files


def test_csv_gz_holds_the_same_text_and_the_sidecar_rule(flight, tmp_path):
    plain = flight.to_csv(tmp_path / "f.csv")
    packed = flight.to_csv(tmp_path / "g.csv.gz")
    flight.to_csv(tmp_path / "h")
    assert gzip.decompress(packed.read_bytes()) == plain.read_bytes()
    for name in ("f", "g", "h"):
        sidecar = json.loads((tmp_path / f"{name}.units.json").read_text(encoding="utf-8"))
        assert sidecar["fields"][0]["name"] == "t"
    assert packed.stat().st_size < plain.stat().st_size / 2
    # the same flight, the same bytes; the gzip header names the CSV, not a temporary file
    (tmp_path / "sub").mkdir()
    again = flight.to_csv(tmp_path / "sub" / "g.csv.gz")
    assert again.read_bytes() == packed.read_bytes()
    assert packed.read_bytes()[10:16] == b"g.csv\x00"


@pytest.mark.integration  # two end-to-end commands: compare --out, then view
def test_compare_out_saves_each_flight_compressed_and_view_links_them(tmp_path, capsys):
    out = tmp_path / "cmp"
    scen = _short_scenario(tmp_path)
    assert main(["compare", str(scen), "--controllers", "pfc,rpfc", "--out", str(out)]) == 0
    for kind in ("pfc", "rpfc"):
        packed = out / "flights" / f"{kind}.csv.gz"
        header = gzip.decompress(packed.read_bytes()).decode().splitlines()[0]
        assert header.split(",")[0] == "t"
        units = json.loads((out / "flights" / f"{kind}.units.json").read_text(encoding="utf-8"))
        assert units["fields"][0]["name"] == "t"
        assert (out / "flights" / f"{kind}.npz").is_file()
        assert not (out / "flights" / f"{kind}.csv").exists()
    page = (out / "compare.html").read_text(encoding="utf-8")
    assert 'href="flights/rpfc.csv.gz"' in page
    (out / "compare.html").unlink()
    assert main(["view", str(out)]) == 0  # rewritten from the saved flights
    page = (out / "compare.html").read_text(encoding="utf-8")
    for name in ("rpfc.csv.gz", "rpfc.units.json", "rpfc.npz"):
        assert f'href="flights/{name}"' in page
