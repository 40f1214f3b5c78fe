"""A campaign's summary: per controller, median / p95 / max of each metric, share diverged;
and the result files written from the rows."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from rpfc.campaign.batch import METRIC_NAMES
from rpfc.campaign.spec import CampaignSpec
from rpfc.io import atomic_path, write_json

__all__ = ["METRICS_SUMMARIZED", "summarize", "summary_markdown", "write_outputs"]


METRICS_SUMMARIZED = (*METRIC_NAMES, "clipped_steps")


def summarize(rows: Iterable[dict[str, Any]], spec: CampaignSpec | None = None) -> dict[str, Any]:
    """Per controller kind: runs, share diverged, errors, and median/p95/max of each metric
    over the runs that flew the whole duration.

    Examples
    --------
    A diverged run counts in ``diverged_share`` but not in the metrics:

    >>> def row(status, value):
    ...     return {"controller": "pfc", "status": status,
    ...             **dict.fromkeys(METRICS_SUMMARIZED, value)}
    >>> s = summarize([row("ok", 1.0), row("ok", 3.0), row("tilt_exceeded", 99.0)])
    >>> e = s["controllers"]["pfc"]
    >>> e["runs"], e["ok"], round(e["diverged_share"], 4), e["errors"]
    (3, 2, 0.3333, 0)
    >>> e["metrics"]["ise_x"]
    {'median': 2.0, 'p95': 2.9, 'max': 3.0}
    """
    rows = list(rows)
    out: dict[str, Any] = {"runs": len(rows), "controllers": {}}
    if spec is not None:
        out["campaign"] = spec.name
    kinds = sorted({str(r["controller"]) for r in rows})
    for kind in kinds:
        sub = [r for r in rows if str(r["controller"]) == kind]
        ok = [r for r in sub if r["status"] == "ok"]
        entry: dict[str, Any] = {
            "runs": len(sub),
            "ok": len(ok),
            "diverged_share": sum(r["status"] not in ("ok", "error") for r in sub) / len(sub),
            "errors": sum(r["status"] == "error" for r in sub),
            "metrics": {},
        }
        for name in METRICS_SUMMARIZED:
            vals = np.array([r[name] for r in ok], dtype=float)
            if vals.size:
                entry["metrics"][name] = {
                    "median": float(np.median(vals)),
                    "p95": float(np.percentile(vals, 95)),
                    "max": float(np.max(vals)),
                }
        out["controllers"][kind] = entry
    return out


def summary_markdown(summary: dict[str, Any]) -> str:
    """The summary as Markdown tables."""
    lines = [f"# Campaign {summary.get('campaign', '')}: {summary['runs']} runs\n"]
    for kind, e in summary["controllers"].items():
        lines.append(
            f"## {kind.upper()}: {e['runs']} runs, {e['ok']} ok, "
            f"diverged {100 * e['diverged_share']:.1f} %, errors {e['errors']}\n"
        )
        lines.append("| metric | median | p95 | max |")
        lines.append("|---|---|---|---|")
        for name, s in e["metrics"].items():
            lines.append(f"| {name} | {s['median']:.6g} | {s['p95']:.6g} | {s['max']:.6g} |")
        lines.append("")
    return "\n".join(lines) + "\n"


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
        from rpfc.report.plots import save_figure

        files["ise_distributions"] = save_figure(
            plot_ise_distributions(rows), out / "ise_distributions.png"
        )
        for key in spec.parameter_names:
            vals = [r.get(key) for r in rows]
            numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals)
            if numeric and len(set(vals)) > 1:
                safe = key.replace(".", "_")
                files[f"vs_{safe}"] = save_figure(
                    plot_metric_vs_parameter(rows, key), out / f"metric_vs_{safe}.png"
                )
    return files
