"""The ``rpfc`` command line: one entry point, one subcommand per job.

```text
rpfc design PLANT.toml [--json FILE]
rpfc simulate SCENARIO.toml [--json FILE] [--csv FILE] [--plot FILE]
rpfc reproduce [--out DIR] [--json FILE]
rpfc campaign CAMPAIGN.toml [--out DIR] [--workers N | --scheduler ADDR | --dask-local N]
rpfc export-c (DESIGN.toml | SCENARIO.toml) --out DIR [--name NAME] [--precision P]
              [--flight-controller | --loop translational|rotational]
              [--runtime-gains] [--eliminate-zeros]
rpfc export-c --target crazyflie --vehicle NAME --out DIR [--kind rpfc|pfc] [--name NAME]
rpfc compare SCENARIO.toml --controllers pfc,rpfc,...
rpfc compare --vehicle NAME [--controllers rpfc,pfc,cf-pid,...] [--firmware DIR]
             [--monte-carlo N] [--seed S] [--out DIR]
rpfc view (FLIGHT.npz | RESULT_DIR) [--out PAGE.html] [--open] [--animation FILE]
rpfc schema scenario|design|campaign|tune [--markdown]
rpfc tune TUNE.toml [--out DIR] [--trials N] [--workers N | --scheduler ADDR]
rpfc --version
```

Global options (before the subcommand): ``--debug`` (show the traceback of a failure),
``--memory-budget SIZE`` (the resource budget, docs/failures.md).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from rich.console import Console
from rich.markup import escape

from rpfc import __version__, _cli_flight, _cli_view
from rpfc._cli_boundary import (
    OPTIONAL_EXTRAS,
    CleanConsole,
    OneLineParser,
    _line,
    check_paths,
    failure,
    input_path,
    memory_size,
    one_line_warnings,
    output_roots,
    shell_path,
    stdout_closed,
    write_stdout,
)
from rpfc.errors import EXIT_CLOSED_STDOUT

__all__ = ["OPTIONAL_EXTRAS", "main"]


#: Exit code of ``rpfc design`` per stability verdict (docs/failures.md).
DESIGN_EXIT_CODES = {"STABLE": 0, "UNSTABLE": 3, "MARGINAL": 4}


def _console() -> Console:
    return CleanConsole(highlight=False, soft_wrap=True)


def _cmd_design(args: argparse.Namespace) -> int:
    from rpfc.designfile import design_summary, load_design_file
    from rpfc.io import write_json

    con = _console()
    controller = load_design_file(args.file)
    summary = design_summary(controller)
    info = summary["controller"]
    con.print(f"[bold]{info['kind'].upper()}[/] design from {escape(str(args.file))}")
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

    report = closed_loop(controller)
    con.print(escape(str(report)))
    from rpfc._cli_linear import design_diagnostics_lines, design_simulation

    design_diagnostics_lines(con, report)

    simulation = design_simulation(con, args.file, controller)
    if simulation is not None:
        summary["simulation"] = simulation
    if args.json:
        write_json(args.json, summary)
        con.print(f"wrote {escape(str(args.json))}")
    return DESIGN_EXIT_CODES[summary["verdict"]]


def _cmd_export_c(args: argparse.Namespace) -> int:
    from rpfc._cli_linear import is_design_data
    from rpfc.codegen import export_c, export_flight_controller
    from rpfc.errors import DesignError
    from rpfc.io import read_toml

    con = _console()
    if args.target == "crazyflie":
        return _export_crazyflie(args, con)
    if args.file is None:
        hint = " (or, for a Crazyflie preset, --target crazyflie)" if args.vehicle else ""
        raise DesignError(f"export-c needs a DESIGN.toml or SCENARIO.toml file{hint}")
    if args.vehicle is not None:
        raise DesignError("--vehicle is for --target crazyflie")
    args.precision = args.precision or "double"
    options = {"runtime_gains": args.runtime_gains, "eliminate_zeros": args.eliminate_zeros}
    data = read_toml(args.file, DesignError, "design or scenario")
    if args.flight_controller and args.loop:
        raise DesignError(
            "--flight-controller (the whole cascade) and --loop (one controller) exclude "
            "each other; give one"
        )
    if is_design_data(data):
        if args.flight_controller or args.loop:
            raise DesignError("--flight-controller and --loop need a SCENARIO file, not a design")
        from rpfc.designfile import controller_from_dict

        res = export_c(
            controller_from_dict(data),
            args.out,
            name="rpfc_controller" if args.name is None else args.name,
            precision=args.precision,
            **options,
        )
    else:
        from rpfc.sim.scenario import load_scenario

        scenario = load_scenario(args.file)
        if args.flight_controller:
            res = export_flight_controller(
                scenario,
                args.out,
                name="rpfc_flight" if args.name is None else args.name,
                precision=args.precision,
                **options,
            )
        elif args.loop:
            fc = scenario.flight_controller()
            res = export_c(
                getattr(fc, args.loop),
                args.out,
                name=f"rpfc_{args.loop}" if args.name is None else args.name,
                precision=args.precision,
                **options,
            )
        else:
            raise DesignError(
                "a scenario file needs --flight-controller (the whole cascade) or "
                "--loop translational|rotational (one controller)"
            )
    con.print(f"exported {escape(res.name)} ({res.precision}) to {escape(str(res.out_dir))}/:")
    for fname in sorted(res.files):
        con.print(f"  {escape(str(fname))}")
    # commands to paste: every path one shell word
    folder, example = shell_path(res.out_dir), shell_path(f"{res.out_dir}/example")
    con.print(escape(f"build: make -C {folder} example && {example}"))
    con.print(escape(f"bare metal (Cortex-M4F): make -C {folder} firmware"))
    return 0


def _export_crazyflie(args: argparse.Namespace, con: Console) -> int:
    """``rpfc export-c --target crazyflie``: the out-of-tree controller app."""
    from rpfc.codegen.crazyflie import export_crazyflie_app
    from rpfc.errors import DesignError

    if args.file is not None or args.vehicle is None:
        raise DesignError(
            "--target crazyflie exports the library's design for a preset: give --vehicle "
            "NAME (cf2x_L250, cf2x_P250, cf2x_T350, cf21B_500) and no file"
        )
    other = [f"--{k.replace('_', '-')}" for k in ("flight_controller", "loop", "runtime_gains",
             "eliminate_zeros") if getattr(args, k)]  # fmt: skip
    if other or args.precision == "double":
        raise DesignError(
            f"--target crazyflie is single precision, both loops: "
            f"{', '.join(other) or '--precision double'} does not apply"
        )
    name = "rpfc_cf" if args.name is None else args.name
    app = export_crazyflie_app(args.vehicle, args.out, name=name, kind=args.kind)
    con.print(f"exported {escape(app.name)} ({escape(args.kind)}, {escape(args.vehicle)}) "
              f"to {escape(str(app.out_dir))}/:")  # fmt: skip
    for rel in sorted(app.files):
        con.print(f"  {escape(rel)}")
    base = "CRAZYFLIE_BASE=/path/to/crazyflie-firmware"
    con.print(escape(f"build: make -C {shell_path(app.out_dir)} {base}"))
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    from rpfc.schema import KINDS, json_schema_text, markdown_reference

    if args.kind and args.kind not in KINDS:
        print(
            f"rpfc schema: error: the file kind must be one of {', '.join(KINDS)}, "
            f"got {args.kind!r}",
            file=sys.stderr,
        )
        return 2
    if args.markdown:
        write_stdout(markdown_reference(args.kind or None))
        return 0
    if not args.kind:
        print(
            f"rpfc schema: error: give a file kind ({', '.join(KINDS)}) or --markdown",
            file=sys.stderr,
        )
        return 2
    write_stdout(json_schema_text(args.kind))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``rpfc`` command."""
    parser = OneLineParser(
        prog="rpfc",
        description="Robust Predictive Functional Control: design, simulate, reproduce the paper.",
    )
    parser.add_argument("--version", action="version", version=f"rpfc {__version__}")
    parser.add_argument(
        "--debug", action="store_true", help="show the Python traceback of a failure"
    )
    parser.add_argument(
        "--memory-budget",
        type=memory_size,
        metavar="SIZE",
        help="memory budget of one command, bytes or 512M, 4G (default RPFC_MEMORY_BUDGET "
        "or 2G; docs/failures.md)",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("design", help="design a PFC/RPFC controller from a TOML file")
    p.add_argument("file", type=Path, help="plant and controller TOML file")
    p.add_argument("--json", type=Path, help="also write the report as JSON")
    p.set_defaults(func=_cmd_design)

    p = sub.add_parser("export-c", help="export a controller (or the flight controller) as C99")
    p.add_argument("file", type=Path, nargs="?", help="DESIGN.toml (a [plant]) or SCENARIO.toml")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--name", help="C identifier prefixing every symbol")
    p.add_argument(
        "--precision", choices=("double", "float"), help="C arithmetic (default: double)"
    )
    p.add_argument(
        "--target",
        choices=("portable", "crazyflie"),
        default="portable",
        help="portable C99 (default), or a Crazyflie firmware out-of-tree controller app "
        "(with --vehicle; docs/guide/crazyflie.md)",
    )
    p.add_argument("--vehicle", help="--target crazyflie: the Crazyflie preset")
    p.add_argument(
        "--kind",
        choices=("rpfc", "pfc"),
        default="rpfc",
        help="--target crazyflie: the controller (default: %(default)s)",
    )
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
    p.add_argument(
        "--runtime-gains",
        action="store_true",
        help="gains in a const NAME_params struct passed to NAME_step (parameter systems)",
    )
    p.add_argument(
        "--eliminate-zeros",
        action="store_true",
        help="leave out every multiplication by an exactly zero gain",
    )
    p.set_defaults(func=_cmd_export_c)

    p = sub.add_parser(
        "schema",
        help="print the JSON Schema of a file kind (for an editor) "
        "or, with --markdown, the key reference",
    )
    from rpfc.schema import KINDS as SCHEMA_KINDS

    p.add_argument("kind", nargs="?", default="", help="the file kind: " + ", ".join(SCHEMA_KINDS))
    p.add_argument(
        "--markdown",
        action="store_true",
        help="print the key reference of KIND, or of every file kind without one (docs/files.md)",
    )
    p.set_defaults(func=_cmd_schema)

    _cli_flight.register(sub)
    _cli_view.register(sub)
    from rpfc import _cli_tune

    _cli_tune.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``rpfc`` command; return the exit code.

    Every failure is one line on stderr, ``rpfc COMMAND: error: MESSAGE``, and a
    documented exit code: 2 bad input (naming the key or the path), 3-6 a flight's
    status (``rpfc simulate``), 3 an unstable and 4 a marginal design (``rpfc design``),
    7 over the memory budget, 8 an environment failure (disk, permission, scheduler),
    1 an internal error, 130 interrupted; ``--debug`` shows the traceback instead.
    Python warnings are one line each. Every code is listed in docs/failures.md.

    A standard output closed by its reader (``rpfc simulate S.toml --json r.json | head
    -1``) does not stop the command: it finishes quietly, writes every output file, and
    exits 141 (128 + SIGPIPE, as a shell reports a program a closed pipe stopped) if it
    would have exited 0; any other code (an error, a flight's status) is kept.
    """

    parser = build_parser()
    args = parser.parse_args(argv)
    stdout_closed(reset=True)
    code = _run(args)
    write_stdout("")  # flush now: a closed stdout is found here, not at exit
    if stdout_closed(reset=True) and code == 0:
        return EXIT_CLOSED_STDOUT
    return code


def _run(args: argparse.Namespace) -> int:
    """Run the parsed command inside the error boundary (:func:`main`)."""
    from rpfc import budget

    budget.set_memory_budget(args.memory_budget)
    saved_env = os.environ.get(budget.BUDGET_ENV)
    if args.memory_budget is not None:  # pool workers inherit the budget
        os.environ[budget.BUDGET_ENV] = str(args.memory_budget)
    try:
        with one_line_warnings(args.command):
            try:
                check_paths(args)
                from rpfc.io import output_transaction

                with output_transaction(output_roots(args)):  # a failure takes back its files
                    return int(args.func(args))
            except BaseException as exc:
                if args.debug or isinstance(exc, (SystemExit, GeneratorExit)):
                    raise
                code, message = failure(exc, input_path(args))
                # the one place every error line is printed: cleaned whole (a path or a
                # value in it may hold terminal controls)
                print(f"rpfc {args.command}: error: {_line(message)}", file=sys.stderr)
                return code
    finally:
        budget.set_memory_budget(None)
        if saved_env is None:
            os.environ.pop(budget.BUDGET_ENV, None)
        else:
            os.environ[budget.BUDGET_ENV] = saved_env


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
