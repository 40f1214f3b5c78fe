"""Flight subcommands of the ``rpfc`` command: ``simulate`` and ``reproduce``."""

from __future__ import annotations

import argparse
import shutil
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from rich.markup import escape

from rpfc._cli_boundary import (
    CleanConsole,
    clean,
    non_negative_int,
    positive_int,
    positive_seconds,
)
from rpfc._cli_view import flight_kernel_module, note_campaign_compiling, note_compiling
from rpfc.campaign.executors import DASK_CONNECT_TIMEOUT, DASK_WORKER_WAIT
from rpfc.sim.kinds import CONTROLLER_KINDS, ENGINE_NAMES

__all__ = ["register"]


def _cmd_simulate(args: argparse.Namespace) -> int:
    from rpfc._cli_linear import is_design_file, simulate_design

    if is_design_file(args.scenario):  # a [plant]: the linear loop of a design file
        if args.html or args.animation:
            from rpfc.errors import DesignError

            raise DesignError(
                "--html and --animation replay a quadrotor flight; a design file's linear "
                "loop has --json, --csv and --plot"
            )
        return simulate_design(args)
    from rpfc.io import figure_format, write_json
    from rpfc.sim.runner import simulate
    from rpfc.sim.scenario import load_scenario

    con = CleanConsole(
        highlight=False, soft_wrap=True, width=max(110, shutil.get_terminal_size().columns)
    )
    from rpfc._cli_view import check_animation_target

    check_animation_target(args.animation)
    scenario = load_scenario(args.scenario)
    scenario.flight_controller()  # a design error (e.g. coincidence points) before the banner
    con.print(
        f"flying {escape(scenario.name)} ({scenario.controller.kind.upper()}, "
        f"{scenario.simulation.duration:g} s at dt = {scenario.simulation.dt:g} s) ..."
    )
    if (args.engine or scenario.simulation.engine) != "python":
        note_compiling(con, flight_kernel_module())
    result = simulate(scenario, engine=args.engine)
    compile_s, first = result.compile_s, result.elapsed  # the flight without compiling
    if result.engine == "compiled":  # the first call may also load the cached kernels
        result = simulate(scenario, engine=args.engine)  # warm: the flight alone
    setup = max(0.0, first - result.elapsed)
    if compile_s >= 0.05:
        extra = f"; compiled the kernels in {compile_s:.1f} s (first run; cached after)"
    elif setup >= 0.01:
        extra = f" (the first call also loaded the compiled kernels: {1e3 * setup:.0f} ms)"
    else:
        extra = ""
    con.print(f"  engine {result.engine}, {1e3 * result.elapsed:.1f} ms{extra}")
    for note in result.notes:
        con.print(f"  note: {escape(note)}")
    con.print(escape(result.summary()))
    if result.clipped_steps:
        what = (
            "gave up part of the moment (priority mixer)"
            if scenario.limited
            else "clipped a negative squared rotor speed"
        )
        con.print(f"  note: the mixer {what} on {result.clipped_steps} sample(s)")
    if args.json:
        write_json(args.json, {"runs": [result.to_dict()]})
        con.print(f"wrote {escape(str(args.json))}")
    if args.csv:
        result.to_csv(args.csv)
        con.print(f"wrote {escape(str(args.csv))}")
    if args.plot:
        from rpfc.report.plots import plot_flight, save_figure

        save_figure(plot_flight(result), args.plot)
        con.print(f"wrote {escape(str(args.plot))}")
    if args.html:
        from rpfc.report.pages import save_flight_files, write_flight_page

        page: Path = args.html
        links = save_flight_files(result, page.parent, page.stem)
        if args.plot:
            links.append((f"static figure ({figure_format(args.plot).upper()})", args.plot))
        write_flight_page(result, page, data_files=links)
        con.print(f"[bold]page: {escape(str(page))}[/] (data files beside it)")
    if args.animation:
        from rpfc._cli_view import write_animation_cli

        write_animation_cli(con, result, args.animation)
    if result.flown and not result.ok:
        import sys

        print(
            f"rpfc simulate: flight {result.status.value} (flown whole, outside the "
            f"criteria): {result.message}",
            file=sys.stderr,
        )
        return result.status.exit_code
    if not result.ok:
        import sys

        from rpfc.report.figstyle import stop_time_text

        print(
            f"rpfc simulate: flight {result.status.value} at step {result.status_step} "
            f"({stop_time_text(result)}): {clean(result.message)}",
            file=sys.stderr,
        )
        return result.status.exit_code
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from rpfc.io import write_json
    from rpfc.report.reproduce import flight_count, reproduce, run_label
    from rpfc.report.tables import rich_table

    con = CleanConsole(
        highlight=False, soft_wrap=True, width=max(110, shutil.get_terminal_size().columns)
    )
    t0 = time.perf_counter()
    count = {"n": 0}
    total = flight_count(args.variant, args.explain)

    from rpfc._jit import compile_timer

    def progress(ctrl: str, cond: int, r: Any) -> None:
        count["n"] += 1
        spent = r.compile_s  # compiled within its first call, not in r.elapsed
        extra = f" and {spent:.1f} s compiling the kernels" if spent >= 0.05 else ""
        con.print(
            f"  [{count['n']}/{total}] {run_label(ctrl, cond, r)}: "
            f"{r.status.value}, {1e3 * r.elapsed:.1f} ms ({r.engine}){extra}"
        )

    engine = args.engine or "auto"
    under = "" if args.variant == "paper" else f", diagnostic variant {args.variant}"
    more = "" if total == 6 else f" and {total - 6} more for --explain"
    con.print(
        f"rpfc reproduce: six paper flights{more} (engine {engine}{under}) -> "
        f"{escape(str(args.out))}/"
    )
    if engine != "python":
        note_compiling(con, flight_kernel_module())
    with compile_timer() as compiled:
        rep = reproduce(
            args.out, engine=engine, on_flight=progress, variant=args.variant, explain=args.explain
        )
    if rep.variant.name != "paper":
        con.print(f"variant {rep.variant.name}: {escape(rep.variant.description)}")
    con.print(rich_table(rep.cells, 5, "Table 5: ISE (paper vs rpfc)"))
    con.print(rich_table(rep.cells, 6, "Table 6: MSV, (rad/s)^2 (paper vs rpfc)"))
    con.print(
        f"{rep.passed}/{len(rep.cells)} cells within their fidelity target; the six "
        f"flights took {rep.flight_seconds:.3f} s"
        + (f" (and {compiled.seconds:.1f} s compiling)" if compiled.seconds >= 0.05 else "")
        + f", everything {time.perf_counter() - t0:.2f} s"
    )
    if rep.explanation is not None:
        from rpfc.report.explain import explain_rich

        for part in explain_rich(rep.explanation):
            con.print(part)
    for name, path in rep.files.items():
        shown = escape(str(path))
        con.print(f"  wrote {shown}" if name != "report" else f"  [bold]report: {shown}[/]")
    from rpfc.report.reproduction_page import write_reproduction_page

    page = write_reproduction_page(rep, Path(args.out))
    con.print(f"  [bold]interactive report: {escape(str(page))}[/] (flights in flights/)")
    if args.json:
        write_json(args.json, rep.runs_json())
        con.print(f"  wrote {escape(str(args.json))}")
    bad = [r for r in rep.results.values() if not r.ok]
    return 3 if bad else 0


def _cmd_campaign(args: argparse.Namespace) -> int:
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from rpfc.campaign import load_campaign, run_campaign
    from rpfc.campaign.runner import check_out_folder

    con = CleanConsole(highlight=False, soft_wrap=True)
    spec = load_campaign(args.campaign)
    out = args.out or Path("campaigns-out") / spec.name
    from rpfc.io import add_output_root

    add_output_root(out)
    check_out_folder(spec, out, resume=args.resume, chunk_size=args.chunk_size)  # refused first
    con.print(
        f"campaign {escape(spec.name)}: {spec.size} flights, parameters "
        f"{escape(', '.join(spec.parameter_names)) or '(none)'} -> {escape(str(out))}/"
    )
    note_campaign_compiling(con)
    rate_col = TextColumn("{task.fields[rate]}")
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        rate_col,
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=con,
        transient=False,
    ) as progress:
        task = progress.add_task("flights", total=spec.size, rate="")
        t0 = time.perf_counter()
        flown = {"n": 0}

        def on_chunk(n: int, total: int) -> None:
            flown["n"] += n
            el = time.perf_counter() - t0
            progress.update(
                task, advance=n, rate=f"{flown['n'] / el:,.0f} flights/s" if el > 0 else ""
            )

        res = run_campaign(
            spec,
            out,
            workers=args.workers,
            scheduler=args.scheduler,
            dask_local=args.dask_local,
            resume=args.resume,
            chunk_size=args.chunk_size,
            threads=args.threads,
            plots=not args.no_plots,
            on_chunk=on_chunk,
            connect_timeout=args.connect_timeout,
            worker_wait=args.worker_wait,
        )
    con.print(
        f"{res.mode}: computed {res.flown} flights in {res.seconds:.2f} s "
        f"({res.flights_per_second:,.0f} flights/s); reused {res.reused_chunks} chunk(s)"
    )
    for kind, e in res.summary["controllers"].items():
        m = e["metrics"]
        pos = ", ".join(
            f"{k.removeprefix('ise_')} {m[k]['median']:.3g}"
            for k in ("ise_x", "ise_y", "ise_z")
            if k in m
        )
        con.print(
            f"  {kind.upper():4} {e['runs']} runs, "
            f"diverged {100 * e['diverged_share']:.1f} %, "
            f"errors {e['errors']}; median ISE {pos}"
        )
    for path in res.files.values():
        con.print(f"  wrote {escape(str(path))}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from rich.table import Table

    from rpfc._cli_compare import (
        SCENARIO_CONTROLLERS,
        check_compare_options,
        compare_crazyflie_cli,
        controller_names,
    )
    from rpfc.io import write_json
    from rpfc.report.compare import (
        check_controller_kinds,
        compare,
        comparison_rows,
        ratio_caption,
        write_comparison,
    )
    from rpfc.sim.scenario import load_scenario

    con = CleanConsole(
        highlight=False, soft_wrap=True, width=max(120, shutil.get_terminal_size().columns)
    )
    check_compare_options(args)
    if args.vehicle is not None:
        return compare_crazyflie_cli(args, con)
    kinds = controller_names(args.controllers, SCENARIO_CONTROLLERS)
    check_controller_kinds(kinds)  # before the banner
    scenario = load_scenario(args.scenario)
    con.print(
        f"comparing {escape(', '.join(kinds))} on {escape(scenario.name)} "
        "(Python engine, timed) ..."
    )
    cmp = compare(scenario, kinds)
    title = f"{escape(clean(scenario.name))}: {ratio_caption(cmp)}"
    tab = Table(title=title, title_justify="left")
    head, rows = comparison_rows(cmp)
    for i, name in enumerate(head):
        tab.add_column(escape(clean(name)), justify="left" if i == 0 else "right")
    for row in rows:
        tab.add_row(*(escape(clean(c)) for c in row))
    con.print(tab)
    if args.out:
        for path in write_comparison(cmp, args.out).values():
            con.print(f"  wrote {escape(str(path))}")
    if args.json:
        write_json(args.json, cmp.to_json())
        con.print(f"  wrote {escape(str(args.json))}")
    return 0


class _RunVariantNames:
    """The names of :data:`rpfc.report.explain.RUN_VARIANTS`, read when argparse checks or
    prints them (not when it builds the parser: ``rpfc --help`` loads no engine)."""

    def _names(self) -> tuple[str, ...]:
        from rpfc.report.explain import RUN_VARIANTS

        return tuple(RUN_VARIANTS)

    def __contains__(self, name: object) -> bool:
        return name in self._names()

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())


def register(sub: Any) -> None:
    """Add the flight subcommands to the ``rpfc`` parser."""
    p = sub.add_parser(
        "simulate",
        help="fly one scenario file (quadrotor) and report ISE and MSV, or the linear "
        "loop of a design file (a [plant] and [simulation])",
    )
    p.add_argument("scenario", type=Path, help="scenario TOML file (see scenarios/) or DESIGN.toml")
    p.add_argument("--json", type=Path, help="write {'runs': [...]} as JSON")
    p.add_argument("--csv", type=Path, help="write the time series as CSV")
    p.add_argument("--plot", type=Path, help="write a figure of the flight (.png, .pdf, .svg, ...)")
    p.add_argument(
        "--html",
        type=Path,
        metavar="PAGE",
        help="write the interactive page (replay, zoomable series, gains) and beside it "
        "the flight's .npz, .csv and .units.json",
    )
    p.add_argument(
        "--animation",
        type=Path,
        metavar="FILE",
        help="render the replay as a video: .mp4 (needs rpfc[video]) or .gif",
    )
    p.add_argument(
        "--engine",
        choices=ENGINE_NAMES,
        default=None,
        help="simulator (default: the scenario's, i.e. auto = compiled when possible)",
    )
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("reproduce", help="reproduce the paper's six flights, tables and figures")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    p.add_argument("--json", type=Path, help="also write the runs JSON here")
    p.add_argument(
        "--engine",
        choices=ENGINE_NAMES,
        default=None,
        help="simulator (default: the scenario's, i.e. auto = compiled when possible)",
    )
    p.add_argument(
        "--variant",
        choices=_RunVariantNames(),
        metavar="VARIANT",
        default="paper",
        help="run variant of the tables: paper (the text's reading, default) or a "
        "diagnostic of the paper's RPFC runs (rpfc-as-run and its two pieces; "
        "docs/fidelity.md): %(choices)s",
    )
    p.add_argument(
        "--explain",
        action="store_true",
        help="also decompose the RPFC gap (paper minus rpfc; the rpfc-as-run pieces): "
        "printed, explain.md and a section of report.html",
    )
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("compare", help="fly one scenario with several controllers, side by side")
    p.add_argument("scenario", type=Path, nargs="?", help="scenario TOML file")
    p.add_argument(
        "--controllers",
        default=None,
        help=f"comma-separated kinds: {', '.join(CONTROLLER_KINDS)} (default: pfc,rpfc,mpc,"
        "pid,ismc; with --vehicle: rpfc,pfc,cf-pid,cf-mellinger,cf-brescianini,cf-lee)",
    )
    p.add_argument(
        "--vehicle",
        help="a Crazyflie preset (cf2x_L250, cf2x_P250, cf2x_T350, cf21B_500): fly rpfc, "
        "PFC and the firmware's controllers on it (docs/guide/crazyflie.md)",
    )
    p.add_argument(
        "--firmware",
        type=Path,
        help="with --vehicle: Crazyflie firmware checkout (default: $RPFC_CRAZYFLIE_FIRMWARE)",
    )
    p.add_argument(
        "--monte-carlo",
        type=non_negative_int,
        metavar="N",
        help="with --vehicle: perturbed vehicles per controller, 0 for none (default: 500)",
    )
    p.add_argument(
        "--seed",
        type=non_negative_int,
        metavar="S",
        help="with --vehicle: Monte Carlo seed, a whole number >= 0 (default: 0)",
    )
    p.add_argument("--json", type=Path, help="write a scenario comparison as JSON")
    p.add_argument(
        "--out",
        type=Path,
        help="folder for compare.json, compare.md, compare.png, compare.html and flights/ "
        "(with --vehicle: crazyflie.md and crazyflie.csv; default compare-crazyflie)",
    )
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("campaign", help="run a robustness campaign (many flights, summarized)")
    p.add_argument("campaign", type=Path, help="campaign TOML file (see campaigns/)")
    p.add_argument("--out", type=Path, help="output folder (default campaigns-out/NAME)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--workers", type=positive_int, help="local process pool of N workers")
    mode.add_argument("--scheduler", help="address of an existing Dask scheduler")
    mode.add_argument(
        "--dask-local",
        type=positive_int,
        metavar="N",
        help="start a Dask LocalCluster with N workers",
    )
    p.add_argument("--resume", action="store_true", help="finish an interrupted campaign")
    p.add_argument(
        "--chunk-size", type=positive_int, default=250, help="runs per chunk (default 250)"
    )
    p.add_argument(
        "--threads", type=positive_int, help="numba threads in serial mode (default all)"
    )
    p.add_argument(
        "--no-plots", action="store_true", help="skip the figures and the report.html page"
    )
    p.add_argument(
        "--connect-timeout",
        type=positive_seconds,
        default=DASK_CONNECT_TIMEOUT,
        metavar="S",
        help=f"Dask: how long to wait for the scheduler, s (default {DASK_CONNECT_TIMEOUT:g})",
    )
    p.add_argument(
        "--worker-wait",
        type=positive_seconds,
        default=DASK_WORKER_WAIT,
        metavar="S",
        help="Dask: how long to wait for a worker when the cluster has none, s, before "
        f"stopping with finished chunks kept (default {DASK_WORKER_WAIT:g})",
    )
    p.set_defaults(func=_cmd_campaign)
