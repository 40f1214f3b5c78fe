"""Interactive pages, settings, units, campaign honesty, replay geometry, `rpfc view`."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

import rpfc
from rpfc.cli import main
from rpfc.report.html import render_report
from rpfc.report.replay import ROTOR_ARMS, frame_indices, vehicle_segments, write_animation
from rpfc.report.settings import LOOP_KEYS_BY_KIND, applicable_settings, settings_groups
from rpfc.sim.layout import FLIGHT_COLUMNS, flight_column_units
from rpfc.sim.scenario import SimulationSettings

ROOT = Path(__file__).resolve().parents[2]
SHORT = SimulationSettings(duration=1.5)


@pytest.fixture(scope="module")
def flight():
    return rpfc.simulate(rpfc.paper_scenario("rpfc", 3).replace(simulation=SHORT))


@pytest.fixture(scope="module")
def failed():
    r = rpfc.simulate(rpfc.paper_scenario("pfc", 1, "as-printed-command").replace(simulation=SHORT))
    assert not r.ok
    return r


# ----------------------------------------------------------------------------- replay geometry


@pytest.mark.parametrize("eta", [(0.3, -0.2, 1.1), (-0.6, 0.4, -2.5), (0.0, 0.0, 0.0)])
def test_vehicle_arms_are_the_body_arms_turned_by_scipy_rotation(eta):
    phi, theta, psi = eta
    centre = np.array([1.0, -2.0, -3.0])
    arms, discs = vehicle_segments(centre, eta, 0.2)
    # oracle: R = Rz(psi) Ry(theta) Rx(phi), the ZYX (yaw-pitch-roll) convention
    R = Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()
    tips_ned = centre + 0.2 * ROTOR_ARMS @ R.T
    flip = np.array([1.0, 1.0, -1.0])
    assert_allclose(arms[:, 1], tips_ned * flip, atol=1e-12)
    assert_allclose(arms[:, 0], np.broadcast_to(centre * flip, (4, 3)), atol=1e-12)
    # each rotor disc: radius arm/3 about its tip, in the plane normal to the body z axis
    for k in range(4):
        rel = discs[k] * flip - tips_ned[k]
        assert_allclose(np.linalg.norm(rel, axis=1), 0.2 / 3, rtol=1e-12)
        assert_allclose(rel @ R[:, 2], 0.0, atol=1e-12)


def test_frame_indices_are_even_and_keep_both_ends(flight):
    idx = frame_indices(flight, 16)
    assert idx[0] == 0
    assert idx[-1] == flight.t.size - 1
    assert np.all(np.diff(idx) > 0)
    assert idx.size == 16


@pytest.mark.integration
def test_gif_replay_has_one_frame_per_selected_sample(tmp_path, flight):
    from PIL import Image

    path = write_animation(flight, tmp_path / "replay.gif", max_frames=4, dpi=40)
    with Image.open(path) as im:
        assert im.n_frames == 4
    with pytest.raises(ValueError, match=r"\.mp4 or \.gif"):
        write_animation(flight, tmp_path / "replay.avi")


@pytest.mark.integration
def test_mp4_replay_is_an_mp4_of_the_frames(tmp_path, flight):
    pytest.importorskip("imageio_ffmpeg", reason="pip install 'rpfc[video]'")
    import subprocess

    import imageio_ffmpeg

    path = write_animation(flight, tmp_path / "replay.mp4", max_frames=6, dpi=40, fps=6)
    assert path.read_bytes()[4:8] == b"ftyp"  # an ISO base media (MP4) file
    probe = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-i", str(path), "-map", "0:v:0", "-f", "null", "-"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert re.search(r"frame=\s*6\b", probe.stderr), probe.stderr[-400:]


# ----------------------------------------------------------------------------- settings


def test_the_report_shows_the_keys_of_each_kinds_class():
    from rpfc.sim.loops import LOOP_SPECS

    assert set(LOOP_KEYS_BY_KIND) == set(rpfc.sim.scenario.CONTROLLER_KINDS)
    for kind, cls in LOOP_SPECS.items():
        fields = {f for f in cls.__pydantic_fields__ if f != "kind"}
        assert set(LOOP_KEYS_BY_KIND[kind]) == fields, kind
        s = rpfc.paper_scenario("rpfc", 1).replace(controller=rpfc.sim.ControllerSpec(kind=kind))
        shown = applicable_settings(s.to_dict())["controller"]["translational"]
        assert set(shown) == {"kind", *fields} - {"input_limits", "input_bound"}, kind


def test_rpfc_settings_leave_out_baseline_keys_and_name_the_loop_kind():
    s = applicable_settings(rpfc.paper_scenario("rpfc", 3).to_dict())
    for loop in ("translational", "rotational"):
        keys = set(s["controller"][loop])
        assert not keys & {"horizon", "input_bound", "switching_gain", "boundary_layer"}
        assert s["controller"][loop]["kind"] == "rpfc"
    assert s["disturbance"]["kind"] == "periodic"
    assert "angular_frequency" in s["disturbance"]
    constant = applicable_settings(rpfc.paper_scenario("rpfc", 2).to_dict())["disturbance"]
    assert "angular_frequency" not in constant


def test_settings_rows_carry_the_schema_units():
    rows = {
        k: u
        for _, group in settings_groups(rpfc.paper_scenario("pfc", 2).to_dict())
        for k, _, u in group
    }
    assert rows["simulation.dt"] == "s"
    assert rows["vehicle.mass"] == "kg"
    assert rows["disturbance.moment"] == "N m"
    assert rows["controller.rotational.coincidence_points"] == "samples"


def test_captions_are_numbered_once():
    page = render_report(
        title="t",
        tables=[("Table 5: ISE", "<table></table>"), ("ISE per run", "<table></table>")],
    )
    assert "Table 1. Table 5" not in page
    assert "<figcaption>Table 5: ISE</figcaption>" in page
    assert "<figcaption>Table 2. ISE per run</figcaption>" in page


def test_extra_sections_are_appended_in_order():
    page = render_report(title="t", extra_sections=[("Explain", "<p>a</p>"), ("More", "<b>b</b>")])
    assert page.index("<p>a</p>") < page.index("<b>b</b>")
    assert 'href="#explain"' in page


# ----------------------------------------------------------------------------- data units


def test_csv_header_and_units_sidecar_agree(tmp_path, flight):
    path = flight.to_csv(tmp_path / "f.csv")
    with path.open() as fh:
        header = next(csv.reader(fh))
    sidecar = json.loads((tmp_path / "f.units.json").read_text())
    assert [f["name"] for f in sidecar["fields"]] == header
    units = {f["name"]: f["unit"] for f in sidecar["fields"]}
    expected = {
        "t": "s",
        "phi": "rad",
        "omega3": "rad/s",
        "f_u_z": "N",
        "M_c_x": "N m",
        "translational_sigma_2": "m",
        "rotational_u1_3": "N m",
    }
    assert {k: units[k] for k in expected} == expected
    assert all(f["unit"] and f["description"] for f in sidecar["fields"])


def test_flight_columns_match_the_result_columns(flight):
    names = [n for n, _, _ in FLIGHT_COLUMNS]
    assert list(flight.columns())[: len(names)] == names
    with pytest.raises(KeyError, match="nope"):
        flight_column_units("nope")


def test_docs_state_the_unit_of_every_column():
    from rpfc.report.datafiles import flight_columns_markdown

    text = (ROOT / "docs" / "data-columns.md").read_text()
    assert flight_columns_markdown() in text, "regenerate the table in docs/data-columns.md"


# ----------------------------------------------------------------------------- times alike


def test_failed_flight_time_is_printed_alike(tmp_path, capsys):
    from rpfc.report.plots import plot_flight

    scen = tmp_path / "bad.toml"
    scen.write_text('name = "bad"\n[simulation]\nduration = 1.5\n[command]\nkind = "as-printed"\n')
    failed = rpfc.simulate(rpfc.load_scenario(scen))
    assert not failed.ok
    code = main(["simulate", str(scen), "--html", str(tmp_path / "bad.html")])
    err = capsys.readouterr().err
    when = re.search(r"\(t = (\d+\.\d\d s)\)", err).group(1)
    assert code == failed.status.exit_code
    assert when == f"{failed.status_time:.2f} s"
    assert f"t = {when}" in plot_flight(failed).get_suptitle()
    assert f"t = {when}" in (tmp_path / "bad.html").read_text()


# ----------------------------------------------------------------------------- campaign


def _rows():
    rows = []
    for kind in ("pfc", "rpfc"):
        for cond in (1, 2, 3):
            for scale in (0.0, 1.0):
                for draw in range(4):
                    fail = kind == "rpfc" and cond > 1 and scale > 0 and draw < 3
                    value = None if fail else 10.0 * cond + scale + draw
                    rows.append(
                        {
                            "controller.kind": kind,
                            "condition": cond,
                            "disturbance.scale": scale,
                            "controller": kind,
                            "status": "tilt_exceeded" if fail else "ok",
                            **dict.fromkeys(rpfc.campaign.summary.METRICS_SUMMARIZED, value),
                        }
                    )
    return rows


def _spec():
    from rpfc.campaign import load_campaign

    return load_campaign(
        {
            "name": "t",
            "base": "paper-pfc-condition1",
            "grid": {
                "controller.kind": ["pfc", "rpfc"],
                "condition": [1, 2, 3],
                "disturbance.scale": [0.0, 1.0],
            },
        }
    )


def test_summary_per_grid_point_counts_failures():
    from rpfc.campaign.summary import summarize, summary_markdown

    s = summarize(_rows(), _spec())
    assert s["grid_parameters"] == ["condition", "disturbance.scale"]
    assert len(s["grid_points"]) == 6
    point = next(
        p for p in s["grid_points"] if p["parameters"] == {"condition": 3, "disturbance.scale": 1.0}
    )
    e = point["controllers"]["rpfc"]
    assert (e["runs"], e["ok"], e["statuses"]) == (4, 1, {"ok": 1, "tilt_exceeded": 3})
    assert e["metrics"]["ise_x"]["median"] == 10.0 * 3 + 1.0 + 3  # the one that flew
    assert s["controllers"]["rpfc"]["runs"] == 24  # pooled too
    md = summary_markdown(s)
    assert "| 3 | 1 | RPFC | 4 | 1 | 75 % | tilt_exceeded 3 |" in md


def test_metric_figure_draws_failures_share_and_categorical_axis():
    from rpfc.campaign.plots import plot_metric_vs_parameter

    fig = plot_metric_vs_parameter(
        _rows(), "condition", metrics=("ise_x",), split=["disturbance.scale"]
    )
    ax, share = fig.axes[0], fig.axes[1]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["1", "2", "3"]
    # RPFC at scale 1: 0 %, 75 %, 75 % failed at conditions 1, 2, 3
    rpfc_scale1 = [ln for ln in share.lines if ln.get_label() == "RPFC, disturbance.scale = 1.0"]
    assert [round(float(v)) for v in rpfc_scale1[0].get_ydata()] == [0, 75, 75]
    # failed runs are drawn (marker lines at the top of the metric panel)
    markers = [ln for ln in ax.lines if ln.get_marker() == "^"]
    assert sum(len(ln.get_xdata()) for ln in markers) == 6
    assert fig.legends
    assert any("tilt_exceeded" in t.get_text() for t in fig.legends[0].texts)


# ----------------------------------------------------------------------------- view, version


def test_view_rewrites_the_page_of_a_saved_flight(tmp_path, capsys, flight):
    npz = flight.save(tmp_path / "f.npz")
    assert main(["view", str(npz)]) == 0
    page = (tmp_path / "f.html").read_text()
    assert 'id="replay-1"' in page
    assert 'id="series-1"' in page
    assert "spectral radius" in page
    assert main(["view", str(tmp_path / "nothing-here")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_version_is_the_package_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"rpfc {rpfc.__version__}"


def test_compile_note_names_the_cache_and_goes_quiet(tmp_path, monkeypatch):
    import numba.core.config as numba_config

    from rpfc._cli_view import compile_note

    module = tmp_path / "src" / "kernel.py"
    monkeypatch.setattr(numba_config, "CACHE_DIR", str(tmp_path / "cache"), raising=False)
    note = compile_note(str(module))
    assert note is not None
    assert str(tmp_path / "cache") in note
    assert "first run" in note
    (tmp_path / "cache" / "x").mkdir(parents=True)
    (tmp_path / "cache" / "x" / "kernel._fly-1.py311.nbi").write_bytes(b"")
    assert compile_note(str(module)) is None
    # a command that needs other kernels of the module still says so
    assert compile_note(str(module), "campaign kernels", "_runs_py__*vector-*") is not None
    (tmp_path / "cache" / "x" / "kernel._runs_py__free_axes_vector-143.py311.nbi").write_bytes(b"")
    assert compile_note(str(module), "campaign kernels", "_runs_py__*vector-*") is None


def test_the_campaign_command_is_quiet_once_its_kernels_are_cached():
    import io

    from rich.console import Console

    import rpfc
    from rpfc._cli_view import note_campaign_compiling
    from rpfc.campaign import fly_batch

    s = rpfc.paper_scenario("rpfc", 2)
    fly_batch([s, s], threads=1, maths="vector")  # compiles and caches the campaign kernel
    out = io.StringIO()
    assert note_campaign_compiling(Console(file=out)) is False
    assert out.getvalue() == ""


def test_bad_animation_names_and_design_files_are_refused_before_flying(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text('name = "s"\n[simulation]\nduration = 0.5\n')
    assert main(["simulate", str(scen), "--animation", str(tmp_path / "a.avi")]) == 2
    err = capsys.readouterr()
    assert "--animation must end in .mp4 or .gif, got 'a.avi'" in err.err
    assert "flying" not in err.out
    design = ROOT / "examples" / "double_integrator.toml"
    assert main(["simulate", str(design), "--html", str(tmp_path / "d.html")]) == 2
    assert "quadrotor flight" in capsys.readouterr().err
    assert not (tmp_path / "d.html").exists()


def test_many_drawn_values_get_binned_medians():
    from rpfc.campaign.plots import plot_metric_vs_parameter

    values = np.linspace(0.8, 1.2, 40)
    rows = [
        {
            "controller": "pfc",
            "status": "ok" if v < 1.16 else "tilt_exceeded",
            "m": float(v),
            "ise_x": float(v),
        }
        for v in values
    ]
    fig = plot_metric_vs_parameter(rows, "m", metrics=("ise_x",))
    median = fig.axes[0].lines[0]
    share = fig.axes[1].lines[0]
    assert len(median.get_xdata()) == 10
    assert_allclose(median.get_xdata(), 0.8 + 0.04 * (np.arange(10) + 0.5))
    # 4 draws per bin; the last bin (1.16..1.2) holds the 4 failures
    assert [round(float(v)) for v in share.get_ydata()] == [0] * 9 + [100]
