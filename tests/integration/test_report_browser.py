"""The interactive pages in a real browser: headless Chromium (the Debian ``chromium``
package) driven by Playwright, with the network cut off.

Checked on every page: it loads from the file alone (no request leaves the machine), the
console shows no error, no script throws. On a flight page: the 3-D view renders (a
WebGL canvas with a drawn picture), moving the time slider moves the vehicle and the
time-series cursor, the play button advances time. Screenshots are saved with the test
output (``RPFC_TEST_OUTPUT`` or the test's temporary folder).

Without Chromium or Playwright the tests skip, naming what to install; with ``CI=true``
they fail instead.
"""

from __future__ import annotations

import io
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

import rpfc
from rpfc.sim.scenario import SimulationSettings

pytestmark = pytest.mark.integration

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]


def _missing(what: str) -> None:
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true but {what}")
    pytest.skip(what)


def _chromium() -> str:
    for name in ("/usr/bin/chromium", shutil.which("chromium") or ""):
        if name and Path(name).exists():
            return name
    _missing("needs headless Chromium: install the Debian package `chromium`")
    raise AssertionError  # unreachable


@pytest.fixture(scope="module")
def browser():
    exe = _chromium()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("needs Playwright: pip install 'rpfc[test]' (it drives the system Chromium)")
    with sync_playwright() as p:
        # Playwright gives every launch a fresh profile (--user-data-dir) of its own
        b = p.chromium.launch(executable_path=exe, args=CHROMIUM_FLAGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    env = os.environ.get("RPFC_TEST_OUTPUT")
    d = Path(env) if env else tmp_path_factory.mktemp("browser-output")
    d.mkdir(parents=True, exist_ok=True)
    return d


@pytest.fixture(scope="module")
def pages(out_dir):
    """A flight page, a failed flight's page, a comparison and a campaign page."""
    from rpfc.campaign import load_campaign
    from rpfc.campaign.summary import METRICS_SUMMARIZED, summarize
    from rpfc.report.campaign_page import write_campaign_page
    from rpfc.report.compare import compare, write_comparison
    from rpfc.report.pages import save_flight_files, write_flight_page

    short = SimulationSettings(duration=6.0)
    flight = rpfc.simulate(rpfc.paper_scenario("rpfc", 3).replace(simulation=short))
    links = save_flight_files(flight, out_dir, "flight")
    write_flight_page(flight, out_dir / "flight.html", data_files=links)
    bad = rpfc.simulate(
        rpfc.paper_scenario("pfc", 1, "as-printed-command").replace(simulation=short)
    )
    assert not bad.ok
    write_flight_page(bad, out_dir / "failed.html")
    cmp = compare(
        rpfc.paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=2.0)),
        ["pfc", "rpfc"],
    )
    write_comparison(cmp, out_dir / "compare")
    spec = load_campaign(
        {
            "name": "tiny",
            "base": "paper-pfc-condition1",
            "grid": {"controller.kind": ["pfc", "rpfc"], "condition": [1, 2, 3]},
        }
    )
    rows = []
    for i, run in enumerate(spec.runs()):
        ok = not (run.parameters["controller.kind"] == "rpfc" and run.parameters["condition"] == 3)
        rows.append(
            {
                "run": i,
                **run.parameters,
                "controller": run.parameters["controller.kind"],
                "status": "ok" if ok else "tilt_exceeded",
                **dict.fromkeys(METRICS_SUMMARIZED, float(i + 1) if ok else None),
            }
        )
    camp = out_dir / "campaign"
    camp.mkdir(exist_ok=True)
    write_campaign_page(camp, camp / "report.html", rows=rows, summary=summarize(rows, spec))
    return {
        "flight": out_dir / "flight.html",
        "failed": out_dir / "failed.html",
        "compare": out_dir / "compare" / "compare.html",
        "campaign": camp / "report.html",
    }


def _open(browser, page_path: Path):
    """Open a page offline; return (page, console errors, requests that left file://)."""
    ctx = browser.new_context(offline=True, viewport={"width": 1280, "height": 1800})
    outside: list[str] = []

    def route(r):
        if r.request.url.startswith(("file:", "data:", "blob:", "about:")):
            r.continue_()
        else:
            outside.append(r.request.url)
            r.abort()

    ctx.route("**/*", route)
    page = ctx.new_page()
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"uncaught: {e}"))
    page.set_default_timeout(LOAD_TIMEOUT_MS)
    page.goto(page_path.as_uri(), timeout=LOAD_TIMEOUT_MS)
    # the page's own signal: every figure drawn (rpfc.report.html.READY_SCRIPT)
    page.wait_for_function(READY, timeout=LOAD_TIMEOUT_MS)
    return page, errors, outside


#: The page marks itself ready once every Plotly figure is drawn.
READY = "() => document.documentElement.getAttribute('data-rpfc-ready') === '1'"
#: Generous: a loaded 2-core machine renders a page many times slower than an idle one.
LOAD_TIMEOUT_MS = 300_000


VEHICLE_X = """(id) => { const gd = document.getElementById(id);
  const k = gd.data.findIndex(t => t.name === 'vehicle' || t.name.endsWith(' vehicle'));
  return Array.from(gd.data[k].x).filter(v => v !== null); }"""
SLIDER_ACTIVE = "(id) => document.getElementById(id)._fullLayout.sliders[0].active"
#: How many Plotly figures are drawn.
DRAWN = "() => document.querySelectorAll('.js-plotly-plot').length"


@pytest.mark.parametrize("name", ["flight", "failed", "compare", "campaign"])
def test_page_loads_offline_without_console_errors(browser, pages, out_dir, name):
    page, errors, outside = _open(browser, pages[name])
    try:
        assert errors == []
        assert outside == []
        n_plots = page.evaluate("() => document.querySelectorAll('.js-plotly-plot').length")
        assert n_plots >= 1
        page.screenshot(path=str(out_dir / f"{name}.png"), full_page=False)
    finally:
        page.context.close()


def test_failed_flight_page_names_the_cli_stop_time(browser, pages):
    page, errors, _ = _open(browser, pages["failed"])
    try:
        text = page.inner_text("body")
        assert "position_diverged" in text
        assert "t = 1.36 s" in text  # the time rpfc simulate prints (step 136, dt 0.01)
        assert errors == []
    finally:
        page.context.close()


def test_replay_renders_slider_moves_vehicle_and_play_advances(browser, pages, out_dir):
    from PIL import Image

    page, errors, _ = _open(browser, pages["flight"])
    try:
        # the 3-D view renders: a WebGL canvas, and a picture with many colours in it
        gl = page.evaluate(
            """() => { const c = document.querySelector('#replay-1 canvas');
            if (!c) return null; const g = c.getContext('webgl') || c.getContext('webgl2');
            return {w: c.width, h: c.height, gl: g !== null}; }"""
        )
        assert gl is not None
        assert gl["gl"]
        assert gl["w"] > 100
        assert gl["h"] > 100
        shot = page.locator("#replay-1").screenshot()
        (out_dir / "replay-start.png").write_bytes(shot)
        pixels = np.asarray(Image.open(io.BytesIO(shot)).convert("RGB"))
        assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50

        start_x = page.evaluate(VEHICLE_X, "replay-1")
        assert page.evaluate(SLIDER_ACTIVE, "replay-1") == 0
        # move the slider: click on its rail at 80 %
        page.locator("#replay-1 .slider-rail-rect").scroll_into_view_if_needed()
        rail = page.locator("#replay-1 .slider-rail-rect").bounding_box()
        page.mouse.click(rail["x"] + 0.8 * rail["width"], rail["y"] + rail["height"] / 2)
        page.wait_for_timeout(1200)
        active = page.evaluate(SLIDER_ACTIVE, "replay-1")
        assert active > 0
        moved_x = page.evaluate(VEHICLE_X, "replay-1")
        assert not np.allclose(moved_x, start_x)
        cursor = page.evaluate("() => document.getElementById('series-1').layout.shapes[0].x0")
        assert cursor > 0.5  # the time-series cursor followed the slider (s)
        (out_dir / "replay-slider.png").write_bytes(page.locator("#replay-1").screenshot())

        # back to the start, then play: time advances by itself
        page.evaluate(
            """() => Plotly.animate('replay-1', ['0.00'], {mode: 'immediate',
            frame: {duration: 0, redraw: true}, transition: {duration: 0}})"""
        )
        page.wait_for_timeout(500)
        before = page.evaluate(SLIDER_ACTIVE, "replay-1")
        page.locator("#replay-1 .updatemenu-button", has_text="play").click()
        page.wait_for_timeout(2500)
        after = page.evaluate(SLIDER_ACTIVE, "replay-1")
        assert after > before
        page.locator("#replay-1 .updatemenu-button", has_text="pause").click()
        (out_dir / "replay-played.png").write_bytes(page.locator("#replay-1").screenshot())
        assert errors == []
    finally:
        page.context.close()


def test_reproduce_writes_the_interactive_page_and_view_rewrites_it(
    tmp_path, capsys, browser, out_dir
):
    """The reproduction's page holds the six flights, the tables and each condition's own
    disturbance; it is at most 3 MB (the Plotly library shared beside it, the replay
    frames and curves thinned), renders offline without an error, is ready once the
    figures in view are drawn (the others are drawn when scrolled to, or on demand, and
    the cursor sync holds for them); `rpfc view` rebuilds it from flights/."""
    import time

    from rpfc.cli import main

    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    size = (tmp_path / "interactive.html").stat().st_size
    assert size <= 3 * 1024**2, size
    assert len(list(tmp_path.glob("plotly-*.min.js"))) == 1  # one library for the folder
    t0 = time.perf_counter()
    shown, errors, outside = _open(browser, tmp_path / "interactive.html")
    seconds = time.perf_counter() - t0
    try:
        with capsys.disabled():
            print(f"\ninteractive.html: {size / 1e6:.2f} MB, ready in {seconds:.1f} s (here)")
        assert errors == []
        assert outside == []
        # ready means the content in view is drawn: the figures below wait to be scrolled to
        drawn = shown.evaluate(DRAWN)
        assert 1 <= drawn < 12, drawn
        shown.screenshot(path=str(out_dir / "reproduction.png"), full_page=False)
        # on demand: the last replay's button draws it without scrolling to it
        assert shown.evaluate("() => document.getElementById('replay-6')._rpfcDrawn") is None
        shown.evaluate("() => document.getElementById('replay-6-draw').click()")
        shown.wait_for_function("() => document.getElementById('replay-6')._rpfcDrawn === true")
        assert shown.locator("#replay-6-draw").count() == 0  # the button is gone
        # scrolled into view: every figure is drawn, each replay with its WebGL canvas
        for j in range(1, 7):
            shown.locator(f"#replay-{j}").scroll_into_view_if_needed()
            shown.locator(f"#series-{j}").scroll_into_view_if_needed()
        shown.wait_for_function(f"() => ({DRAWN})() === 12")
        canvases = "() => [1,2,3,4,5,6].filter(j => document.querySelector(`#replay-${j} canvas`))"
        assert shown.evaluate(canvases) == [1, 2, 3, 4, 5, 6]
        # the cursor of a flight's time series follows its replay drawn late
        rail = shown.locator("#replay-5 .slider-rail-rect")
        rail.scroll_into_view_if_needed()
        box = rail.bounding_box()
        shown.mouse.click(box["x"] + 0.8 * box["width"], box["y"] + box["height"] / 2)
        shown.wait_for_timeout(1200)
        assert shown.evaluate(SLIDER_ACTIVE, "replay-5") > 0
        cursor = "() => document.getElementById('series-5').layout.shapes[0].x0"
        assert shown.evaluate(cursor) > 50.0  # s, of a 100 s flight
        assert errors == []
    finally:
        shown.context.close()
    page = (tmp_path / "interactive.html").read_text(encoding="utf-8")
    assert sum(f'id="replay-{j}"' in page for j in range(1, 7)) == 6
    assert "Table 5: ISE, paper vs rpfc" in page
    assert "Table 1. Table 5" not in page
    assert "disturbance (Condition 3).kind</td><td>periodic" in page
    assert "disturbance (Condition 2).kind</td><td>constant" in page
    assert page.index("RPFC, Condition 1") < page.index("PFC, Condition 1</h2>")
    assert len(list((tmp_path / "flights").glob("*.npz"))) == 6
    (tmp_path / "interactive.html").unlink()
    assert main(["view", str(tmp_path)]) == 0
    assert (tmp_path / "interactive.html").is_file()
    assert "interactive.html" in capsys.readouterr().out
