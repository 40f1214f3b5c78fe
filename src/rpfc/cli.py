"""The ``rpfc`` command line: one entry point, one subcommand per job.

```text
rpfc design PLANT.toml [--json FILE]
rpfc simulate SCENARIO.toml [--json FILE] [--csv FILE] [--plot FILE]
rpfc reproduce [--out DIR] [--json FILE]
rpfc campaign CAMPAIGN.toml [--out DIR] [--workers N | --scheduler ADDR | --dask-local N]
rpfc export-c (DESIGN.toml | SCENARIO.toml) --out DIR [--name NAME] [--precision P]
              [--flight-controller | --loop translational|rotational]
rpfc compare SCENARIO.toml --controllers pfc,rpfc,...
rpfc schema scenario|design|campaign [--markdown]
rpfc --version
```
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from rich.console import Console

from rpfc import __version__, _cli_flight
from rpfc.errors import RpfcError

__all__ = ["OPTIONAL_EXTRAS", "main"]

#: Optional dependencies (top-level module name) -> the extra that installs them.
OPTIONAL_EXTRAS = {
    "osqp": "baselines",
    "dask": "distributed",
    "distributed": "distributed",
    "control": "control",
}


#: Exit code of ``rpfc design`` per stability verdict (docs/failures.md).
DESIGN_EXIT_CODES = {"STABLE": 0, "UNSTABLE": 3, "MARGINAL": 4}


def _console() -> Console:
    return Console(highlight=False, soft_wrap=True)


def _cmd_design(args: argparse.Namespace) -> int:
    from rpfc.designfile import design_summary, load_design_file
    from rpfc.io import write_json

    con = _console()
    controller = load_design_file(args.file)
    summary = design_summary(controller)
    info = summary["controller"]
    con.print(f"[bold]{info['kind'].upper()}[/] design from {args.file}")
    con.print(
        f"  plant n = {summary['plant']['n']}, m = {summary['plant']['m']}, "
        f"dt = {summary['plant']['dt']} s\n"
        f"  coincidence points {tuple(info['coincidence_points'])}, "
        f"T = {info['time_constant']} s; cond(beta) = {info['beta_condition']:.4g}"
    )
    if info["kind"] == "rpfc":
        con.print(
            f"  sigma points {tuple(info['sigma_coincidence_points'])}, "
            f"T_sigma = {info['sigma_time_constant']} s, reading {info['sigma_reference']!r}, "
            f"cond(gamma) = {info['gamma_condition']:.4g}"
        )
    matrices = [("Kx", summary["Kx"]), ("Kc", summary["Kc"])]
    if "Ksigma" in info:
        matrices.append(("Ksigma (u1 = Ksigma sigma)", info["Ksigma"]))
    for name, rows in matrices:
        con.print(f"  {name} =")
        for row in rows:
            con.print("    [" + "  ".join(f"{v: .6g}" for v in row) + "]", soft_wrap=True)
    from rpfc.control.stability import closed_loop

    con.print(str(closed_loop(controller)))
    from rpfc._cli_linear import design_simulation

    simulation = design_simulation(con, args.file, controller)
    if simulation is not None:
        summary["simulation"] = simulation
    if args.json:
        write_json(args.json, summary)
        con.print(f"wrote {args.json}")
    return DESIGN_EXIT_CODES[summary["verdict"]]


def _cmd_export_c(args: argparse.Namespace) -> int:
    from rpfc.codegen import export_c, export_flight_controller
    from rpfc.errors import DesignError
    from rpfc.io import read_toml

    con = _console()
    data = read_toml(args.file, DesignError, "design or scenario")
    is_design = "plant" in data
    if is_design:
        if args.flight_controller or args.loop:
            raise DesignError("--flight-controller and --loop need a SCENARIO file, not a design")
        from rpfc.designfile import controller_from_dict

        res = export_c(
            controller_from_dict(data),
            args.out,
            name=args.name or "rpfc_controller",
            precision=args.precision,
        )
    else:
        from rpfc.sim.scenario import load_scenario

        scenario = load_scenario(args.file)
        if args.flight_controller:
            res = export_flight_controller(
                scenario, args.out, name=args.name or "rpfc_flight", precision=args.precision
            )
        elif args.loop:
            fc = scenario.flight_controller()
            res = export_c(
                getattr(fc, args.loop),
                args.out,
                name=args.name or f"rpfc_{args.loop}",
                precision=args.precision,
            )
        else:
            raise DesignError(
                "a scenario file needs --flight-controller (the whole cascade) or "
                "--loop translational|rotational (one controller)"
            )
    con.print(f"exported {res.name} ({res.precision}) to {res.out_dir}/:")
    for fname in sorted(res.files):
        con.print(f"  {fname}")
    con.print(f"build: make -C {res.out_dir} && {res.out_dir}/example")
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    from rpfc.schema import KINDS, json_schema_text, markdown_reference

    if args.markdown:
        sys.stdout.write(markdown_reference())
        return 0
    if args.kind not in KINDS:
        print(
            f"rpfc schema: error: the file kind must be one of {', '.join(KINDS)}, "
            f"got {args.kind!r}",
            file=sys.stderr,
        )
        return 2
    sys.stdout.write(json_schema_text(args.kind))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``rpfc`` command."""
    parser = argparse.ArgumentParser(
        prog="rpfc",
        description="Robust Predictive Functional Control: design, simulate, reproduce the paper.",
    )
    parser.add_argument("--version", action="version", version=f"rpfc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("design", help="design a PFC/RPFC controller from a TOML file")
    p.add_argument("file", type=Path, help="plant and controller TOML file")
    p.add_argument("--json", type=Path, help="also write the report as JSON")
    p.set_defaults(func=_cmd_design)

    p = sub.add_parser("export-c", help="export a controller (or the flight controller) as C99")
    p.add_argument("file", type=Path, help="DESIGN.toml (a [plant]) or SCENARIO.toml")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--name", help="C identifier prefixing every symbol")
    p.add_argument("--precision", choices=("double", "float"), default="double")
    p.add_argument(
        "--flight-controller",
        action="store_true",
        help="export a scenario's whole cascade (translational, attitude command, "
        "rotational, mixer)",
    )
    p.add_argument(
        "--loop",
        choices=("translational", "rotational"),
        help="export one loop of a scenario as a controller",
    )
    p.set_defaults(func=_cmd_export_c)

    p = sub.add_parser(
        "schema",
        help="print the JSON Schema of a file kind (for an editor) "
        "or, with --markdown, the key reference",
    )
    p.add_argument("kind", nargs="?", default="", help="scenario, design or campaign")
    p.add_argument(
        "--markdown",
        action="store_true",
        help="print the key reference of every file kind (docs/files.md)",
    )
    p.set_defaults(func=_cmd_schema)

    _cli_flight.register(sub)
    return parser


def _missing_extra(exc: ImportError) -> str | None:
    """The extra that installs the module whose import failed, if it is optional."""
    top = (exc.name or "").partition(".")[0]
    return OPTIONAL_EXTRAS.get(top)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``rpfc`` command; return the exit code.

    Exit codes: 0 success, 2 bad input or a missing optional extra (a one-line reason
    on stderr); ``rpfc design`` 3 for an unstable design, 4 for a marginal one;
    ``rpfc simulate`` 3-6 by the flight's status; every code is listed in docs/failures.md.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except RpfcError as exc:
        print(f"rpfc {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:
        extra = _missing_extra(exc)
        if extra is None:  # not an optional dependency: a broken install, show it
            raise
        print(
            f"rpfc {args.command}: error: this needs the optional module {exc.name!r}: "
            f"pip install 'rpfc[{extra}]'",
            file=sys.stderr,
        )
        return 2
    except KeyboardInterrupt:  # pragma: no cover - interactive
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
