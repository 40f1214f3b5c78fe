"""Interactive views of flights for the HTML page (Plotly, the library beside the page).

Plotly was chosen over Bokeh because the replay needs a rotatable 3-D scene (WebGL) and
an animation with a time slider and a play button, which Plotly has built in (frames,
``sliders``, ``updatemenus``) and Bokeh has not (no 3-D). Its JavaScript is written once
per folder beside the pages and loaded by a ``<script src>`` (:func:`plotly_head`), so a page
works without a network.

* :func:`time_series_html` — zoomable time series (drag to zoom, double-click to reset,
  a "first 3 s" button): one flight as position / attitude / rotor speeds with one colour
  per axis (:mod:`rpfc.report.figstyle`), or several flights (a comparison) one panel per
  signal with one colour per controller.
* :func:`rpfc.report.replay_view.replay_html` — the 3-D path (altitude ``-z`` up) with
  the vehicle drawn with its
  arms and rotors at its attitude (:mod:`rpfc.report.replay`), the commanded position
  beside it, a time slider and play / pause buttons. Moving the slider or playing also
  moves a time cursor on the time series of the same page.

Every element a test or a script may look for has a stable id: the replay's ``<div>`` is
``replay-N``, the time series' ``series-N``; the vehicle trace is named ``vehicle``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.report.figstyle import (
    AXIS_HEX,
    CONTROLLER_HEX,
    ROTOR_HEX,
    ZOOM_SECONDS,
    stop_label,
    stop_time,
)
from rpfc.report.templating import Markup, render
from rpfc.sim.result import FlightResult

__all__ = ["MAX_POINTS", "plotly_div", "plotly_head", "thin", "time_series_html"]

FloatArray = NDArray[np.float64]

#: At most this many points per curve on the page (evenly thinned; the data files keep all).
MAX_POINTS = 4000
_DASH = ("solid", "dash", "dashdot", "dot")


#: Plotly.animate rejects its promise with ``undefined`` when a newer animation (the pause
#: button, the slider) interrupts it, and its own buttons leave that rejection unhandled:
#: an "Uncaught (in promise) undefined" in the console at every pause. Only that rejection
#: is marked handled; any other still reaches the console.
# Markup: a constant script of this package
_INTERRUPTED_ANIMATION = Markup(
    "<script>window.addEventListener('unhandledrejection',function(e){"
    "if(e.reason===undefined){e.preventDefault();}});</script>"
)


def plotly_head() -> Markup:
    """The ``<head>`` of an interactive page: the Plotly library (about 4.5 MB), written
    once per folder beside the page by :func:`rpfc.report.html.write_report` and loaded by
    a ``<script src>``."""
    from rpfc.report.html import PLOTLY_MARKER

    return Markup(PLOTLY_MARKER) + _INTERRUPTED_ANIMATION  # Markup: constants


def thin(n: int, max_points: int = MAX_POINTS) -> NDArray[np.int64]:
    """Indices of at most ``max_points`` evenly spread samples of ``n``, the last kept."""
    step = max(1, math.ceil(n / max_points))
    idx = np.arange(0, n, step, dtype=np.int64)
    if n and idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def plotly_div(
    fig: Any,
    div_id: str,
    height: int,
    top: int = 50,
    frames: list[dict[str, Any]] | None = None,
    *,
    lazy: bool = False,
    what: str = "3-D view",
) -> Markup:
    """A Plotly figure as an HTML fragment (no library: :func:`plotly_head` has it);
    ``top`` is the top margin, px (room for the title). ``frames``: animation frames as
    plain dicts, serialised as given (not validated; the figure itself is). ``lazy``: the
    figure is drawn only when scrolled into view, or when its button is pressed (the
    page's script, ``templates/ready.html.j2``): a WebGL 3-D view costs seconds to draw;
    ``what`` names the figure on that button.
    """
    import plotly.io as pio

    fig.update_layout(height=height, margin={"l": 60, "r": 20, "t": top, "b": 40})
    if lazy:
        from plotly.io.json import to_json_plotly

        whole = fig.to_dict()
        if frames is not None:
            whole["frames"] = frames
        # Markup: Plotly's own JSON of the figure (it escapes "<" and "/")
        figure = Markup(to_json_plotly(whole))
        return render("lazy_plot.html.j2", div_id=div_id, height=height, spec=figure, what=what)
    spec: Any = fig
    if frames is not None:
        spec = fig.to_dict()
        spec["frames"] = frames
    # Markup: Plotly's own output (its JSON escapes "<", so no text in it closes the script)
    return Markup(
        pio.to_html(
            spec,
            full_html=False,
            include_plotlyjs=False,
            div_id=div_id,
            config={"responsive": True, "displaylogo": False},
            auto_play=False,
            validate=frames is None,
        )
    )


def _zoom_buttons(end: float) -> list[dict[str, Any]]:
    return [
        {
            "type": "buttons",
            "direction": "left",
            "x": 0.0,
            "y": 1.08,
            "xanchor": "left",
            "yanchor": "bottom",
            "buttons": [
                {
                    "label": f"first {ZOOM_SECONDS:g} s",
                    "method": "relayout",
                    "args": [{"xaxis.range": [0.0, min(ZOOM_SECONDS, end)]}],
                },
                {
                    "label": "whole flight",
                    "method": "relayout",
                    "args": [{"xaxis.autorange": True}],
                },
            ],
        }
    ]


def _cursor() -> dict[str, Any]:
    """The time cursor (shape 0) the replay moves."""
    return {
        "type": "line",
        "xref": "x",
        "yref": "paper",
        "x0": 0.0,
        "x1": 0.0,
        "y0": 0.0,
        "y1": 1.0,
        "line": {"color": "rgba(0,0,0,0.45)", "width": 1},
    }


def time_series_html(
    flights: Mapping[str, FlightResult],
    div_id: str = "series-1",
    max_points: int = MAX_POINTS,
    *,
    lazy: bool = False,
) -> Markup:
    """Zoomable time series of one flight, or of several flights overlaid (a comparison).

    Parameters
    ----------
    flights : mapping
        ``{label: FlightResult}``; one entry gives the single-flight view.
    div_id : str
        Id of the plot's ``<div>``.
    max_points : int
        At most this many points per curve (evenly thinned; shown as 32-bit floats).
    lazy : bool
        Drawn only when scrolled into view (:func:`plotly_div`): for a page of many flights.

    Returns
    -------
    markupsafe.Markup
        An HTML fragment (a ``<div>`` and its script; needs :func:`plotly_head`).

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> r = rpfc.simulate(rpfc.paper_scenario("rpfc", 2).replace(
    ...     simulation=SimulationSettings(duration=0.5)))
    >>> frag = time_series_html({"rpfc": r})
    >>> 'id="series-1"' in frag, "first 3 s" in frag
    (True, True)
    """
    from plotly.subplots import make_subplots

    items = list(flights.items())
    if not items:
        raise ValueError("flights is empty: give {label: FlightResult}")
    single = len(items) == 1
    end = max(float(r.scenario.simulation.duration) for _, r in items)
    titles: tuple[str, ...]
    if single:
        titles = ("position (NED, z down), m", "attitude, deg", "rotor speed, rad/s")
    else:
        titles = (
            "x, m",
            "y, m",
            "z (NED, down), m",
            "Φ, deg",
            "Θ, deg",
            "Ψ, deg",
            *(f"Ω{i}, rad/s" for i in range(1, 5)),
        )
    fig = make_subplots(
        rows=len(titles),
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.03 if single else 0.02,
        subplot_titles=titles,
    )
    if single:
        _single_series(fig, items[0][1], max_points)
    else:
        _overlaid_series(fig, items, max_points)
    fig.update_xaxes(title_text="time, s", row=len(titles), col=1)
    fig.update_layout(
        updatemenus=_zoom_buttons(end),
        shapes=[_cursor()],
        legend={"orientation": "h", "y": -0.04 if single else -0.02},
        hovermode="x unified",
    )
    for j, (label, r) in enumerate(items):
        if not r.flown:  # one dotted line through every panel, named once at the top
            fig.add_shape(
                type="line",
                xref="x",
                yref="paper",
                x0=stop_time(r),
                x1=stop_time(r),
                y0=0.0,
                y1=1.0,
                line={"color": "#595959", "dash": "dot", "width": 1.5},
            )
            fig.add_annotation(
                x=stop_time(r),
                xref="x",
                yref="paper",
                y=1.0 + 0.025 * (j + 1),
                text=f"{label.upper()} {stop_label(r)}",
                showarrow=False,
                xanchor="right",
                font={"size": 11, "color": "#b00020"},
            )
    return plotly_div(fig, div_id, 820 if single else 1900, lazy=lazy, what="time series")


def _f32(values: Any) -> NDArray[np.float32]:
    """Values for the page as 32-bit floats: half the bytes, 7 digits (the data files keep
    the 64-bit samples)."""
    return np.asarray(values, dtype=np.float32)


def _single_series(fig: Any, r: FlightResult, max_points: int = MAX_POINTS) -> None:
    import plotly.graph_objects as go

    idx = thin(int(r.t.size), max_points)
    t = _f32(r.t[idx])
    n = r.t.size
    blocks = (
        (1, ("x", "y", "z"), r.position_command[:n], r.position),
        (2, ("Φ", "Θ", "Ψ"), np.degrees(r.attitude_command[:n]), np.degrees(r.attitude)),
    )
    for row, names, cmd, out in blocks:
        for i, name in enumerate(names):
            color = AXIS_HEX[i]
            fig.add_trace(
                go.Scatter(
                    x=t, y=_f32(out[idx, i]), name=name, legendgroup=name, line={"color": color}
                ),
                row=row,
                col=1,
            )
            fig.add_trace(
                go.Scatter(
                    x=t,
                    y=_f32(cmd[idx, i]),
                    name=f"{name} command",
                    legendgroup=name,
                    line={"color": color, "dash": "dash", "width": 1},
                ),
                row=row,
                col=1,
            )
    for i in range(4):
        fig.add_trace(
            go.Scatter(
                x=t,
                y=_f32(r.rotor_speed[idx, i]),
                name=f"Ω{i + 1}",
                line={"color": ROTOR_HEX[i], "dash": _DASH[i]},
            ),
            row=3,
            col=1,
        )


def _overlaid_series(
    fig: Any, items: Sequence[tuple[str, FlightResult]], max_points: int = MAX_POINTS
) -> None:
    import plotly.graph_objects as go

    for j, (label, r) in enumerate(items):
        idx = thin(int(r.t.size), max_points)
        t = _f32(r.t[idx])
        color = CONTROLLER_HEX.get(label, AXIS_HEX[j % 3])
        columns = [
            *(r.position[idx, i] for i in range(3)),
            *(np.degrees(r.attitude[idx, i]) for i in range(3)),
            *(r.rotor_speed[idx, i] for i in range(4)),
        ]
        for row, y in enumerate(columns, start=1):
            fig.add_trace(
                go.Scatter(
                    x=t,
                    y=_f32(y),
                    name=label.upper(),
                    legendgroup=label,
                    showlegend=row == 1,
                    line={"color": color, "width": 1.2},
                ),
                row=row,
                col=1,
            )
    first = items[0][1]
    idx = thin(int(first.t.size))
    for i in range(3):
        fig.add_trace(
            go.Scatter(
                x=first.t[idx],
                y=first.position_command[idx, i],
                name="command",
                legendgroup="command",
                showlegend=i == 0,
                line={"color": "black", "dash": "dash", "width": 1},
            ),
            row=i + 1,
            col=1,
        )
