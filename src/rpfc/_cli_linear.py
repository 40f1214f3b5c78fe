"""The linear closed loop in the ``rpfc`` command: a design file's ``[simulation]``.

``rpfc design`` prints the step metrics of the table; ``rpfc simulate DESIGN.toml`` (a
file with ``[plant]``) flies it, prints the metrics and the robustness margins and writes
``--json``, ``--csv`` and ``--plot`` (docs/guide/own-plant.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rich.console import Console

from rpfc._cli_boundary import CleanConsole
from rpfc.errors import DesignError, RpfcError

__all__ = [
    "LINEAR_EXIT_CODES",
    "design_diagnostics_lines",
    "design_simulation",
    "is_design_file",
    "simulate_design",
]

#: Exit code of ``rpfc simulate DESIGN.toml`` per simulation status (docs/failures.md).
LINEAR_EXIT_CODES = {"ok": 0, "non_finite": 3, "diverged": 5}


def is_design_file(path: str | Path) -> bool:
    """True if ``path`` is a readable TOML file that reads as a design file
    (:func:`is_design_data`)."""
    from rpfc.io import read_toml

    try:
        data = read_toml(path, DesignError, "design")
    except RpfcError:
        return False  # the scenario loader reports the problem
    return is_design_data(data)


def is_design_data(data: dict[str, Any]) -> bool:
    """True for a design file's table: a ``[plant]``, or (``[plant]`` misspelt or missing,
    which the design loader then names) a ``[controller]`` with a design's keys and none
    of a scenario's loops (``translational``, ``rotational``).

    Examples
    --------
    >>> is_design_data({"plnat": {}, "controller": {"kind": "pfc", "time_constant": 0.2}})
    True
    >>> is_design_data({"controller": {"kind": "rpfc", "translational": {}}})
    False
    """
    if "plant" in data:
        return True
    ctrl = data.get("controller")
    return (
        isinstance(ctrl, dict)
        and not {"translational", "rotational"} & ctrl.keys()
        and bool(ctrl.keys() - {"kind"})
    )


def design_diagnostics_lines(con: Console, report: Any) -> None:
    """Print the achieved time constants and bandwidth beside the requested T, and the
    design warnings with their fix (:func:`rpfc.control.diagnostics.design_diagnostics`)."""
    if report.diagnostics is not None:
        con.print("Diagnostics:\n" + str(report.diagnostics), markup=False, highlight=False)


def design_simulation(con: Console, path: str | Path, controller: Any) -> dict[str, Any] | None:
    """Fly the ``[simulation]`` of a design file and print its step metrics.

    Returns the metrics per channel (JSON-ready), or None without ``[simulation]``.
    """
    from rpfc.designfile import simulation_of
    from rpfc.io import read_toml

    result = simulation_of(read_toml(path, DesignError, "design"), controller)
    if result is None:
        return None
    con.print(
        f"Step response ([simulation], {result.t[-1]:g} s, status {result.status}):\n"
        + result.metrics_table(),
        markup=False,
    )
    return {"status": result.status, "metrics": [s.to_dict() for s in result.metrics]}


def simulate_design(args: argparse.Namespace) -> int:
    """``rpfc simulate DESIGN.toml``: the linear loop of a design file's ``[simulation]``."""
    import sys

    from rpfc.analysis import robustness
    from rpfc.designfile import controller_from_dict, simulation_of
    from rpfc.io import read_toml, write_json

    con = CleanConsole(highlight=False, soft_wrap=True, markup=False)
    data = read_toml(args.scenario, DesignError, "design")
    controller = controller_from_dict(data)
    result = simulation_of(data, controller)
    if result is None:
        raise DesignError(
            f"{args.scenario} has no [simulation] table; add one, e.g. "
            "[simulation] duration = 5.0 (keys in docs/files.md)"
        )
    kind = result.kind.upper()
    con.print(
        f"flying {args.scenario} ({kind}, linear loop, {result.t[-1]:g} s at dt = "
        f"{result.dt:g} s): status {result.status}"
    )
    con.print(result.metrics_table())
    margins = robustness(controller)
    con.print(str(margins))
    if args.json:
        write_json(args.json, {"linear": result.to_dict(), "robustness": margins.to_dict()})
        con.print(f"wrote {args.json}")
    if args.csv:
        result.to_csv(args.csv)
        con.print(f"wrote {args.csv}")
    if args.plot:
        result.plot(args.plot, title=f"{kind} on {Path(args.scenario).name}")
        con.print(f"wrote {args.plot}")
    if result.status != "ok":
        print(f"rpfc simulate: the linear loop {result.status}: {result.message}", file=sys.stderr)
    return LINEAR_EXIT_CODES[result.status]
