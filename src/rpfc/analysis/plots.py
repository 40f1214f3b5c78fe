"""Figures of a linear simulation (matplotlib, headless-safe: the Agg canvas)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from rpfc.io import atomic_path, figure_format

__all__ = ["compare_figure", "plot_result", "save_figure"]

#: Distinct colours per channel (Okabe-Ito, readable for colour-blind readers).
CHANNEL_COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9")


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Save ``fig`` atomically in the format its suffix names (:func:`rpfc.io.figure_format`;
    PNG without one)."""
    p = Path(path)
    FigureCanvasAgg(fig)
    fmt = figure_format(p)
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format=fmt, dpi=120, bbox_inches="tight")
    return p


def plot_result(result: Any, path: str | Path | None = None, *, title: str | None = None) -> Any:
    """Outputs with commands, inputs (u0/u1 for RPFC) and sigma, against time in s.

    ``result`` is a :class:`~rpfc.analysis.result.LinearResult`.
    """
    sliding = result.kind == "rpfc"
    rows = 3 if sliding else 2
    fig = Figure(figsize=(8.0, 2.6 * rows), layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True)
    t = result.t
    ax = axes[0]
    for i in range(result.m):
        c = CHANNEL_COLOURS[i % len(CHANNEL_COLOURS)]
        ax.plot(t, result.column(f"y[{i}]"), color=c, label=f"y[{i}]")
        ax.plot(t, result.column(f"yc[{i}]"), color=c, ls="--", lw=1.0, label=f"yc[{i}]")
    ax.set_ylabel("output (plant units)")
    ax.legend(loc="best", fontsize="small", ncols=2)
    ax = axes[1]
    for i in range(result.m):
        c = CHANNEL_COLOURS[i % len(CHANNEL_COLOURS)]
        ax.plot(
            t,
            result.column(f"u[{i}]"),
            color=c,
            label=f"u[{i}] = u0 + u1" if sliding else f"u[{i}]",
        )
        if sliding:
            ax.plot(t, result.column(f"u0[{i}]"), color=c, ls="--", lw=1.0, label=f"u0[{i}]")
            ax.plot(t, result.column(f"u1[{i}]"), color=c, ls=":", lw=1.2, label=f"u1[{i}]")
    ax.set_ylabel("input (plant units)")
    ax.legend(loc="best", fontsize="small", ncols=3 if sliding else 2)
    if sliding:
        ax = axes[2]
        for i in range(result.m):
            c = CHANNEL_COLOURS[i % len(CHANNEL_COLOURS)]
            ax.plot(t, result.column(f"sigma[{i}]"), color=c, label=f"sigma[{i}]")
        ax.set_ylabel("sigma = S x - z")
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time t [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    fig.suptitle(title or f"{result.kind.upper()} linear closed loop ({result.status})")
    if path is not None:
        save_figure(fig, path)
    return fig


#: Colours per controller in :func:`compare_figure` (Okabe-Ito).
CONTROLLER_COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7")
_CHANNEL_STYLES = ("-", "--", "-.", ":")


def compare_figure(
    results: dict[str, Any],
    path: str | Path | None = None,
    *,
    title: str = "",
    output_unit: str = "output units",
    input_unit: str = "input units",
) -> Figure:
    """Outputs and inputs of several :class:`~rpfc.analysis.result.LinearResult` runs.

    One colour per run (the dict's keys label them), one line style per channel; the
    command in black dashes, the disturbance in grey on the input axes.
    """
    fig = Figure(figsize=(8.5, 6.5), layout="constrained")
    ax_y, ax_u = fig.subplots(2, 1, sharex=True)
    first = next(iter(results.values()))
    for i in range(first.m):
        ls = _CHANNEL_STYLES[i % len(_CHANNEL_STYLES)]
        ax_y.plot(
            first.t,
            first.column(f"yc[{i}]"),
            color="black",
            ls=(0, (4, 3)),
            lw=1.0,
            label=f"command yc[{i}]",
        )
        d = first.column(f"disturbance[{i}]")
        if np.any(d != 0):
            ax_u.plot(first.t, d, color="0.55", ls=ls, lw=1.2, label=f"disturbance[{i}]")
    for k, (label, res) in enumerate(results.items()):
        c = CONTROLLER_COLOURS[k % len(CONTROLLER_COLOURS)]
        for i in range(res.m):
            ls = _CHANNEL_STYLES[i % len(_CHANNEL_STYLES)]
            suffix = f"[{i}]" if res.m > 1 else ""
            ax_y.plot(res.t, res.column(f"y[{i}]"), color=c, ls=ls, label=f"{label} y{suffix}")
            ax_u.plot(res.t, res.column(f"u[{i}]"), color=c, ls=ls, label=f"{label} u{suffix}")
    ax_y.set_ylabel(f"output [{output_unit}]")
    ax_u.set_ylabel(f"input [{input_unit}]")
    ax_u.set_xlabel("time t [s]")
    for a in (ax_y, ax_u):
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize="small", ncols=2)
    if title:
        fig.suptitle(title)
    if path is not None:
        save_figure(fig, path)
    return fig
