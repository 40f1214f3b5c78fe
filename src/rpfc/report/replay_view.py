"""The 3-D replay of flights for the HTML page (Plotly; see :mod:`rpfc.report.interactive`).

The 3-D path (altitude ``-z`` up) with the vehicle drawn with its arms and rotors at its
attitude (:mod:`rpfc.report.replay`), the commanded position beside it, a time slider and
play / pause buttons (Plotly frames). Moving the slider or playing also moves the time
cursor of the page's time series (:func:`sync_script`). A replay is drawn when it is
scrolled into view (or its button pressed): a WebGL view costs seconds, and a page of six
flights drew all six before it was shown. The replay's ``<div>`` is
``replay-N``; the vehicle trace is named ``vehicle`` (``KIND vehicle`` in a comparison).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.report.figstyle import AXIS_HEX, CONTROLLER_HEX, stop_label
from rpfc.report.interactive import MAX_POINTS, plotly_div, thin
from rpfc.report.replay import round_frame_indices, vehicle_scale, vehicle_segments
from rpfc.report.templating import Markup, render
from rpfc.sim.result import FlightResult

__all__ = ["replay_html", "sync_script"]

FloatArray = NDArray[np.float64]


def _vehicle_xyz(arms: FloatArray, discs: FloatArray) -> tuple[list[Any], list[Any], list[Any]]:
    """Arms and discs as one polyline with gaps (None), plot coordinates."""
    xs: list[Any] = []
    ys: list[Any] = []
    zs: list[Any] = []
    for seg in (*arms, *discs):
        seg = np.round(seg, 4)  # 0.1 mm: keeps the frames small
        xs += [*seg[:, 0].tolist(), None]
        ys += [*seg[:, 1].tolist(), None]
        zs += [*seg[:, 2].tolist(), None]
    return xs, ys, zs


def _frame_traces(r: FlightResult, i: int, arm: float) -> list[dict[str, Any]]:
    """The moving traces of one flight at sample i: vehicle, commanded position, error."""
    arms, discs = vehicle_segments(r.position[i], r.attitude[i], arm)
    vx, vy, vz = _vehicle_xyz(arms, discs)
    p = r.position[i]
    c = r.position_command[i]
    return [
        {"type": "scatter3d", "x": vx, "y": vy, "z": vz},
        {"type": "scatter3d", "x": [float(c[0])], "y": [float(c[1])], "z": [float(-c[2])]},
        {
            "type": "scatter3d",
            "x": [float(p[0]), float(c[0])],
            "y": [float(p[1]), float(c[1])],
            "z": [float(-p[2]), float(-c[2])],
        },
    ]


def replay_html(
    flights: Mapping[str, FlightResult],
    div_id: str = "replay-1",
    max_frames: int = 201,
    max_points: int = MAX_POINTS,
) -> Markup:
    """The 3-D replay: paths, the vehicle at its attitude, the command, slider and play.

    Parameters
    ----------
    flights : mapping
        ``{label: FlightResult}``; each flight gets its path and its vehicle, driven by
        one shared slider (the frames of the first flight's time grid).
    div_id : str
        Id of the plot's ``<div>``.
    max_frames : int
        At most this many replay frames (at multiples of a round step, and the end;
        :func:`~rpfc.report.replay.round_frame_indices`).
    max_points : int
        At most this many points per path.

    Returns
    -------
    str
        An HTML fragment (needs :func:`plotly_head`).

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> r = rpfc.simulate(rpfc.paper_scenario("rpfc", 2).replace(
    ...     simulation=SimulationSettings(duration=0.5)))
    >>> frag = replay_html({"rpfc": r}, max_frames=6)
    >>> frag.count('"name":"0.'), "play" in frag
    (6, True)
    """
    import plotly.graph_objects as go

    items = list(flights.items())
    if not items:
        raise ValueError("flights is empty: give {label: FlightResult}")
    lead = items[0][1]
    frames_at = lead.t[round_frame_indices(lead, max_frames)]
    scale = max(vehicle_scale(r) for _, r in items)
    fig = go.Figure()
    moving: list[int] = []
    single = len(items) == 1
    idx0 = thin(int(lead.t.size), max_points)
    c = lead.position_command[: lead.t.size]
    fig.add_trace(
        go.Scatter3d(
            x=c[idx0, 0],
            y=c[idx0, 1],
            z=-c[idx0, 2],
            mode="lines",
            name="command path",
            line={"color": "black", "dash": "dash", "width": 2},
        )
    )
    starts: list[int] = []
    for j, (label, r) in enumerate(items):
        color = "#d62728" if single else CONTROLLER_HEX.get(label, AXIS_HEX[j % 3])
        idx = thin(int(r.t.size), max_points)
        p = r.position
        fig.add_trace(
            go.Scatter3d(
                x=p[idx, 0],
                y=p[idx, 1],
                z=-p[idx, 2],
                mode="lines",
                name=f"{label.upper()} path" + ("" if r.flown else f" ({stop_label(r)})"),
                line={"color": color, "width": 3},
                opacity=0.8,
            )
        )
        arm = float(r.scenario.vehicle.arm_length) * scale
        first = _frame_traces(r, 0, arm)
        starts.append(len(fig.data))
        fig.add_trace(
            go.Scatter3d(
                **{k: first[0][k] for k in "xyz"},
                mode="lines",
                name="vehicle" if single else f"{label.upper()} vehicle",
                line={"color": "#222222" if single else color, "width": 6},
            )
        )
        fig.add_trace(
            go.Scatter3d(
                **{k: first[1][k] for k in "xyz"},
                mode="markers",
                name="commanded position" if single else f"{label.upper()} command",
                marker={"symbol": "x", "size": 5, "color": "black"},
                showlegend=j == 0,
            )
        )
        fig.add_trace(
            go.Scatter3d(
                **{k: first[2][k] for k in "xyz"},
                mode="lines",
                name="error to the command",
                line={"color": "#7f7f7f", "width": 2},
                showlegend=j == 0,
            )
        )
        moving += [starts[-1], starts[-1] + 1, starts[-1] + 2]
    frames: list[dict[str, Any]] = []
    steps: list[dict[str, Any]] = []
    spacing = float(frames_at[1] - frames_at[0]) if frames_at.size > 1 else 1.0
    digits = _decimals(spacing)  # the round step's labels: 0.0, 0.5, 1.0, ...
    end_digits = _decimals(float(lead.scenario.simulation.dt))
    per_line = 2  # controllers per title line: six stay readable beside the toolbar
    for t in frames_at:
        data: list[dict[str, Any]] = []
        parts = []
        for label, r in items:
            i = min(int(np.searchsorted(r.t, t, side="right")) - 1, r.t.size - 1)
            i = max(i, 0)
            arm = float(r.scenario.vehicle.arm_length) * scale
            data += _frame_traces(r, i, arm)
            att = np.degrees(r.attitude[i])
            parts.append(
                f"{label.upper()}: Φ {att[0]:+.1f}°, Θ {att[1]:+.1f}°, Ψ {att[2]:+.1f}°"
                + ("" if r.flown or t <= r.t[-1] else " (stopped)")
            )
        name = f"{t:.2f}"
        rows = ["; ".join(parts[i : i + per_line]) for i in range(0, len(parts), per_line)]
        title = "<br>".join([f"t = {name} s", *rows])
        frames.append(
            {"name": name, "data": data, "traces": moving, "layout": {"title": {"text": title}}}
        )
        label = f"{t:.{digits}f}"
        if steps and label == steps[-1]["label"]:  # the end, just after a round time
            label = f"{t:.{end_digits}f}"
        steps.append(
            {
                "label": label,
                "method": "animate",
                "args": [
                    [name],
                    {
                        "mode": "immediate",
                        "frame": {"duration": 0, "redraw": True},
                        "transition": {"duration": 0},
                    },
                ],
            }
        )
    ranges = _scene_ranges(items, scale)
    fig.update_layout(
        title={
            "text": frames[0]["layout"]["title"]["text"] if frames else "",
            "x": 0.0,
            "xref": "paper",
            "xanchor": "left",
            "y": 1.0,
            "yref": "container",
            "yanchor": "top",
            "pad": {"t": 8},
            "font": {"size": 13},
        },
        scene={
            "xaxis": {"title": {"text": "x, m"}, "range": ranges[0]},
            "yaxis": {"title": {"text": "y, m"}, "range": ranges[1]},
            "zaxis": {"title": {"text": "-z (up), m"}, "range": ranges[2]},
            "aspectmode": "cube",
        },
        legend={"x": 0.0, "y": 1.0},
        updatemenus=[
            {
                "type": "buttons",
                "direction": "left",
                "x": 0.0,
                "y": 0.0,
                "xanchor": "left",
                "yanchor": "top",
                "pad": {"t": 45},
                "buttons": [
                    {
                        "label": "▶ play",
                        "method": "animate",
                        "args": [
                            None,
                            {
                                "frame": {"duration": 60, "redraw": True},
                                "fromcurrent": True,
                                "transition": {"duration": 0},
                            },
                        ],
                    },
                    {
                        "label": "❚❚ pause",
                        "method": "animate",
                        "args": [
                            [None],
                            {
                                "mode": "immediate",
                                "frame": {"duration": 0, "redraw": False},
                                "transition": {"duration": 0},
                            },
                        ],
                    },
                ],
            }
        ],
        sliders=[
            {
                "active": 0,
                "x": 0.18,
                "len": 0.82,
                "y": 0.0,
                "yanchor": "top",
                "pad": {"t": 30},
                "currentvalue": {"prefix": "t = ", "suffix": " s"},
                "steps": steps,
            }
        ],
        annotations=[
            {
                "text": "vehicle drawn to scale"
                if scale == 1.0
                else f"vehicle drawn {scale:.3g}x its size",
                "showarrow": False,
                "xref": "paper",
                "yref": "paper",
                "x": 1.0,
                "y": 1.0,
                "xanchor": "right",
                "font": {"size": 11, "color": "#555555"},
            }
        ],
    )
    lines = 1 + -(-len(items) // per_line)
    # the frames are plain dicts of the shapes above, attached unvalidated: plotly's
    # validation of ~200 frames (and its copy of them) took most of a page's time
    height, top = 700 + 18 * (lines - 2), 18 * lines + 30
    return plotly_div(fig, div_id, height, top=top, frames=frames, lazy=True)


def _decimals(step: float) -> int:
    """Decimals (at least 1) that show multiples of ``step`` exactly: 0.5 -> 1, 0.25 -> 2.

    >>> _decimals(0.5), _decimals(0.25), _decimals(5.0), _decimals(0.01)
    (1, 2, 1, 2)
    """
    for d in range(1, 7):
        if abs(round(step, d) - step) < 1e-9:
            return d
    return 6


def _scene_ranges(items: Sequence[tuple[str, FlightResult]], scale: float) -> list[list[float]]:
    pts = []
    for _, r in items:
        pts += [r.position, r.position_command[: r.t.size]]
        arm = float(r.scenario.vehicle.arm_length) * scale
    allp = np.vstack(pts)
    allp = allp[np.all(np.isfinite(allp), axis=1)] * np.array([1.0, 1.0, -1.0])
    pad = 1.5 * arm
    lo, hi = allp.min(axis=0) - pad, allp.max(axis=0) + pad
    return [[float(a), float(b)] for a, b in zip(lo, hi, strict=True)]


def sync_script(replay_id: str, series_id: str) -> Markup:
    """A script that moves the time series' cursor (shape 0) with the replay's frame
    (``templates/sync.html.j2``; the ids reach the script through ``tojson``).

    Examples
    --------
    >>> '"replay-1"' in sync_script("replay-1", "series-1")
    True
    """
    return render("sync.html.j2", replay_id=replay_id, series_id=series_id)
