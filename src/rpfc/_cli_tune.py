"""``rpfc tune FILE.toml``: an Optuna study over a controller's knobs (docs/guide/tuning.md)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from rpfc._cli_boundary import CleanConsole

__all__ = ["register"]


def _fmt(goals: dict[str, float], names: list[str]) -> str:
    from rpfc.tuning.outputs import number

    return ", ".join(f"{g} = {number(goals[g])}" for g in names if g in goals)


def _cmd_tune(args: argparse.Namespace) -> int:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from rpfc.errors import DesignError
    from rpfc.tuning import tune
    from rpfc.tuning.setup import build_problem, knobs_for, read_tune_file

    for flag, value in (("--trials", args.trials), ("--workers", args.workers)):
        if value is not None and value < 1:
            raise DesignError(f"{flag} must be >= 1, got {value}")
    con = CleanConsole(highlight=False, soft_wrap=True)
    declared, here, name = read_tune_file(args.file)
    knobs_for(declared, build_problem(declared, here))  # the target and bounds, before the bar
    names = list(declared.objectives) + list(declared.constraints)
    names = list(dict.fromkeys(names))
    con.print(f"tuning {args.file} (study {name!r}) into {args.out}/", markup=False)
    with Progress(
        TextColumn("trials"),
        BarColumn(bar_width=20),
        MofNCompleteColumn(),
        TextColumn("{task.fields[eta]}"),
        TextColumn("{task.fields[best]}"),
        console=con,
        transient=False,
    ) as bar:
        task = bar.add_task("tune", total=args.trials or declared.trials, eta="", best="")

        def progress(done: int, total: int, best: dict[str, Any] | None, eta: float) -> None:
            text = (
                "no feasible trial yet"
                if best is None
                else "best " + _fmt(best["goals"], list(declared.objectives))
            )
            bar.update(task, completed=done, total=total, best=text,
                       eta=f"ETA {eta:.0f} s" if math.isfinite(eta) else "")  # fmt: skip

        res = tune(
            args.file,
            args.out,
            trials=args.trials,
            workers=args.workers,
            scheduler=args.scheduler,
            validate=not args.no_validate,
            progress=progress,
        )
    con.print(
        f"{len(res.study.trials)} trials in the study, {res.evaluated} evaluated now in "
        f"{res.seconds:.1f} s",
        markup=False,
    )
    if res.problem.kind == "flights":
        con.print(f"  ({res.evaluated * res.problem.draws} flights of {res.problem.draws} "
                  "vehicles each)", markup=False)  # fmt: skip
    con.print("base design: " + _fmt(res.baseline, names), markup=False)
    if res.chosen is None:
        con.print("no feasible trial: widen the space or relax the constraints", markup=False)
    else:
        con.print(f"chosen (trial {res.chosen['number']}): " + _fmt(res.chosen["goals"], names),
                  markup=False)  # fmt: skip
        from rpfc.tuning.outputs import knobs_text

        con.print("  knobs: " + knobs_text(res.chosen, res.problem.dt), markup=False)
        for note in res.warnings:
            con.print(f"  warning: {note}", markup=False)
    if res.importance:
        con.print("importance (first objective): " + ", ".join(
            f"{k} {v:.2f}" for k, v in res.importance.items()), markup=False)  # fmt: skip
    v = res.validation
    if v:
        what = "vehicles" if res.problem.kind == "flights" else "true plants"
        con.print(
            f"validation on a fresh draw ({v['draws']} {what}, seed {v['seed']}): base "
            + _fmt(v["baseline"], names)
            + "; chosen "
            + _fmt(v["chosen"], names),
            markup=False,
        )
    for key, path in res.files.items():
        con.print(f"wrote {path}" if key != "study" else f"study {path} (rerun to resume)",
                  markup=False)  # fmt: skip
    return 0 if res.chosen is not None else 3


def register(sub: Any) -> None:
    """Add ``rpfc tune`` to the subcommands."""
    p = sub.add_parser("tune", help="tune a controller's knobs with Optuna (a tune TOML file)")
    p.add_argument("file", type=Path, help="tune file (rpfc schema tune)")
    p.add_argument("--out", type=Path, default=Path("tune-out"), help="output folder")
    p.add_argument("--trials", type=int, help="trials in the study (overrides the file)")
    p.add_argument("--workers", type=int, default=1, help="local processes evaluating trials")
    p.add_argument("--scheduler", help="a Dask scheduler address instead of local processes")
    p.add_argument("--no-validate", action="store_true", help="skip the fresh-draw validation")
    p.set_defaults(func=_cmd_tune)
