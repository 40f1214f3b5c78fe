"""Every page kind renders hostile text as text: a scenario name, a campaign status
cell, a design key and a file name holding ``</script><script>alert(1)</script>`` or
``"><img src=x onerror=alert(1)>`` add no tag to the page and show up escaped
(the page templates have autoescape on)."""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

import pytest
from matplotlib.figure import Figure

from rpfc import paper_scenario
from rpfc.report.campaign_page import write_campaign_page
from rpfc.report.compare import compare
from rpfc.report.html import render_report
from rpfc.report.pages import write_comparison_page, write_flight_page, write_flights_page
from rpfc.report.plots import save_figure
from rpfc.report.templating import environment
from rpfc.sim.runner import simulate
from rpfc.sim.scenario import SimulationSettings

SCRIPT = "</script><script>alert(1)</script>"
IMG = '"><img src=x onerror=alert(1)>'
HOSTILE = f"{SCRIPT}{IMG}"
#: a file name cannot hold "/": the file-name payload is the attribute breaker alone
FILE_NAME = f"f{IMG}.csv"


def _assert_text_only(page: str, clean: str, *payloads: str) -> None:
    """No tag of a payload reached the page raw; it adds no tag; each shows, escaped."""
    assert "<script>alert" not in page
    assert "<img src=x" not in page
    for tag in ("<script", "<img", "<a ", "<td", "<th"):
        assert page.count(tag) == clean.count(tag), tag
    for payload in payloads:
        assert re.search(_escaped(payload), page), payload


def _escaped(text: str) -> str:
    """A pattern of ``text`` as escaped HTML text (a quote as ``&quot;`` or ``&#34;``)."""
    return re.escape(html.escape(text, quote=False)).replace('"', "(?:&quot;|&#34;)")


@pytest.fixture(scope="module")
def flights():
    base = paper_scenario("pfc", 1).replace(simulation=SimulationSettings(duration=0.05))
    return {name: simulate(base.replace(name=name), engine="python") for name in ("plain", HOSTILE)}


def _data_file(folder: Path, name: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_text("t\n0\n")
    return folder / name


def test_the_flight_page_escapes_a_scenario_name_and_a_file_name(tmp_path, flights):
    pages = {}
    for name, file_name in (("plain", "f.csv"), (HOSTILE, FILE_NAME)):
        out = tmp_path / ("clean" if name == "plain" else "hostile")
        link = [(f"data {file_name}", _data_file(out, file_name))]
        page = write_flight_page(flights[name], out / "flight.html", data_files=link)
        pages[name] = page.read_text(encoding="utf-8")
    _assert_text_only(pages[HOSTILE], pages["plain"], HOSTILE, f"data {FILE_NAME}")
    assert re.search(f'href="{_escaped(FILE_NAME)}"', pages[HOSTILE])  # the link, as text


def test_the_flights_page_escapes_names_titles_and_notes(tmp_path, flights):
    pages = {}
    for name in ("plain", HOSTILE):
        out = tmp_path / ("clean" if name == "plain" else "hostile")
        page = write_flights_page(
            {name: flights[name]},
            out / "interactive.html",
            title=name,
            notes=[name],
            errata=[(name, name)],
            settings={name: 1.0},
        )
        pages[name] = page.read_text(encoding="utf-8")
    _assert_text_only(pages[HOSTILE], pages["plain"], HOSTILE)
    assert re.search(f"<title>{_escaped(HOSTILE)}</title>", pages[HOSTILE])


def test_the_comparison_page_escapes_a_scenario_name(tmp_path, flights):
    from rpfc.report.compare import comparison_markdown_html

    pages = {}
    for name in ("plain", HOSTILE):
        cmp = compare(flights[name].scenario, ["pfc"])
        out = tmp_path / ("clean" if name == "plain" else "hostile")
        page = write_comparison_page(
            cmp, out / "compare.html", table_html=comparison_markdown_html(cmp)
        )
        pages[name] = page.read_text(encoding="utf-8")
    _assert_text_only(pages[HOSTILE], pages["plain"], HOSTILE)


def _campaign(folder: Path, status: str, key: str, title: str, png: str) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from rpfc.campaign.summary import METRICS_SUMMARIZED, summarize

    folder.mkdir()
    cells = [("pfc", "ok", 1.0), ("rpfc", status, 1.1), ("pfc", "ok", 1.2)]
    rows = [
        {
            "run": i,
            "seed": i,
            "controller": c,
            "status": s,
            key: m,
            **dict.fromkeys(METRICS_SUMMARIZED, 0.5),
        }
        for i, (c, s, m) in enumerate(cells)
    ]
    pq.write_table(pa.Table.from_pylist(rows), folder / "results.parquet")
    summary = summarize(rows)
    summary["campaign"] = title
    summary["grid_parameters"] = [key]
    summary["grid_points"] = [
        {"parameters": {key: 1.0}, "controllers": summary["controllers"]},
    ]
    (folder / "summary.json").write_text(json.dumps(summary))
    save_figure(Figure(figsize=(1, 1)), folder / png, dpi=20)


def test_the_campaign_page_escapes_a_status_a_key_a_title_and_a_file_name(tmp_path):
    hostile_png = f"g{IMG}.png"
    _campaign(tmp_path / "clean", "position_diverged", "mismatch.mass", "c", "g.png")
    _campaign(tmp_path / "hostile", HOSTILE, f"mismatch.{HOSTILE}", HOSTILE, hostile_png)
    pages = {}
    for name in ("clean", "hostile"):
        pages[name] = write_campaign_page(
            tmp_path / name, tmp_path / name / "report.html"
        ).read_text(encoding="utf-8")
    page = pages["hostile"]
    _assert_text_only(page, pages["clean"], HOSTILE, f"g{IMG}")
    assert re.search(f'<th title="mismatch.{_escaped(HOSTILE)}">', page)  # the key
    assert re.search(f"<td>{_escaped(HOSTILE)} 1</td>", page)  # the status cell: "STATUS n"


def test_the_static_report_escapes_a_key_a_caption_and_a_link(tmp_path):
    png = save_figure(Figure(figsize=(1, 1)), tmp_path / f"p{IMG}.png", dpi=20)

    def page(text: str, figure: Path) -> str:
        return render_report(
            title=text,
            figures=[(text, figure)],
            settings={"scenario": {text: 1.0}},
            data_files=[(text, figure.name)],
            notes=[text],
        )

    clean = page("plain", save_figure(Figure(figsize=(1, 1)), tmp_path / "p.png", dpi=20))
    hostile = page(HOSTILE, png)
    _assert_text_only(hostile, clean, HOSTILE, png.name)
    assert re.search(f"<td>scenario.{_escaped(HOSTILE)}</td>", hostile)


def test_every_template_escapes_and_none_marks_data_safe():
    env = environment()
    assert env.autoescape is True
    names = env.list_templates()
    assert {"page.html.j2", "sections.html.j2", "table.html.j2"} <= set(names)
    for name in names:
        source = env.loader.get_source(env, name)[0]
        assert not re.search(r"\|\s*safe\b|autoescape\s+false", source), name
