"""Figures of one flight: time series with a zoom on the first seconds, and the 3-D path.

Positions are plotted in the inertial NED frame as recorded (z down, so the paper's
command ``z_c = -2 m`` is 2 m *above* the start); the 3-D trajectory plots ``-z`` as
altitude and says so on its axis. Attitudes are in degrees, rotor speeds in rad/s.
Colours follow :mod:`rpfc.report.figstyle`: one colour per axis, commands dashed.

Every function builds on :class:`matplotlib.figure.Figure` directly, without pyplot, so
no backend is selected or needed and nothing is ever shown; save with :func:`save_figure`.

A flight that stopped early (status other than ``ok``) has fewer samples than its
scenario asks for. It is plotted over what was flown (plus 10 %), with a dotted grey
vertical line at the stop time (a cross in 3-D) labelled with the status and the time
as ``rpfc simulate`` prints it; titles give the status, the stop time and the duration.

Line order, for code that reads the figures back (the tests do): in a position or
attitude axes the three commands come first (x, y, z or Phi, Theta, Psi), then the three
outputs, then the stop line if the flight diverged; a rotor axes holds Omega_1..Omega_4,
then the stop line.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure
from matplotlib.lines import Line2D
from mpl_toolkits.mplot3d.axes3d import Axes3D
from numpy.typing import NDArray

from rpfc.io import atomic_path, figure_format
from rpfc.report.figstyle import (
    COMMAND_STYLE,
    OUTPUT_STYLE,
    ROTOR_COLORS,
    ROTOR_LINESTYLES,
    STOP_STYLE,
    ZOOM_SECONDS,
    command_style,
    output_style,
    status_suffix,
    stop_label,
    stop_time,
)
from rpfc.sim.result import FlightResult

__all__ = ["plot_flight", "plot_trajectory", "save_figure"]

FloatArray = NDArray[np.float64]

POSITION_NAMES = ("x", "y", "z")
ATTITUDE_NAMES = (r"$\Phi$", r"$\Theta$", r"$\Psi$")
ROTOR_NAMES = tuple(rf"$\Omega_{i}$" for i in range(1, 5))


def root_figure(ax: Axes) -> Figure:
    """The top figure holding ``ax`` (through subfigures)."""
    fig = ax.figure
    while isinstance(fig, SubFigure):
        fig = fig.figure
    assert isinstance(fig, Figure)
    return fig


def mark_stop(ax: Axes, result: FlightResult) -> Line2D | None:
    """Vertical line at the stop time of a diverged flight; None for a whole flight."""
    if result.flown:
        return None
    return ax.axvline(stop_time(result), label=stop_label(result), **STOP_STYLE)


def time_span(ax: Axes, result: FlightResult, zoom: float | None = None) -> None:
    """The scenario's whole duration (or the first ``zoom`` s); a stopped flight is
    zoomed to what was flown."""
    duration = result.scenario.simulation.duration
    stop = stop_time(result)
    end = duration if result.flown or stop <= 0.0 else min(duration, 1.1 * stop)
    ax.set_xlim(0.0, end if zoom is None else min(end, zoom))
    ax.grid(True, linewidth=0.4, alpha=0.5)


def tracking_legend(names: Sequence[str]) -> tuple[list[Line2D], list[str]]:
    """Legend entries: one per axis colour, and one saying dashed = command."""
    handles = [Line2D([], [], **output_style(i)) for i in range(len(names))]
    handles.append(Line2D([], [], color="0.3", **COMMAND_STYLE))
    return handles, [*names, "command (dashed)"]


def draw_tracking(
    ax: Axes,
    result: FlightResult,
    command: FloatArray,
    output: FloatArray,
    names: Sequence[str],
    ylabel: str,
    *,
    legend: bool = True,
    zoom: float | None = None,
) -> None:
    """Three commands (dashed), three outputs (solid), one colour per axis, the stop line."""
    t = result.t
    n = int(t.size)
    for i, name in enumerate(names):
        ax.plot(t, command[:n, i], label=f"{name} command", **command_style(i))
    for i, name in enumerate(names):
        ax.plot(t, output[:n, i], label=name, **output_style(i))
    stop = mark_stop(ax, result)
    time_span(ax, result, zoom)
    ax.set_ylabel(ylabel)
    if zoom is not None:
        _fit_y(ax, t, np.hstack([command[:n], output[:n]]), zoom)
    if legend or (stop is not None and zoom is None):
        handles, labels = tracking_legend(names) if legend else ([], [])
        if stop is not None:
            handles.append(stop)
            labels.append(stop_label(result))
        ax.legend(handles, labels, loc="best", fontsize=8, ncols=2 if legend else 1)


def _fit_y(ax: Axes, t: FloatArray, Y: FloatArray, zoom: float) -> None:
    """Y-limits that fit the data shown in the first ``zoom`` s."""
    sel = Y[t <= zoom]
    sel = sel[np.isfinite(sel)]
    if sel.size:
        lo, hi = float(sel.min()), float(sel.max())
        pad = 0.05 * (hi - lo) if hi > lo else 0.5
        ax.set_ylim(lo - pad, hi + pad)


def draw_position(
    ax: Axes, result: FlightResult, *, legend: bool = True, zoom: float | None = None
) -> None:
    """x, y, z against time (NED, m)."""
    draw_tracking(
        ax,
        result,
        result.position_command,
        result.position,
        POSITION_NAMES,
        "position (NED, z down), m",
        legend=legend,
        zoom=zoom,
    )


def draw_attitude(
    ax: Axes, result: FlightResult, *, legend: bool = True, zoom: float | None = None
) -> None:
    """Phi, Theta, Psi against time, deg."""
    draw_tracking(
        ax,
        result,
        np.degrees(result.attitude_command),
        np.degrees(result.attitude),
        ATTITUDE_NAMES,
        "attitude, deg",
        legend=legend,
        zoom=zoom,
    )


def draw_rotors(
    ax: Axes, result: FlightResult, *, legend: bool = True, zoom: float | None = None
) -> None:
    """Omega_1..Omega_4 against time, rad/s."""
    styles = zip(ROTOR_NAMES, ROTOR_COLORS, ROTOR_LINESTYLES, strict=True)
    for i, (name, color, dash) in enumerate(styles):
        ax.plot(
            result.t,
            result.rotor_speed[:, i],
            color=color,
            linestyle=dash,
            linewidth=1.3,
            label=name,
        )
    stop = mark_stop(ax, result)
    time_span(ax, result, zoom)
    if zoom is not None:
        _fit_y(ax, result.t, result.rotor_speed, zoom)
    ax.set_ylabel("rotor speed, rad/s")
    if legend or (stop is not None and zoom is None):
        handles = list(ax.lines) if legend else ([stop] if stop is not None else [])
        ax.legend(
            handles,
            [str(h.get_label()) for h in handles],
            loc="best",
            fontsize=8,
            ncols=2 if legend else 1,
        )


def plot_flight(result: FlightResult, fig: Figure | None = None) -> Figure:
    """Plot one flight: position, attitude and rotor speeds, whole and zoomed on the start.

    Parameters
    ----------
    result : FlightResult
        The flight (a diverged, truncated one too).
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into; a new 11 x 9 in figure if None.

    Returns
    -------
    matplotlib.figure.Figure
        Three rows sharing the time axis: position x, y, z (NED, m), attitude Phi, Theta,
        Psi (deg), rotor speeds Omega_1..Omega_4 (rad/s). ``fig.axes[:3]`` show the whole
        flight; ``fig.axes[3:]`` the same curves over the first
        :data:`~rpfc.report.figstyle.ZOOM_SECONDS` s, where the transients are. One
        colour per axis, commands dashed. The title holds the scenario name and the status.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> sc = rpfc.paper_scenario("pfc", 1).replace(simulation=SimulationSettings(duration=1.0))
    >>> fig = plot_flight(rpfc.simulate(sc))
    >>> [len(ax.lines) for ax in fig.axes]
    [6, 6, 4, 6, 6, 4]
    >>> fig.get_suptitle()
    'paper-pfc-condition1 — ok'
    """
    if fig is None:
        fig = Figure(figsize=(11.0, 9.0), layout="constrained")
    grid = fig.add_gridspec(3, 2, width_ratios=(3.0, 1.2))
    main = [fig.add_subplot(grid[0, 0])]
    main += [fig.add_subplot(grid[r, 0], sharex=main[0]) for r in (1, 2)]
    zoom = [fig.add_subplot(grid[0, 1])]
    zoom += [fig.add_subplot(grid[r, 1], sharex=zoom[0]) for r in (1, 2)]
    for draw, ax, zax in zip((draw_position, draw_attitude, draw_rotors), main, zoom, strict=True):
        draw(ax, result)
        draw(zax, result, legend=False, zoom=ZOOM_SECONDS)
        zax.set_ylabel("")
    zoom[0].set_title(f"first {ZOOM_SECONDS:g} s", loc="left", fontsize=10)
    main[-1].set_xlabel("time, s")
    zoom[-1].set_xlabel("time, s")
    fig.suptitle(f"{result.scenario.name}{status_suffix(result) or ' — ok'}", parse_math=False)
    return fig


def plot_trajectory(result: FlightResult, ax: Axes3D | None = None) -> Figure:
    """Plot the 3-D path of one flight: command dashed black, output solid red.

    The vertical axis is ``-z`` (altitude, up), since the inertial frame is NED.

    Parameters
    ----------
    result : FlightResult
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D, optional
        A 3-D axes (``projection="3d"``) to draw into; a new figure if None.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding the axes. The axes has two lines (command, output) whose data
        are ``(x, y, -z)``; a diverged flight adds a cross at its last sample.

    Raises
    ------
    ValueError
        If ``ax`` is not a 3-D axes.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> sc = rpfc.paper_scenario("pfc", 1).replace(simulation=SimulationSettings(duration=1.0))
    >>> fig = plot_trajectory(rpfc.simulate(sc))
    >>> ax = fig.axes[0]
    >>> len(ax.lines), ax.get_zlabel()
    (2, '-z (up), m')
    """
    if ax is None:
        fig = Figure(figsize=(6.0, 5.0), layout="constrained")
        ax = fig.add_subplot(projection="3d")
    if not isinstance(ax, Axes3D):
        raise ValueError("ax must be a 3-D axes: create it with add_subplot(projection='3d')")
    n = int(result.t.size)
    c, p = result.position_command[:n], result.position
    ax.plot(c[:, 0], c[:, 1], -c[:, 2], label="command", color="black", **COMMAND_STYLE)
    ax.plot(p[:, 0], p[:, 1], -p[:, 2], label="output", color="tab:red", **OUTPUT_STYLE)
    if not result.flown:
        ax.scatter(
            [p[-1, 0]],
            [p[-1, 1]],
            [-p[-1, 2]],
            marker="x",
            s=40,
            color=str(STOP_STYLE["color"]),
            label=stop_label(result),
        )
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    ax.set_zlabel("-z (up), m")
    ax.legend(loc="upper left", fontsize=8)
    return root_figure(ax)


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 120) -> Path:
    """Write ``fig`` at ``path`` atomically (whole or not at all), in the format its
    suffix names (:func:`rpfc.io.figure_format`: PNG, PDF, SVG, ...; PNG without one).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or path-like
        Target file; parent folders are created. A suffix that is not a figure format is
        refused (:class:`~rpfc.errors.ScenarioError`) before anything is written.
    dpi : int, optional
        Resolution, dots per inch.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> fig = Figure(figsize=(2, 1))
    >>> p = save_figure(fig, pathlib.Path(tempfile.mkdtemp()) / "empty.png", dpi=50)
    >>> p.read_bytes()[:4]
    b'\\x89PNG'
    """
    fmt = figure_format(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi)
    return Path(path)
