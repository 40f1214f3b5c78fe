"""Campaign figures: ISE distributions per controller, metrics against a varied parameter."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_ise_distributions", "plot_metric_vs_parameter"]

ISE_COLUMNS = ("ise_x", "ise_y", "ise_z", "ise_phi", "ise_theta", "ise_psi")
COLORS = {"pfc": "tab:blue", "rpfc": "tab:red"}


def _kinds(rows: Sequence[dict[str, Any]]) -> list[str]:
    return sorted({str(r["controller"]) for r in rows if r["controller"] is not None})


def plot_ise_distributions(rows: Sequence[dict[str, Any]]) -> Figure:
    """Box plots of each ISE per controller (runs that flew the whole duration), log scale.

    Examples
    --------
    >>> rows = [{"controller": c, "status": "ok", **{k: v for k in ISE_COLUMNS}}
    ...         for c, v in (("pfc", 2.0), ("rpfc", 1.0))]
    >>> len(plot_ise_distributions(rows).axes)
    6
    """
    fig = Figure(figsize=(11, 6), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    kinds = _kinds(rows)
    for ax, col in zip(axes, ISE_COLUMNS, strict=True):
        data = []
        for k in kinds:
            v = np.array(
                [r[col] for r in rows if r["controller"] == k and r["status"] == "ok"], dtype=float
            )
            data.append(np.maximum(v, 1e-12))
        if any(d.size for d in data):
            bp = ax.boxplot(data, tick_labels=[k.upper() for k in kinds], patch_artist=True)
            for patch, k in zip(bp["boxes"], kinds, strict=True):
                patch.set_facecolor(COLORS.get(k, "tab:gray"))
                patch.set_alpha(0.5)
            ax.set_yscale("log")
        ax.set_title(col.replace("ise_", "ISE "))
        ax.grid(True, alpha=0.3)
    diverged = {
        k: sum(r["controller"] == k and r["status"] not in ("ok",) for r in rows) for k in kinds
    }
    fig.suptitle(
        "ISE per run (whole flights); not ok: "
        + ", ".join(f"{k.upper()} {n}" for k, n in diverged.items())
    )
    return fig


def plot_metric_vs_parameter(
    rows: Sequence[dict[str, Any]],
    parameter: str,
    metrics: Sequence[str] = ("ise_x", "ise_y", "ise_z", "ise_phi", "ise_theta", "max_tilt_deg"),
) -> Figure:
    """Median (line) and spread (points) of metrics against one varied parameter.

    Examples
    --------
    >>> rows = [{"controller": "rpfc", "status": "ok", "p": p, "ise_x": p} for p in (1.0, 2.0)]
    >>> len(plot_metric_vs_parameter(rows, "p", metrics=("ise_x",)).axes)
    1
    """
    fig = Figure(
        figsize=(4 * min(3, len(metrics)), 3.3 * int(np.ceil(len(metrics) / 3))),
        layout="constrained",
    )
    axes = np.atleast_1d(fig.subplots(int(np.ceil(len(metrics) / 3)), min(3, len(metrics)))).ravel()
    for ax, col in zip(axes, metrics, strict=False):
        for k in _kinds(rows):
            sub = [r for r in rows if r["controller"] == k and r["status"] == "ok"]
            if not sub:
                continue
            x = np.array([r[parameter] for r in sub], dtype=float)
            y = np.array([r[col] for r in sub], dtype=float)
            c = COLORS.get(k, "tab:gray")
            ax.scatter(x, y, s=6, alpha=0.3, color=c)
            xs = np.unique(x)
            if xs.size <= 50:
                med = [np.median(y[x == v]) for v in xs]
                ax.plot(xs, med, "-o", color=c, ms=3, label=f"{k.upper()} median")
        ax.set_xlabel(parameter)
        ax.set_title(col)
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    for ax in axes[len(metrics) :]:
        ax.set_visible(False)
    fig.suptitle(f"metrics against {parameter}")
    return fig
