"""The interactive page of a campaign folder (``report.html``, ``rpfc view DIR``).

From the folder's ``results.parquet`` and ``summary.json``: the per-grid-point table
(runs, failed share and statuses, median metrics), an interactive chart of each metric
against each varied parameter — every run a point (hover for its parameters), the runs
that failed as markers at the top with their status, a panel of the failed share — the
static PNGs, and links to the data files.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rpfc.report.figstyle import CONTROLLER_HEX, categorical_positions
from rpfc.report.html import write_report
from rpfc.report.interactive import plotly_head
from rpfc.report.templating import Markup, macros

__all__ = ["grid_point_table_html", "metric_chart_html", "write_campaign_page"]

_METRICS = ("ise_x", "ise_y", "ise_z", "ise_phi", "ise_theta", "max_tilt_deg")
_SYMBOLS = {
    "tilt_exceeded": "triangle-up-open",
    "position_diverged": "square-open",
    "attitude_singular": "diamond-open",
    "non_finite": "x-open",
    "error": "star-open",
}


def _v(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def grid_point_table_html(summary: dict[str, Any]) -> Markup:
    """Per grid point and controller: runs, ok, failed share, statuses, median metrics.

    The parameter headers wrap at their dots and the statuses at their commas, so the
    counts and medians stay on screen beside the parameters.

    Examples
    --------
    >>> tab = grid_point_table_html({"grid_parameters": ["controller.rotational.anti_windup"],
    ...     "runs": 2, "grid_points": [{"parameters": {"controller.rotational.anti_windup":
    ...     "applied"}, "controllers": {"rpfc": {"runs": 2, "ok": 1, "metrics": {},
    ...     "statuses": {"ok": 1, "tilt_exceeded": 1}}}}]})
    >>> "controller.<br>rotational.<br>anti_windup</th>" in tab, "50 %" in tab
    (True, True)
    """
    points = summary.get("grid_points") or [
        {"parameters": {}, "runs": summary["runs"], "controllers": summary["controllers"]}
    ]
    keys = summary.get("grid_parameters", [])
    table = []
    for point in points:
        for kind, e in point["controllers"].items():
            failed = 1.0 - e["ok"] / e["runs"] if e["runs"] else 0.0
            table.append(
                {
                    "params": [_v(point["parameters"][k]) for k in keys],
                    "kind": kind.upper(),
                    "runs": e["runs"],
                    "ok": e["ok"],
                    "failed": f"{100 * failed:.0f} %",
                    "bad": bool(failed),
                    "statuses": [f"{k} {n}" for k, n in e.get("statuses", {}).items() if k != "ok"],
                    "medians": [
                        f"{e['metrics'][m]['median']:.4g}" if m in e["metrics"] else ""
                        for m in _METRICS
                    ],
                }
            )
    return macros("campaign.html.j2").grid(keys, _METRICS, table)


def metric_chart_html(
    rows: Sequence[dict[str, Any]], parameter: str, div_id: str, metrics: Sequence[str] = _METRICS
) -> str:
    """Each metric against ``parameter``: the runs that flew as points, failed runs as
    open markers at the top of the panel (one symbol per status), and the failed share."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    panels = [*metrics, "failed share, %"]
    ncols = 3
    nrows = int(np.ceil(len(panels) / ncols))
    fig = make_subplots(rows=nrows, cols=ncols, subplot_titles=panels)
    x_of, ticks = categorical_positions([r[parameter] for r in rows], parameter)
    kinds = sorted({str(r["controller"]) for r in rows})
    tops = {}
    for m in metrics:
        vals = [r.get(m) for r in rows if r["status"] == "ok"]
        finite = [float(v) for v in vals if v is not None and np.isfinite(v)]
        tops[m] = 1.1 * max(finite) if finite else 1.0
    for kind in kinds:
        color = CONTROLLER_HEX.get(kind, "#7f7f7f")
        sub = [r for r in rows if str(r["controller"]) == kind]
        ok = [r for r in sub if r["status"] == "ok"]
        bad = [r for r in sub if r["status"] != "ok"]
        hover = [
            ", ".join(f"{k} = {_v(v)}" for k, v in r.items() if k not in metrics and k != "seed")
            for r in ok
        ]
        for i, m in enumerate(metrics):
            row, col = divmod(i, ncols)
            fig.add_trace(
                go.Scatter(
                    x=[x_of(r[parameter]) for r in ok],
                    y=[r[m] for r in ok],
                    mode="markers",
                    marker={"color": color, "size": 5, "opacity": 0.6},
                    name=f"{kind.upper()} (flew)",
                    legendgroup=kind,
                    showlegend=i == 0,
                    text=hover,
                ),
                row=row + 1,
                col=col + 1,
            )
            for status, symbol in _SYMBOLS.items():
                at = [r for r in bad if r["status"] == status]
                if not at:
                    continue
                fig.add_trace(
                    go.Scatter(
                        x=[x_of(r[parameter]) for r in at],
                        y=[tops[m]] * len(at),
                        mode="markers",
                        marker={"color": color, "size": 9, "symbol": symbol},
                        name=f"{kind.upper()} failed: {status}",
                        legendgroup=f"{kind}-{status}",
                        showlegend=i == 0,
                        text=[f"{status}; {parameter} = {_v(r[parameter])}" for r in at],
                    ),
                    row=row + 1,
                    col=col + 1,
                )
        values = sorted({x_of(r[parameter]) for r in sub})
        share = [
            100.0
            * sum(r["status"] != "ok" for r in sub if x_of(r[parameter]) == v)
            / max(1, sum(x_of(r[parameter]) == v for r in sub))
            for v in values
        ]
        row, col = divmod(len(metrics), ncols)
        fig.add_trace(
            go.Scatter(
                x=values,
                y=share,
                mode="lines+markers",
                line={"color": color},
                name=f"{kind.upper()} failed share",
                legendgroup=kind,
            ),
            row=row + 1,
            col=col + 1,
        )
    if ticks:
        fig.update_xaxes(tickvals=list(range(len(ticks))), ticktext=[str(t) for t in ticks])
    fig.update_xaxes(title_text=parameter)
    fig.update_layout(height=360 * nrows, margin={"t": 60}, legend={"orientation": "h", "y": -0.08})
    # Markup: Plotly's own output (its JSON escapes "<", so no text in it closes the script)
    return Markup(
        fig.to_html(full_html=False, include_plotlyjs=False, div_id=div_id, auto_play=False)
    )


def write_campaign_page(
    out_dir: str | os.PathLike[str],
    path: str | os.PathLike[str],
    *,
    rows: Sequence[dict[str, Any]] | None = None,
    summary: dict[str, Any] | None = None,
) -> Path:
    """Write the interactive page of the campaign in ``out_dir`` to ``path``."""
    folder = Path(out_dir)
    page = Path(path)
    if rows is None:
        import pyarrow.parquet as pq

        rows = pq.read_table(folder / "results.parquet").to_pylist()
    if summary is None:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    keys = [
        k
        for k in summary.get("grid_parameters", [])
        if k != "controller.kind" and len({str(r.get(k)) for r in rows}) > 1
    ]
    extra = [k for k in _varied(rows) if k not in keys]
    table = grid_point_table_html(summary)
    sections = [("Per grid point", macros("campaign.html.j2").wide(table))]
    for i, key in enumerate([*keys, *extra], start=1):
        sections.append((f"Metrics against {key}", metric_chart_html(rows, key, f"campaign-{i}")))
    from rpfc.io import current_glob, current_path

    # this run's figures and tables are still staged (moved into place at its end)
    figures = [(p.stem.replace("_", " "), p) for p in current_glob(folder, "*.png")]
    data = [
        (p.name, os.path.relpath(p.resolve(), page.resolve().parent))
        for p in (
            folder / n for n in ("results.parquet", "results.csv", "summary.json", "summary.md")
        )
        if current_path(p).exists()
    ]
    failed = sum(r["status"] != "ok" for r in rows)
    return write_report(
        page,
        title=f"rpfc campaign {summary.get('campaign', folder.name)}: {summary['runs']} runs",
        notes=[
            f"{failed} of {len(rows)} runs did not fly the whole duration; they are drawn at "
            "the top of each panel with their status, and counted in the failed share.",
        ],
        sections_first=sections,
        figures=figures,
        data_files=data,
        head=plotly_head(),
    )


def _varied(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Parameter columns that vary (not metrics, status or bookkeeping)."""
    if not rows:
        return []
    skip = {
        "controller",
        "controller.kind",
        "status",
        "status_step",
        "seed",
        "run",
        "message",
        "clipped_steps",
        "samples",
    }
    out = []
    for k in rows[0]:
        if k in skip or k.startswith(("ise_", "msv_", "max_", "saturation_")):
            continue
        if len({str(r.get(k)) for r in rows}) > 1:
            out.append(k)
    return out
