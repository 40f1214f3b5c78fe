"""Figures of flights: one flight, its 3-D path, and the paper's Figures 5-8.

Conventions (the paper's, §4): commands are black dashed lines, outputs red solid lines.
Positions are plotted in the inertial NED frame as recorded (z down, so the paper's
command ``z_c = -2 m`` is 2 m *above* the start); the 3-D trajectory plots ``-z`` as
altitude and says so on its axis. Attitudes are in degrees, rotor speeds in rad/s.

Every function builds on :class:`matplotlib.figure.Figure` directly, without pyplot, so
no backend is selected or needed and nothing is ever shown; save with :func:`save_figure`.

A flight that stopped early (status other than ``ok``) has fewer samples than its
scenario asks for. It is plotted over what was flown (plus 10 %), with a dotted grey
vertical line at the stop time (a cross in 3-D) labelled with the status; titles give
the status, the stop time and the scenario's duration.

Line order, for code that reads the figures back (the tests do): in a position or
attitude axes the three commands come first (x, y, z or Phi, Theta, Psi), then the three
outputs, then the stop line if the flight diverged; a rotor axes holds Omega_1..Omega_4,
then the stop line.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure
from matplotlib.lines import Line2D
from mpl_toolkits.mplot3d.axes3d import Axes3D
from numpy.typing import NDArray

from rpfc.io import atomic_path
from rpfc.sim.result import FlightResult

__all__ = [
    "COMMAND_STYLE",
    "OUTPUT_STYLE",
    "ROTOR_COLORS",
    "ROTOR_LINESTYLES",
    "figure_condition",
    "figure_rotors",
    "plot_flight",
    "plot_trajectory",
    "save_figure",
]

FloatArray = NDArray[np.float64]

#: Command lines: black dashed (the paper's Figures 5-7).
COMMAND_STYLE: dict[str, Any] = {"color": "black", "linestyle": "--", "linewidth": 1.0, "zorder": 3}
#: Output (response) lines: red solid.
OUTPUT_STYLE: dict[str, Any] = {"color": "tab:red", "linestyle": "-", "linewidth": 1.4, "zorder": 2}
#: One colour per rotor, Omega_1..Omega_4.
ROTOR_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
#: One dash pattern per rotor, so rotors flying at the same speed stay visible.
ROTOR_LINESTYLES: tuple[Literal["-", "--", "-.", ":"], ...] = ("-", "--", "-.", ":")
_STOP_STYLE: dict[str, Any] = {"color": "0.35", "linestyle": ":", "linewidth": 1.5}

_POSITION_NAMES = ("x", "y", "z")
_ATTITUDE_NAMES = (r"$\Phi$", r"$\Theta$", r"$\Psi$")
_ROTOR_NAMES = tuple(rf"$\Omega_{i}$" for i in range(1, 5))
_LETTERS = "abcdefghijklmnopqrstuvwxyz"


# ----------------------------------------------------------------------------- helpers


def _root_figure(ax: Axes) -> Figure:
    fig = ax.figure
    while isinstance(fig, SubFigure):
        fig = fig.figure
    assert isinstance(fig, Figure)
    return fig


def _samples(result: FlightResult) -> int:
    """Recorded samples (the commands are sliced to it in case they were kept longer)."""
    return int(result.t.size)


def _stop_label(result: FlightResult) -> str:
    return f"stopped: {result.status.value} (t = {result.t[-1]:.2f} s)"


def _status_suffix(result: FlightResult) -> str:
    """Empty for a whole flight, else " — <status> at t = <stop> of <duration> s"."""
    if result.ok:
        return ""
    return (
        f" — {result.status.value} at t = {result.t[-1]:.2f} "
        f"of {result.scenario.simulation.duration:g} s"
    )


def _mark_stop(ax: Axes, result: FlightResult) -> Line2D | None:
    """Vertical line at the stop time of a diverged flight; None for a whole flight."""
    if result.ok:
        return None
    return ax.axvline(float(result.t[-1]), label=_stop_label(result), **_STOP_STYLE)


def _time_span(ax: Axes, result: FlightResult) -> None:
    """The scenario's whole duration; a stopped flight is zoomed to what was flown."""
    duration = result.scenario.simulation.duration
    stop = float(result.t[-1]) if result.t.size else 0.0
    ax.set_xlim(0.0, duration if result.ok or stop <= 0.0 else min(duration, 1.1 * stop))
    ax.grid(True, linewidth=0.4, alpha=0.5)


def _label_curves(ax: Axes, t: FloatArray, Y: FloatArray, names: Sequence[str]) -> None:
    """Name each curve inline, where it is farthest from the others (no legend needed)."""
    n = t.size
    if n == 0:
        return
    lo, hi = int(0.05 * n), max(int(0.95 * n), int(0.05 * n) + 1)
    span = float(np.ptp(Y)) if Y.size else 0.0
    offset = 0.04 * span if span > 0 else 0.05
    for j, name in enumerate(names):
        others = [i for i in range(Y.shape[1]) if i != j]
        if others:
            gap = np.min(np.abs(Y[lo:hi, others] - Y[lo:hi, [j]]), axis=1)
            k = lo + int(np.argmax(gap))
            above = bool(np.all(Y[k, others] <= Y[k, j]))
        else:
            k, above = n // 2, True
        y = float(Y[k, j]) + (offset if above else -offset)
        ax.annotate(
            name,
            (float(t[k]), y),
            ha="center",
            va="bottom" if above else "top",
            fontsize=11,
            color="darkred",
            bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.7},
        )


def _draw_tracking(
    ax: Axes,
    result: FlightResult,
    command: FloatArray,
    output: FloatArray,
    names: Sequence[str],
    ylabel: str,
    *,
    legend: bool = True,
) -> None:
    """Three commands (dashed black), three outputs (solid red), the stop line, labels."""
    t = result.t
    n = _samples(result)
    cmd_lines = [
        ax.plot(t, command[:n, i], label=f"{name} command", **COMMAND_STYLE)[0]
        for i, name in enumerate(names)
    ]
    out_lines = [
        ax.plot(t, output[:n, i], label=name, **OUTPUT_STYLE)[0] for i, name in enumerate(names)
    ]
    stop = _mark_stop(ax, result)
    _label_curves(ax, t, np.asarray(output[:n], dtype=float), names)
    _time_span(ax, result)
    ax.set_ylabel(ylabel)
    if legend or stop is not None:
        handles: list[Line2D] = [cmd_lines[0], out_lines[0]] if legend else []
        labels = ["command", "output"] if legend else []
        if stop is not None:
            handles.append(stop)
            labels.append(_stop_label(result))
        ax.legend(handles, labels, loc="best", fontsize=8)


def _draw_position(ax: Axes, result: FlightResult, *, legend: bool = True) -> None:
    _draw_tracking(
        ax,
        result,
        result.position_command,
        result.position,
        _POSITION_NAMES,
        "position (NED, z down), m",
        legend=legend,
    )


def _draw_attitude(ax: Axes, result: FlightResult, *, legend: bool = True) -> None:
    _draw_tracking(
        ax,
        result,
        np.degrees(result.attitude_command),
        np.degrees(result.attitude),
        _ATTITUDE_NAMES,
        "attitude, deg",
        legend=legend,
    )


def _draw_rotors(ax: Axes, result: FlightResult, *, legend: bool = True) -> None:
    styles = zip(_ROTOR_NAMES, ROTOR_COLORS, ROTOR_LINESTYLES, strict=True)
    for i, (name, color, dash) in enumerate(styles):
        ax.plot(
            result.t,
            result.rotor_speed[:, i],
            color=color,
            linestyle=dash,
            linewidth=1.3,
            label=name,
        )
    stop = _mark_stop(ax, result)
    _time_span(ax, result)
    ax.set_ylabel("rotor speed, rad/s")
    if legend or stop is not None:
        handles = list(ax.lines) if legend else ([stop] if stop is not None else [])
        ax.legend(
            handles,
            [str(h.get_label()) for h in handles],
            loc="best",
            fontsize=8,
            ncols=2 if legend else 1,
        )


def _share_ylim(axes: Sequence[Axes]) -> None:
    lims = np.array([a.get_ylim() for a in axes])
    lo, hi = float(lims[:, 0].min()), float(lims[:, 1].max())
    for a in axes:
        a.set_ylim(lo, hi)


def _share_3d_limits(axes: Sequence[Axes3D]) -> None:
    for get, set_ in (("get_xlim", "set_xlim"), ("get_ylim", "set_ylim"), ("get_zlim", "set_zlim")):
        lims = np.array([getattr(a, get)() for a in axes])
        for a in axes:
            getattr(a, set_)(float(lims[:, 0].min()), float(lims[:, 1].max()))


def _check_pair(result: FlightResult, kind: str, condition: int, argument: str) -> None:
    actual = result.scenario.controller.kind
    if actual != kind:
        raise ValueError(
            f"{argument} must be a {kind.upper()} flight, got a {actual.upper()} "
            f"flight ({result.scenario.name!r})"
        )
    if result.scenario.condition is not None and result.scenario.condition != condition:
        raise ValueError(
            f"{argument} is a Condition {result.scenario.condition} flight "
            f"({result.scenario.name!r}), not Condition {condition}"
        )


# ----------------------------------------------------------------------------- public


def plot_flight(result: FlightResult, fig: Figure | None = None) -> Figure:
    """Plot one flight: position, attitude and rotor speeds against time.

    Parameters
    ----------
    result : FlightResult
        The flight (a diverged, truncated one too).
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into; a new 8 x 9 in figure if None.

    Returns
    -------
    matplotlib.figure.Figure
        Three axes sharing the time axis: position x, y, z (NED, m; commands black dashed,
        outputs red solid), attitude Phi, Theta, Psi (deg; same styles), rotor speeds
        Omega_1..Omega_4 (rad/s). The title holds the scenario name and the status.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> sc = rpfc.paper_scenario("pfc", 1).replace(simulation=SimulationSettings(duration=1.0))
    >>> fig = plot_flight(rpfc.simulate(sc))
    >>> [len(ax.lines) for ax in fig.axes]
    [6, 6, 4]
    >>> fig.get_suptitle()
    'paper-pfc-condition1 — ok'
    """
    if fig is None:
        fig = Figure(figsize=(8.0, 9.0), layout="constrained")
    ax_pos, ax_att, ax_rot = fig.subplots(3, 1, sharex=True)
    _draw_position(ax_pos, result)
    _draw_attitude(ax_att, result)
    _draw_rotors(ax_rot, result)
    ax_rot.set_xlabel("time, s")
    fig.suptitle(f"{result.scenario.name}{_status_suffix(result) or ' — ok'}")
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
    n = _samples(result)
    c, p = result.position_command[:n], result.position
    ax.plot(c[:, 0], c[:, 1], -c[:, 2], label="command", **COMMAND_STYLE)
    ax.plot(p[:, 0], p[:, 1], -p[:, 2], label="output", **OUTPUT_STYLE)
    if not result.ok:
        ax.scatter(
            [p[-1, 0]],
            [p[-1, 1]],
            [-p[-1, 2]],
            marker="x",
            s=40,
            color=str(_STOP_STYLE["color"]),
            label=_stop_label(result),
        )
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    ax.set_zlabel("-z (up), m")
    ax.legend(loc="upper left", fontsize=8)
    return _root_figure(ax)


def figure_condition(rpfc_result: FlightResult, pfc_result: FlightResult, condition: int) -> Figure:
    """The paper's Figures 5-7: RPFC and PFC side by side for one condition.

    Panels (rows x columns = 3 x 2): (a) RPFC trajectory, (b) PFC trajectory (3-D),
    (c) RPFC position, (d) PFC position, (e) RPFC attitude, (f) PFC attitude. Commands
    black dashed, outputs red solid. Each RPFC/PFC pair shares its axis limits so the two
    controllers can be compared at a glance.

    Parameters
    ----------
    rpfc_result, pfc_result : FlightResult
        The RPFC and the PFC flight of the same condition.
    condition : int
        The condition number (1 nominal, 2 constant, 3 periodic disturbance), for the title.

    Returns
    -------
    matplotlib.figure.Figure
        Six axes in reading order (a)-(f).

    Raises
    ------
    ValueError
        If a result is of the wrong controller, or its scenario names another condition.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> short = SimulationSettings(duration=1.0)
    >>> r, p = (rpfc.simulate(rpfc.paper_scenario(c, 2).replace(simulation=short))
    ...         for c in ("rpfc", "pfc"))
    >>> fig = figure_condition(r, p, 2)
    >>> [ax.get_title("left") for ax in fig.axes][:3]
    ['(a) RPFC (trajectory)', '(b) PFC (trajectory)', '(c) RPFC (position)']
    """
    _check_pair(rpfc_result, "rpfc", condition, "rpfc_result")
    _check_pair(pfc_result, "pfc", condition, "pfc_result")
    pair = (rpfc_result, pfc_result)
    fig = Figure(figsize=(11.0, 12.0), layout="constrained")
    grid = fig.add_gridspec(3, 2, height_ratios=(1.3, 1.0, 1.0))
    traj = [fig.add_subplot(grid[0, j], projection="3d") for j in range(2)]
    pos = [fig.add_subplot(grid[1, j]) for j in range(2)]
    att = [fig.add_subplot(grid[2, j], sharex=pos[j]) for j in range(2)]
    for j, result in enumerate(pair):
        name = result.scenario.controller.kind.upper()
        plot_trajectory(result, ax=traj[j])
        _draw_position(pos[j], result, legend=False)
        _draw_attitude(att[j], result, legend=False)
        att[j].set_xlabel("time, s")
        for row, (ax, what) in enumerate(
            ((traj[j], "trajectory"), (pos[j], "position"), (att[j], "attitude"))
        ):
            ax.set_title(
                f"({_LETTERS[2 * row + j]}) {name} ({what})"
                + ("" if row or result.ok else f" — {result.status.value}"),
                loc="left",
            )
    _share_3d_limits(traj)
    _share_ylim(pos)
    _share_ylim(att)
    handles = [Line2D([], [], **COMMAND_STYLE), Line2D([], [], **OUTPUT_STYLE)]
    fig.legend(handles, ["command", "output"], loc="outside lower center", ncols=2)
    fig.suptitle(
        f"Condition {condition}: position and attitude"
        + "".join(
            f"; {r.scenario.controller.kind.upper()}{_status_suffix(r)}" for r in pair if not r.ok
        )
    )
    return fig


def figure_rotors(results: Mapping[tuple[str, int], FlightResult]) -> Figure:
    """The paper's Figure 8: rotor speeds, one row per condition, RPFC left, PFC right.

    Parameters
    ----------
    results : mapping
        ``{(controller, condition): FlightResult}`` with controller "rpfc" or "pfc" and
        condition 1..3. Rows are the conditions present, in order; a missing flight leaves
        its panel empty with a note.

    Returns
    -------
    matplotlib.figure.Figure
        ``rows x 2`` axes in reading order, each with Omega_1..Omega_4 in rad/s; the two
        panels of a row share their y-limits.

    Raises
    ------
    ValueError
        If ``results`` is empty or a key names an unknown controller.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> short = SimulationSettings(duration=1.0)
    >>> runs = {(c, 2): rpfc.simulate(rpfc.paper_scenario(c, 2).replace(simulation=short))
    ...         for c in ("rpfc", "pfc")}
    >>> fig = figure_rotors(runs)
    >>> [len(ax.lines) for ax in fig.axes], fig.axes[1].get_title("left")
    ([4, 4], '(b) PFC (Condition 2)')
    """
    if not results:
        raise ValueError("results is empty: give {(controller, condition): FlightResult}")
    controllers = ("rpfc", "pfc")
    unknown = sorted({k for k, _ in results} - set(controllers))
    if unknown:
        raise ValueError(f"controller keys must be 'rpfc' or 'pfc', got {unknown}")
    conditions = sorted({c for _, c in results})
    fig = Figure(figsize=(11.0, 1.0 + 3.0 * len(conditions)), layout="constrained")
    axes = fig.subplots(len(conditions), 2, sharex=True, squeeze=False)
    for row, cond in enumerate(conditions):
        for j, kind in enumerate(controllers):
            ax = axes[row, j]
            result = results.get((kind, cond))
            title = f"({_LETTERS[2 * row + j]}) {kind.upper()} (Condition {cond})"
            if result is None:
                ax.text(
                    0.5,
                    0.5,
                    "no flight",
                    transform=ax.transAxes,
                    ha="center",
                    va="center",
                    color="0.5",
                )
            else:
                _draw_rotors(ax, result, legend=False)
                title += _status_suffix(result)
            ax.set_title(title, loc="left")
        drawn = [axes[row, j] for j, k in enumerate(controllers) if (k, cond) in results]
        _share_ylim(drawn)
    for ax in axes[-1]:
        ax.set_xlabel("time, s")
    handles = [
        Line2D([], [], color=c, linestyle=d, linewidth=1.3)
        for c, d in zip(ROTOR_COLORS, ROTOR_LINESTYLES, strict=True)
    ]
    fig.legend(handles, list(_ROTOR_NAMES), loc="outside lower center", ncols=4)
    fig.suptitle("Rotor speeds")
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 120) -> Path:
    """Write ``fig`` as a PNG at ``path`` atomically (whole or not at all).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or path-like
        Target file; parent folders are created.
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
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return Path(path)
