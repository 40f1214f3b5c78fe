"""The look shared by every figure of the package: colours, line styles, time strings.

One colour per axis, the same in every figure (static and interactive): x and Phi blue,
y and Theta orange, z and Psi green; rotors Omega_1..Omega_4 blue, orange, green, purple
with their own dash patterns. A command is drawn in its axis' colour, dashed and thinner;
an output solid. The stop of a failed flight is a dotted grey line labelled with the same
time string the command line prints (:func:`stop_time_text`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Literal

from rpfc.sim.result import FlightResult

__all__ = [
    "AXIS_COLORS",
    "COMMAND_STYLE",
    "CONTROLLER_COLORS",
    "OUTPUT_STYLE",
    "ROTOR_COLORS",
    "ROTOR_LINESTYLES",
    "STOP_STYLE",
    "ZOOM_SECONDS",
    "categorical_positions",
    "command_style",
    "is_categorical",
    "output_style",
    "status_suffix",
    "stop_label",
    "stop_time_text",
]

#: One colour per axis: x / Phi, y / Theta, z / Psi (matplotlib's tab10 blue, orange, green).
AXIS_COLORS: tuple[str, str, str] = ("tab:blue", "tab:orange", "tab:green")
#: The same colours as hex strings, for the browser (Plotly).
AXIS_HEX: tuple[str, str, str] = ("#1f77b4", "#ff7f0e", "#2ca02c")
#: One colour per rotor, Omega_1..Omega_4.
ROTOR_COLORS: tuple[str, str, str, str] = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
ROTOR_HEX: tuple[str, str, str, str] = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd")
#: One dash pattern per rotor, so rotors flying at the same speed stay visible.
ROTOR_LINESTYLES: tuple[Literal["-", "--", "-.", ":"], ...] = ("-", "--", "-.", ":")
#: One colour per controller kind (comparisons, campaigns).
CONTROLLER_COLORS: dict[str, str] = {
    "pfc": "tab:blue",
    "rpfc": "tab:red",
    "mpc": "tab:green",
    "pid": "tab:orange",
    "ismc": "tab:purple",
    "ismc-bl": "tab:brown",
}
CONTROLLER_HEX: dict[str, str] = {
    "pfc": "#1f77b4",
    "rpfc": "#d62728",
    "mpc": "#2ca02c",
    "pid": "#ff7f0e",
    "ismc": "#9467bd",
    "ismc-bl": "#8c564b",
}
#: Command lines (colour added per axis): dashed, thin, drawn above the outputs.
COMMAND_STYLE: dict[str, Any] = {"linestyle": "--", "linewidth": 1.0, "zorder": 3}
#: Output lines (colour added per axis): solid.
OUTPUT_STYLE: dict[str, Any] = {"linestyle": "-", "linewidth": 1.4, "zorder": 2}
#: The stop line of a failed flight.
STOP_STYLE: dict[str, Any] = {"color": "0.35", "linestyle": ":", "linewidth": 1.5}
#: Length of the zoom panel on the start of a flight, s.
ZOOM_SECONDS = 3.0


def command_style(axis: int) -> dict[str, Any]:
    """Line keywords of the command of axis 0, 1, 2 (x/Phi, y/Theta, z/Psi)."""
    return {**COMMAND_STYLE, "color": AXIS_COLORS[axis]}


def output_style(axis: int) -> dict[str, Any]:
    """Line keywords of the output of axis 0, 1, 2."""
    return {**OUTPUT_STYLE, "color": AXIS_COLORS[axis]}


def stop_time_text(result: FlightResult) -> str:
    """``"t = 1.01 s"``: when a failed flight stopped, as ``rpfc simulate`` prints it.

    The time is :attr:`FlightResult.status_time` (the failing step times dt); the last
    recorded sample is one step earlier. Empty for a whole flight.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> sc = rpfc.paper_scenario("pfc", 1, "as-printed-command").replace(
    ...     simulation=SimulationSettings(duration=1.5))
    >>> r = rpfc.simulate(sc)
    >>> stop_time_text(r) == f"t = {r.status_time:.2f} s", stop_time_text(r) in r.summary()
    (True, True)
    """
    if result.status_time is None:
        return ""
    return f"t = {result.status_time:.2f} s"


def stop_label(result: FlightResult) -> str:
    """``"stopped: tilt_exceeded (t = 1.01 s)"``."""
    return f"stopped: {result.status.value} ({stop_time_text(result)})"


def status_suffix(result: FlightResult) -> str:
    """Empty for a good flight, ``" — <status>"`` for one flown whole outside its
    criteria, else ``" — <status> at t = 1.01 s of 100 s"``."""
    if result.ok:
        return ""
    if result.flown:
        return f" — {result.status.value}"
    return (
        f" — {result.status.value} at {stop_time_text(result)} "
        f"of {result.scenario.simulation.duration:g} s"
    )


def stop_time(result: FlightResult) -> float:
    """Where the stop line goes, s: the status time (the last sample if none)."""
    if result.status_time is not None:
        return float(result.status_time)
    return float(result.t[-1]) if result.t.size else 0.0


def is_categorical(values: Sequence[Any], name: str = "") -> bool:
    """True for a discrete parameter: text or booleans, or at most 10 distinct whole
    numbers (``condition = [1, 2, 3]``), or the campaign key ``condition``.

    Examples
    --------
    >>> is_categorical([1, 2, 3]), is_categorical([0.5, 1.0, 1.5]), is_categorical(["a", "b"])
    (True, False, True)
    """
    if name == "condition":
        return True
    if any(isinstance(v, (str, bool)) or v is None for v in values):
        return True
    distinct = set(values)
    return all(isinstance(v, int) for v in distinct) and len(distinct) <= 10


def categorical_positions(
    values: Sequence[Any], name: str = ""
) -> tuple[Callable[[Any], float], list[Any]]:
    """Where a parameter value goes on an axis: ``(x_of, ticks)``. A discrete parameter
    (:func:`is_categorical`) is placed at 0, 1, 2, ... with ``ticks`` its sorted values; a
    continuous one at its value, with no ticks.

    Examples
    --------
    >>> x_of, ticks = categorical_positions([3, 1, 2, 1], "condition")
    >>> [x_of(v) for v in (1, 2, 3)], ticks
    ([0.0, 1.0, 2.0], [1, 2, 3])
    >>> categorical_positions([0.5, 1.0])[1]
    []
    """
    if not is_categorical(values, name):
        return (lambda v: float(v)), []
    ticks = sorted(set(values), key=lambda v: (str(type(v)), str(v) if v is None else v))
    index = {v: float(i) for i, v in enumerate(ticks)}
    return (lambda v: index[v]), ticks
