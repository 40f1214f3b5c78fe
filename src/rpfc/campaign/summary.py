"""A campaign's summary: per controller, median / p95 / max of each metric, share diverged —
pooled over the whole campaign and per grid point; and the result files written from the rows."""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from rpfc.campaign.batch import METRIC_NAMES
from rpfc.campaign.spec import CampaignSpec
from rpfc.io import atomic_path, write_json
from rpfc.sim.criteria import CRITERIA_STATUSES

__all__ = [
    "FLOWN",
    "METRICS_SUMMARIZED",
    "grid_keys",
    "summarize",
    "summary_markdown",
    "write_outputs",
]


METRICS_SUMMARIZED = (*METRIC_NAMES, "clipped_steps")


#: Statuses of a run flown whole: ``ok`` and the criteria statuses (:mod:`rpfc.sim.criteria`).
FLOWN = ("ok", *CRITERIA_STATUSES)


def _controller_entries(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per controller kind: runs, ok, flown, shares diverged and outside the criteria,
    errors, metric statistics (over the runs flown whole)."""
    out: dict[str, Any] = {}
    for kind in sorted({str(r["controller"]) for r in rows}):
        sub = [r for r in rows if str(r["controller"]) == kind]
        flown = [r for r in sub if r["status"] in FLOWN]
        statuses: dict[str, int] = {}
        for r in sub:
            statuses[str(r["status"])] = statuses.get(str(r["status"]), 0) + 1
        entry: dict[str, Any] = {
            "runs": len(sub),
            "ok": statuses.get("ok", 0),
            "flown": len(flown),
            "diverged_share": sum(r["status"] not in (*FLOWN, "error") for r in sub) / len(sub),
            "outside_criteria_share": sum(r["status"] in CRITERIA_STATUSES for r in sub) / len(sub),
            "errors": sum(r["status"] == "error" for r in sub),
            "statuses": dict(sorted(statuses.items())),
            "metrics": {},
        }
        for name in METRICS_SUMMARIZED:
            vals = np.array([r[name] for r in flown], dtype=float)
            if vals.size:
                entry["metrics"][name] = {
                    "median": float(np.median(vals)),
                    "p95": float(np.percentile(vals, 95)),
                    "max": float(np.max(vals)),
                }
        out[kind] = entry
    return out


def grid_keys(spec: CampaignSpec | None, rows: list[dict[str, Any]]) -> list[str]:
    """The grid parameters that split the runs into grid points (``controller.kind`` is
    the per-controller split, not a grid point)."""
    if spec is None:
        return []
    return [k for k in spec.grid if k != "controller.kind" and all(k in r for r in rows)]


def summarize(rows: Iterable[dict[str, Any]], spec: CampaignSpec | None = None) -> dict[str, Any]:
    """Per controller kind: runs, ``ok`` (flown whole within the scenario's
    ``[criteria]``), ``flown`` (flown whole), the share that stopped early
    (``diverged_share``) and the share flown whole but outside the criteria
    (``outside_criteria_share``), errors, the count of each status and median/p95/max of
    each metric over the runs flown whole — pooled over the campaign (``controllers``) and
    per grid point (``grid_points``: one entry per combination of the grid's values,
    ``{"parameters": {...}, "controllers": {...}}``).

    Parameters
    ----------
    rows : iterable of dict
        One row per run (:mod:`rpfc.campaign.batch`): ``controller``, ``status``, the
        metrics of :data:`METRICS_SUMMARIZED` (ISE per axis, a sum of squared errors in
        m^2 or rad^2; MSV per rotor, (rad/s)^2; the largest tilt, deg, and rotor speed,
        rad/s; clipped steps, a count) and the grid parameters' values.
    spec : CampaignSpec or None, optional
        The campaign: its name and grid split the rows into grid points; None: pooled
        only.

    Returns
    -------
    dict
        ``runs`` (int), ``controllers`` (kind to its entry: ``runs``, ``ok``,
        ``flown``, ``diverged_share`` and ``outside_criteria_share`` (fractions, 0-1),
        ``errors``, ``statuses`` (status to count) and ``metrics`` (name to
        ``median``, ``p95``, ``max``, in the metric's units)); with ``spec`` also
        ``campaign`` and, when the grid has parameters besides ``controller.kind``,
        ``grid_parameters`` and ``grid_points``.

    Examples
    --------
    A diverged run counts in ``diverged_share`` but not in the metrics; a run flown whole
    outside the criteria counts in the metrics but not as ``ok``:

    >>> def row(status, value):
    ...     return {"controller": "pfc", "status": status,
    ...             **dict.fromkeys(METRICS_SUMMARIZED, value)}
    >>> s = summarize([row("ok", 1.0), row("yaw_error", 3.0), row("tilt_exceeded", 99.0)])
    >>> e = s["controllers"]["pfc"]
    >>> e["runs"], e["ok"], e["flown"], round(e["diverged_share"], 4), e["errors"]
    (3, 1, 2, 0.3333, 0)
    >>> round(e["outside_criteria_share"], 4), e["statuses"]
    (0.3333, {'ok': 1, 'tilt_exceeded': 1, 'yaw_error': 1})
    >>> e["metrics"]["ise_x"]
    {'median': 2.0, 'p95': 2.9, 'max': 3.0}
    """
    rows = list(rows)
    out: dict[str, Any] = {"runs": len(rows), "controllers": _controller_entries(rows)}
    if spec is not None:
        out["campaign"] = spec.name
    keys = grid_keys(spec, rows)
    if keys and spec is not None:
        out["grid_parameters"] = keys
        points = []
        for values in itertools.product(*(spec.grid[k] for k in keys)):
            sub = [r for r in rows if all(r[k] == v for k, v in zip(keys, values, strict=True))]
            if sub:
                points.append(
                    {
                        "parameters": dict(zip(keys, values, strict=True)),
                        "runs": len(sub),
                        "controllers": _controller_entries(sub),
                    }
                )
        out["grid_points"] = points
    return out


def _fmt_value(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def summary_markdown(summary: dict[str, Any]) -> str:
    """The summary as Markdown: per grid point a table of every controller (runs, ok,
    failed share and statuses, median ISE), then the pooled tables per controller."""
    lines = [f"# Campaign {summary.get('campaign', '')}: {summary['runs']} runs\n"]
    points = summary.get("grid_points") or []
    if points:
        keys = summary["grid_parameters"]
        lines.append("## Per grid point\n")
        lines.append(
            "Failed: the share of runs not `ok`: stopped early, or flown whole but outside "
            "the scenario's `[criteria]` (the statuses say which); the medians are over the "
            "runs flown whole (a grid point whose runs all stopped early has none).\n"
        )
        head = [
            *keys,
            "controller",
            "runs",
            "ok",
            "failed",
            "statuses",
            "median ISE x",
            "median ISE z",
            "median ISE phi",
            "median max tilt, deg",
        ]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "---|" * len(head))
        for point in points:
            for kind, e in point["controllers"].items():
                m = e["metrics"]

                def med(name: str, m: dict[str, Any] = m) -> str:
                    return f"{m[name]['median']:.4g}" if name in m else "—"

                statuses = ", ".join(f"{k} {n}" for k, n in e["statuses"].items() if k != "ok")
                failed = 1.0 - e["ok"] / e["runs"] if e["runs"] else 0.0
                cells = [
                    *(_fmt_value(point["parameters"][k]) for k in keys),
                    kind.upper(),
                    str(e["runs"]),
                    str(e["ok"]),
                    f"{100 * failed:.0f} %",
                    statuses or "—",
                    med("ise_x"),
                    med("ise_z"),
                    med("ise_phi"),
                    med("max_tilt_deg"),
                ]
                lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        lines.append("## Pooled over all grid points\n")
    for kind, e in summary["controllers"].items():
        lines.append(
            f"### {kind.upper()}: {e['runs']} runs, {e['ok']} ok, "
            f"diverged {100 * e['diverged_share']:.1f} %, outside the criteria "
            f"{100 * e.get('outside_criteria_share', 0.0):.1f} %, errors {e['errors']}\n"
        )
        lines.append("| metric | median | p95 | max |")
        lines.append("|---|---|---|---|")
        for name, st in e["metrics"].items():
            lines.append(f"| {name} | {st['median']:.6g} | {st['p95']:.6g} | {st['max']:.6g} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def _hashable(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def write_outputs(
    out: Path, rows: list[dict[str, Any]], summary: dict[str, Any], spec: CampaignSpec, plots: bool
) -> dict[str, Path]:
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from rpfc.io import atomic_write_text

    files: dict[str, Path] = {}
    table = pa.Table.from_pylist(rows)
    with atomic_path(out / "results.parquet") as tmp:
        pq.write_table(table, tmp)
    files["parquet"] = out / "results.parquet"
    with atomic_path(out / "results.csv") as tmp:
        pacsv.write_csv(table, tmp)
    files["csv"] = out / "results.csv"
    files["summary_json"] = write_json(out / "summary.json", summary)
    files["summary_md"] = atomic_write_text(out / "summary.md", summary_markdown(summary))
    if plots:
        from rpfc.campaign.plots import plot_ise_distributions, plot_metric_vs_parameter
        from rpfc.report.campaign_page import write_campaign_page
        from rpfc.report.plots import save_figure

        files["ise_distributions"] = save_figure(
            plot_ise_distributions(rows), out / "ise_distributions.png"
        )
        varied = [k for k in spec.parameter_names if len({_hashable(r.get(k)) for r in rows}) > 1]
        for key in varied:
            if key == "controller.kind":
                continue  # the lines of every figure
            safe = key.replace(".", "_")
            others = [k for k in varied if k not in (key, "controller.kind")]
            files[f"vs_{safe}"] = save_figure(
                plot_metric_vs_parameter(rows, key, split=[k for k in others if k in spec.grid]),
                out / f"metric_vs_{safe}.png",
            )
        files["report"] = write_campaign_page(out, out / "report.html", rows=rows, summary=summary)
    return files
