"""Campaign figures: ISE distributions per controller, metrics against a varied parameter.

Nothing is dropped silently: a run that did not fly the whole duration has no metric,
so it is drawn as a marker at the top edge of each panel (one marker shape per status),
and a panel of its own shows the failed share per grid value. The median lines are over
the runs that flew; a grid value where every run of a line failed breaks the line. The
figure has one legend for all panels. A discrete parameter (text values, or a few whole
numbers such as ``condition``) gets a categorical axis, one tick per value.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.transforms import blended_transform_factory

from rpfc.report.figstyle import CONTROLLER_COLORS, is_categorical

__all__ = ["STATUS_MARKERS", "is_categorical", "plot_ise_distributions", "plot_metric_vs_parameter"]

ISE_COLUMNS = ("ise_x", "ise_y", "ise_z", "ise_phi", "ise_theta", "ise_psi")
COLORS = CONTROLLER_COLORS
#: The marker of a failed run, per status.
STATUS_MARKERS = {
    "tilt_exceeded": "^",
    "position_diverged": "s",
    "attitude_singular": "D",
    "non_finite": "X",
    "error": "*",
}
_LINESTYLES = ("-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)))
_MAX_SPLIT = 6
_MAX_VALUES = 20  # more distinct values than this: medians over bins
_BINS = 10


def _kinds(rows: Sequence[dict[str, Any]]) -> list[str]:
    return sorted({str(r["controller"]) for r in rows if r["controller"] is not None})


def plot_ise_distributions(rows: Sequence[dict[str, Any]]) -> Figure:
    """Box plots of each ISE per controller (runs that flew the whole duration), log scale;
    each controller's label says how many of its runs flew and how many failed.

    Examples
    --------
    >>> rows = [{"controller": c, "status": "ok", **{k: v for k in ISE_COLUMNS}}
    ...         for c, v in (("pfc", 2.0), ("rpfc", 1.0))]
    >>> len(plot_ise_distributions(rows).axes)
    6
    """
    fig = Figure(figsize=(11, 6.5), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    kinds = _kinds(rows)
    runs = {k: sum(r["controller"] == k for r in rows) for k in kinds}
    failed = {k: sum(r["controller"] == k and r["status"] != "ok" for r in rows) for k in kinds}
    labels = [f"{k.upper()}\n{runs[k] - failed[k]} of {runs[k]} flew" for k in kinds]
    for ax, col in zip(axes, ISE_COLUMNS, strict=True):
        data = []
        for k in kinds:
            v = np.array(
                [r[col] for r in rows if r["controller"] == k and r["status"] == "ok"], dtype=float
            )
            data.append(np.maximum(v, 1e-12))
        if any(d.size for d in data):
            bp = ax.boxplot(data, tick_labels=labels, patch_artist=True)
            for patch, k in zip(bp["boxes"], kinds, strict=True):
                patch.set_facecolor(COLORS.get(k, "tab:gray"))
                patch.set_alpha(0.5)
            ax.set_yscale("log")
        ax.set_title(col.replace("ise_", "ISE "))
        ax.grid(True, alpha=0.3)
    handles = [Line2D([], [], color=COLORS.get(k, "tab:gray"), lw=8, alpha=0.5) for k in kinds]
    fig.legend(
        handles,
        [f"{k.upper()} (runs that flew the whole duration)" for k in kinds],
        loc="outside lower center",
        ncols=max(1, len(kinds)),
    )
    fig.suptitle(
        "ISE per run (whole flights only); failed: "
        + ", ".join(f"{k.upper()} {failed[k]} of {runs[k]}" for k in kinds)
    )
    return fig


def _positions(values: Sequence[Any], categorical: bool) -> tuple[list[Any], dict[Any, float]]:
    uniq = sorted(set(values), key=lambda v: (str(type(v)), v))
    if categorical:
        return uniq, {v: float(i) for i, v in enumerate(uniq)}
    return uniq, {v: float(v) for v in uniq}


def plot_metric_vs_parameter(
    rows: Sequence[dict[str, Any]],
    parameter: str,
    metrics: Sequence[str] = ("ise_x", "ise_y", "ise_z", "ise_phi", "ise_theta", "max_tilt_deg"),
    split: Sequence[str] = (),
) -> Figure:
    """Median (line), spread (points) and failures of metrics against one varied parameter.

    Parameters
    ----------
    rows : sequence of dict
        The campaign's result rows.
    parameter : str
        The x-axis parameter (a row column).
    metrics : sequence of str
        One panel each; a last panel shows the failed share.
    split : sequence of str
        Other grid parameters: one line per controller and combination of their values
        (colour = controller, line style = combination), up to six combinations; beyond
        that the runs are pooled and the title says so. With more than 20 distinct
        values (random draws) the medians and the failed share are over 10 equal-width
        bins of the parameter.

    Examples
    --------
    >>> rows = [{"controller": "rpfc", "status": "ok", "p": p, "ise_x": p} for p in (1.0, 2.0)]
    >>> rows.append({"controller": "rpfc", "status": "tilt_exceeded", "p": 2.0, "ise_x": None})
    >>> fig = plot_metric_vs_parameter(rows, "p", metrics=("ise_x",))
    >>> [ax.get_title() for ax in fig.axes]
    ['ise_x', 'failed share, %']
    >>> [round(float(v), 1) for v in fig.axes[1].lines[0].get_ydata()]
    [0.0, 50.0]
    """
    values = [r[parameter] for r in rows]
    categorical = is_categorical(values, parameter)
    uniq, pos = _positions(values, categorical)
    # many distinct values (random draws): medians and shares over 10 equal-width bins
    bin_of: dict[Any, Any] = {v: v for v in uniq}
    bins: list[Any] = list(uniq)
    bin_x: dict[Any, float] = dict(pos)
    binned = not categorical and len(uniq) > _MAX_VALUES
    if binned:
        edges = np.linspace(float(min(uniq)), float(max(uniq)), _BINS + 1)
        bin_of = {v: min(int(np.searchsorted(edges, v, side="right")) - 1, _BINS - 1) for v in uniq}
        bins = list(range(_BINS))
        bin_x = {b: float(0.5 * (edges[b] + edges[b + 1])) for b in bins}
    split = [s for s in split if s != parameter and all(s in r for r in rows)]
    combos = list(itertools.product(*(sorted({r[s] for r in rows}) for s in split)))
    pooled = len(combos) > _MAX_SPLIT
    if pooled or not split:
        combos, split = [()], []
    kinds = _kinds(rows)
    panels = [*metrics, "failed share, %"]
    ncols = min(3, len(panels))
    nrows = int(np.ceil(len(panels) / ncols))
    fig = Figure(figsize=(4.4 * ncols, 3.5 * nrows + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    groups = [(k, c) for k in kinds for c in combos]
    width = 0.6 / max(1, len(groups)) if categorical else 0.0
    statuses_seen: set[str] = set()
    for g, (kind, combo) in enumerate(groups):
        sub = [
            r
            for r in rows
            if r["controller"] == kind and all(r[s] == v for s, v in zip(split, combo, strict=True))
        ]
        color = COLORS.get(kind, "tab:gray")
        style = _LINESTYLES[combos.index(combo) % len(_LINESTYLES)]
        shift = (g - (len(groups) - 1) / 2) * width
        label = kind.upper() + "".join(f", {s} = {v}" for s, v in zip(split, combo, strict=True))
        share = []
        for b in bins:
            at = [r for r in sub if bin_of[r[parameter]] == b]
            share.append(100.0 * sum(r["status"] != "ok" for r in at) / len(at) if at else np.nan)
        xs = np.array([bin_x[b] + shift for b in bins])
        axes[len(metrics)].plot(xs, share, marker="o", ms=4, color=color, ls=style, label=label)
        for ax, col in zip(axes, metrics, strict=False):
            ok = [r for r in sub if r["status"] == "ok" and r.get(col) is not None]
            x = np.array([pos[r[parameter]] + shift for r in ok], dtype=float)
            y = np.array([r[col] for r in ok], dtype=float)
            ax.scatter(x, y, s=6, alpha=0.3, color=color)
            med = [
                float(np.median([r[col] for r in ok if bin_of[r[parameter]] == b]))
                if any(bin_of[r[parameter]] == b for r in ok)
                else np.nan
                for b in bins
            ]
            ax.plot(xs, med, marker="o", ms=3, color=color, ls=style, label=f"{label} median")
            top = blended_transform_factory(ax.transData, ax.transAxes)
            for status, marker in STATUS_MARKERS.items():
                bad = [pos[r[parameter]] + shift for r in sub if r["status"] == status]
                if bad:
                    statuses_seen.add(status)
                    ax.plot(
                        bad,
                        [0.97] * len(bad),
                        marker=marker,
                        ls="",
                        ms=6,
                        mfc="none",
                        color=color,
                        transform=top,
                        clip_on=False,
                    )
    for ax, title in zip(axes, panels, strict=False):
        ax.set_title(title)
        ax.set_xlabel(parameter, parse_math=False)
        ax.grid(True, alpha=0.3)
        if categorical:
            ax.set_xticks([pos[v] for v in uniq], [str(v) for v in uniq], parse_math=False)
    axes[len(metrics)].set_ylim(-5, 105)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    handles += [
        Line2D([], [], marker=STATUS_MARKERS[s], ls="", mfc="none", color="0.3")
        for s in sorted(statuses_seen)
    ]
    labels += [f"failed run: {s} (drawn at the top)" for s in sorted(statuses_seen)]
    legend = fig.legend(
        handles, labels, loc="outside lower center", ncols=min(4, len(labels)), fontsize=8
    )
    for text in legend.get_texts():  # statuses and values are text, never TeX
        text.set_parse_math(False)
    fig.suptitle(
        f"metrics against {parameter} (medians over the runs that flew the whole duration"
        + (f", in {_BINS} bins of {parameter}" if binned else "")
        + ")"
        + ("; other grid parameters pooled" if pooled else ""),
        parse_math=False,
    )
    return fig
