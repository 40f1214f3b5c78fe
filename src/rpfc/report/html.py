"""A report as one self-contained HTML page.

Everything the page needs is inside it or beside it: a small inline stylesheet, the
figures as base64 ``data:`` URIs read from the PNG files given, and — for the interactive
sections of :mod:`rpfc.report.pages` — the Plotly library, written once per folder as
``plotly-VERSION.min.js`` beside the pages that load it (``head``). No fonts, no scripts
or links to other sites, so the folder can be archived or opened offline; the only links
are the relative ones to the data files and the library beside the page. Each page marks
itself ready (``data-rpfc-ready``) once the figures in view are drawn (a 3-D replay is
drawn when scrolled into view).

The page is the template ``templates/page.html.j2`` (:mod:`rpfc.report.templating`,
autoescape on): all text given (title, captions, settings, errata, notes, link labels) is
escaped by the template engine. The table bodies, the sections and ``head`` are the
exceptions: they are HTML fragments made by this package from its own templates
(:mod:`rpfc.report.tables`, :mod:`rpfc.report.interactive`, ...) and are inserted as they
are — do not pass untrusted markup there.

Settings are shown as a table of key, value and unit, with only the keys that apply
(:mod:`rpfc.report.settings`). A caption that already carries its number (``"Table 5:
ISE"``) keeps it; others are numbered in the order given.
"""

from __future__ import annotations

import base64
import mimetypes
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rpfc.io import atomic_write_text
from rpfc.report.settings import settings_groups
from rpfc.report.templating import Markup, macros, render

__all__ = ["STYLESHEET", "plotly_library_name", "render_report", "render_tables", "write_report"]

#: The inline stylesheet of the page.
STYLESHEET = """
:root { color-scheme: light; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; line-height: 1.5;
       color: #1d1d1f; background: #fff; margin: 0; }
main { max-width: 1100px; margin: 0 auto; padding: 1.5rem 1.25rem 3rem; }
h1 { font-size: 1.7rem; margin: 0.5rem 0 0.25rem; }
h2 { font-size: 1.3rem; margin-top: 2.25rem; padding-bottom: 0.2rem;
     border-bottom: 2px solid #ddd; }
nav { font-size: 0.95rem; margin-bottom: 1rem; }
nav a { margin-right: 1rem; }
a { color: #0a58ca; }
table { border-collapse: collapse; margin: 0.5rem 0 1rem; font-variant-numeric: tabular-nums;
        font-size: 0.92rem; }
th, td { border: 1px solid #bbb; padding: 0.3rem 0.6rem; vertical-align: top; }
th { background: #f2f2f4; text-align: left; }
tbody tr:nth-child(even) td { background: #fafafa; }
caption, figcaption { font-weight: 600; text-align: left; margin: 0.4rem 0; caption-side: top; }
figure { margin: 1.25rem 0; }
.scroll { overflow-x: auto; }
.wide { width: min(calc(100vw - 2.5rem), 1800px); position: relative;
        left: 50%; transform: translateX(-50%); }
table.grid { font-size: 0.85rem; }
table.grid th { vertical-align: bottom; }
table.grid th, table.grid td { padding: 0.25rem 0.4rem; }
table.grid td[style] { white-space: nowrap; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid #e3e3e3; }
table.settings td:first-child, table.settings th:first-child { font-family: ui-monospace,
        SFMono-Regular, Menlo, Consolas, monospace; white-space: nowrap; }
table.settings td:last-child { font-family: ui-monospace, SFMono-Regular, Menlo, Consolas,
        monospace; word-break: break-word; }
table.settings th.group { background: #e8ecf4; }
table.settings td.unit { font-family: inherit; color: #555; white-space: nowrap; }
.plot { width: 100%; min-height: 420px; }
.rpfc-draw { font: inherit; font-size: 0.85rem; margin: 0.25rem 0; }
ul.files li { font-family: ui-monospace, SFMono-Regular, Menlo, Consolas, monospace; }
.miss { color: #b00020; font-weight: 600; }
.status-bad { color: #b00020; font-weight: 600; }
footer { margin-top: 3rem; color: #666; font-size: 0.85rem; }
""".strip()


def _numbered(kind: str, i: int, caption: str) -> str:
    """``"Table 1. ISE"`` (plain text: the template escapes it); a caption that carries
    its own number (``"Table 5: ISE"``) keeps it instead of getting a second one."""
    if re.match(rf"{kind}\s+\d+\b", caption):
        return caption
    return f"{kind} {i}. {caption}"


def _fragment(markup: str) -> Markup:
    """A fragment parameter of :func:`render_report` as markup: by contract (see the
    parameters) it is HTML this package made, from its templates."""
    # Markup: trusted fragments only (tables, sections, head; never user text)
    return markup if isinstance(markup, Markup) else Markup(markup)


def _data_uri(path: str | os.PathLike[str]) -> str:
    p = Path(path)
    mime = mimetypes.guess_type(p.name)[0] or "image/png"
    if not mime.startswith("image/"):
        raise ValueError(f"figure {p} is not an image (guessed type {mime!r}); give a PNG file")
    from rpfc.io import current_path

    data = base64.b64encode(current_path(p).read_bytes()).decode("ascii")  # staged: this run's
    return f"data:{mime};base64,{data}"


def render_tables(tables: Sequence[tuple[str, str]]) -> Markup:
    """Captioned, numbered tables (``(caption, html_table)``) as one HTML fragment.

    Examples
    --------
    >>> render_tables([("Table 5: ISE", "<table></table>")]).count("Table 5")
    1
    """
    items = [
        (_numbered("Table", i, caption), _fragment(table))
        for i, (caption, table) in enumerate(tables, start=1)
    ]
    return macros("sections.html.j2").tables(items)


#: The script at the end of an interactive page (``templates/ready.html.j2``): it draws
#: each lazy figure (a 3-D replay) when it is scrolled into view or its button pressed,
#: and marks the page ready (``<html data-rpfc-ready="1">``, ``window.rpfcReady``) once
#: the visible content is drawn — every other Plotly figure, and each lazy one in view:
#: what a browser test (or a person's script) waits on.
READY_TEMPLATE = "ready.html.j2"
#: Put in ``head`` by :func:`rpfc.report.interactive.plotly_head`: :func:`write_report`
#: replaces it by a ``<script src>`` of the Plotly library, written once beside the page.
PLOTLY_MARKER = "<!--rpfc:plotly-library-->"


def plotly_library_name() -> str:
    """The file name of the Plotly library written beside the pages.

    Returns
    -------
    str
        ``plotly-VERSION.min.js``, with the installed plotly's version.

    Examples
    --------
    >>> plotly_library_name().startswith("plotly-") and plotly_library_name().endswith(".min.js")
    True
    """
    from plotly import __version__ as version

    return f"plotly-{version}.min.js"


def _shared_plotly(page: Path) -> str:
    """Write the Plotly library beside ``page`` (once per folder: pages in one folder
    share it) and return the tag that loads it."""
    from plotly.offline import get_plotlyjs

    name = plotly_library_name()
    bundle = page.parent / name
    text = get_plotlyjs()
    try:
        same = bundle.stat().st_size == len(text.encode("utf-8"))
    except OSError:
        same = False
    if not same:
        atomic_write_text(bundle, text)
    return Markup('<script src="{}"></script>').format(name)  # Markup.format escapes name


def render_report(
    *,
    title: str,
    tables: Sequence[tuple[str, str]] = (),
    figures: Sequence[tuple[str, str | os.PathLike[str]]] = (),
    settings: Mapping[str, Any] | None = None,
    errata: Sequence[tuple[str, str]] = (),
    notes: Sequence[str] = (),
    extra_sections: Sequence[tuple[str, str]] = (),
    sections_first: Sequence[tuple[str, str]] = (),
    data_files: Sequence[tuple[str, str]] = (),
    head: str = "",
) -> str:
    """Render the report as one self-contained HTML page.

    Sections, in order (an empty one is left out): notes, ``sections_first``, tables,
    figures, errata, ``extra_sections``, data files, settings. Tables and figures are
    numbered in the order given (a caption with its own number keeps it).

    Parameters
    ----------
    title : str
        Page title and heading.
    tables : sequence of (caption, html_table)
        ``html_table`` is an HTML fragment (a ``<table>``), inserted unescaped.
    figures : sequence of (caption, png_path)
        Image files, embedded as base64 data URIs (the files are read now).
    settings : mapping, optional
        The settings used (e.g. ``Scenario.to_dict()``); shown as key, value and unit,
        without the keys that do not apply (:func:`rpfc.report.settings.applicable_settings`).
    errata : sequence of (erratum, reading_chosen)
        Rendered as a two-column table.
    notes : sequence of str, optional
        Free paragraphs, placed first.
    extra_sections : sequence of (title, html_fragment), optional
        Trusted HTML fragments (made by this package), each appended as a titled section
        after the errata.
    sections_first : sequence of (title, html_fragment), optional
        The same, placed before the tables (the interactive views of a flight).
    data_files : sequence of (label, href), optional
        Links to the data files, relative to the page (e.g. ``("flight CSV", "f.csv")``).
    head : str, optional
        Trusted markup for ``<head>`` (the inlined Plotly library of an interactive page).

    Returns
    -------
    str
        The page, starting with ``<!DOCTYPE html>``.

    Raises
    ------
    FileNotFoundError
        If a figure file is missing.
    ValueError
        If a figure file is not an image.

    Examples
    --------
    >>> page = render_report(
    ...     title="PFC & RPFC", tables=[("ISE <x>", "<table><tr><td>1.0</td></tr></table>")],
    ...     figures=[], settings={"simulation": {"dt": 0.01}},
    ...     errata=[("eq. 12: power j-1", "i-j")], notes=["Condition 2 only."],
    ...     extra_sections=[("Explain", "<p>why</p>")])
    >>> page.startswith("<!DOCTYPE html>")
    True
    >>> "<title>PFC &amp; RPFC</title>" in page, "Table 1. ISE &lt;x&gt;" in page
    (True, True)
    >>> '<td>simulation.dt</td><td>0.01</td><td class="unit">s</td>' in page
    True
    >>> '<section id="explain"><h2>Explain</h2><p>why</p></section>' in page
    True
    >>> "Table 5: ISE</figcaption>" in render_report(title="t", tables=[("Table 5: ISE", "")])
    True
    """
    from rpfc import __version__  # late: rpfc/__init__ may import this module

    sections: list[dict[str, Any]] = []
    used: set[str] = set()
    parts = macros("sections.html.j2")

    def section(name: str, content: str, anchor: str = "") -> None:
        anchor = anchor or re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-") or "section"
        while anchor in used:
            anchor += "-x"
        used.add(anchor)
        sections.append({"anchor": anchor, "name": name, "content": _fragment(content)})

    if notes:
        section("Notes", parts.notes(notes), "notes")
    for name, fragment in sections_first:
        section(name, fragment)
    if tables:
        section("Tables", render_tables(tables), "tables")
    if figures:
        items = [
            (_numbered("Figure", i, caption), caption, _data_uri(path))
            for i, (caption, path) in enumerate(figures, start=1)
        ]
        section("Figures", parts.figures(items), "figures")
    if errata:
        section("Errata and readings chosen", parts.errata(errata), "errata")
    for name, fragment in extra_sections:
        section(name, fragment)
    if data_files:
        section("Data files", parts.files(data_files))
    if settings is not None:
        section("Settings used", parts.settings(settings_groups(settings)), "settings")

    return str(
        render(
            "page.html.j2",
            title=title,
            stylesheet=Markup(STYLESHEET),  # Markup: the package's own constant stylesheet
            head=_fragment(head),
            sections=sections,
            version=__version__,
            # a static page has no script
            ready=render(READY_TEMPLATE) if PLOTLY_MARKER in head else "",
        )
    )


def write_report(
    path: str | os.PathLike[str],
    *,
    title: str,
    tables: Sequence[tuple[str, str]] = (),
    figures: Sequence[tuple[str, str | os.PathLike[str]]] = (),
    settings: Mapping[str, Any] | None = None,
    errata: Sequence[tuple[str, str]] = (),
    notes: Sequence[str] = (),
    extra_sections: Sequence[tuple[str, str]] = (),
    sections_first: Sequence[tuple[str, str]] = (),
    data_files: Sequence[tuple[str, str]] = (),
    head: str = "",
) -> Path:
    """Render the report (same keywords as :func:`render_report`) and write it atomically.

    Parameters
    ----------
    path : str or path-like
        Target ``.html`` file; parent folders are created.
    title, tables, figures, settings, errata, notes
        As for :func:`render_report`.
    extra_sections, sections_first, data_files, head
        As for :func:`render_report`.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from matplotlib.figure import Figure
    >>> from rpfc.report.plots import save_figure
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> png = save_figure(Figure(figsize=(2, 1)), d / "f.png", dpi=40)
    >>> p = write_report(d / "report.html", title="Demo", tables=[], figures=[("Empty", png)],
    ...                  settings={}, errata=[])
    >>> "data:image/png;base64," in p.read_text(encoding="utf-8")
    True
    """
    page = render_report(
        title=title,
        tables=tables,
        figures=figures,
        settings=settings,
        errata=errata,
        notes=notes,
        extra_sections=extra_sections,
        sections_first=sections_first,
        data_files=data_files,
        head=head,
    )
    if PLOTLY_MARKER in page:
        page = page.replace(PLOTLY_MARKER, _shared_plotly(Path(path)), 1)
    return atomic_write_text(path, page)
