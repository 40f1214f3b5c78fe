"""The options of ``rpfc compare``, checked before any flight or banner, and its Crazyflie
comparison (``rpfc compare --vehicle``). The scenario comparison is
``rpfc._cli_flight._cmd_compare``."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from rich.console import Console
from rich.markup import escape

from rpfc.errors import ScenarioError

__all__ = [
    "DEFAULT_MONTE_CARLO",
    "SCENARIO_CONTROLLERS",
    "check_compare_options",
    "compare_crazyflie_cli",
    "controller_names",
]

#: The controllers of a scenario comparison when ``--controllers`` is not given.
SCENARIO_CONTROLLERS = ("pfc", "rpfc", "mpc", "pid", "ismc")
#: Perturbed vehicles per controller of ``rpfc compare --vehicle`` by default.
DEFAULT_MONTE_CARLO = 500
#: The options of the Crazyflie comparison only (a scenario comparison flies each
#: controller once, on the scenario's own vehicle).
_VEHICLE_ONLY = ("monte_carlo", "seed", "firmware")


def _option(name: str) -> str:
    return "--" + name.replace("_", "-")


def check_compare_options(args: argparse.Namespace) -> None:
    """Refuse the combinations ``rpfc compare`` would otherwise ignore in silence: a
    scenario file and ``--vehicle`` together, neither, a Crazyflie option (``--monte-carlo``,
    ``--seed``, ``--firmware``) without ``--vehicle``, ``--json`` with it.

    Raises
    ------
    ScenarioError
        Naming the option.
    """
    if args.scenario is not None and args.vehicle is not None:
        raise ScenarioError(
            "give a SCENARIO.toml (its controllers compared on its flight) or --vehicle "
            "NAME (a Crazyflie comparison), not both"
        )
    if args.scenario is None and args.vehicle is None:
        raise ScenarioError("name a SCENARIO.toml file, or a Crazyflie --vehicle NAME")
    if args.vehicle is None:
        given = [_option(n) for n in _VEHICLE_ONLY if getattr(args, n) is not None]
        if given:
            raise ScenarioError(
                f"{', '.join(given)}: only with --vehicle (the Crazyflie comparison); a "
                "scenario comparison flies each controller once, on the scenario's vehicle"
            )
    elif args.json is not None:
        raise ScenarioError(
            "--json: only with a SCENARIO.toml; with --vehicle the table is written as "
            "crazyflie.md and crazyflie.csv in --out"
        )


def controller_names(text: str | None, default: Sequence[str]) -> list[str]:
    """The names of ``--controllers TEXT`` (comma-separated, spaces around a name
    ignored), or ``default`` when the option is not given. Which names are known is
    checked by the comparison.

    Raises
    ------
    ScenarioError
        An empty list, an empty name or a name given twice, naming ``--controllers``.

    Examples
    --------
    >>> controller_names("pfc, rpfc", ()), controller_names(None, ("pid",))
    (['pfc', 'rpfc'], ['pid'])
    >>> controller_names("pfc,pfc", ())
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: --controllers names pfc twice; each controller is flown once
    """
    if text is None:
        return list(default)
    names = [n.strip() for n in text.split(",")]
    if not any(names):
        raise ScenarioError(
            f"--controllers is empty ({text!r}); name at least one controller, "
            "comma-separated (e.g. --controllers pfc,rpfc), or leave the option out for "
            "the default set"
        )
    if "" in names:
        raise ScenarioError(
            f"--controllers {text!r} holds an empty name (two commas together, or one at an end)"
        )
    twice = list(dict.fromkeys(n for i, n in enumerate(names) if n in names[:i]))
    if twice:
        raise ScenarioError(
            f"--controllers names {', '.join(twice)} twice; each controller is flown once"
        )
    return names


def compare_crazyflie_cli(args: argparse.Namespace, con: Console) -> int:
    """``rpfc compare --vehicle``: rpfc, PFC and the firmware's controllers on a Crazyflie.
    The controllers, the preset and the firmware checkout are checked before the banner."""
    from rpfc.crazyflie.compare import CONTROLLERS, check_crazyflie_controllers, compare_crazyflie
    from rpfc.crazyflie.firmware import resolve_firmware
    from rpfc.quadrotor.cf_vehicles import vehicle

    names = check_crazyflie_controllers(controller_names(args.controllers, CONTROLLERS))
    vehicle(args.vehicle)
    resolve_firmware(args.firmware)
    monte_carlo = DEFAULT_MONTE_CARLO if args.monte_carlo is None else args.monte_carlo
    seed = 0 if args.seed is None else args.seed
    con.print(
        f"flying {escape(', '.join(names))} on {escape(args.vehicle)} "
        f"(Monte Carlo of {monte_carlo} vehicles, seed {seed}) ..."
    )
    cmp = compare_crazyflie(args.vehicle, names, args.firmware, monte_carlo=monte_carlo, seed=seed)
    con.print(escape(cmp.markdown()))
    for path in cmp.write(args.out or Path("compare-crazyflie")).values():
        con.print(f"  wrote {escape(str(path))}")
    return 0
