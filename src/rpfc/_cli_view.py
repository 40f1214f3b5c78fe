"""``rpfc view RESULT``: the interactive page of a saved flight, comparison or campaign;
and the helpers the flight subcommands share (the first-compile note, the animation).

```text
rpfc view FLIGHT.npz | COMPARE_DIR | CAMPAIGN_DIR | REPRODUCE_DIR [--out PAGE.html] [--open]
          [--animation REPLAY.mp4|REPLAY.gif]
```
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.markup import escape

from rpfc._cli_boundary import CleanConsole

__all__ = [
    "check_animation_target",
    "compile_note",
    "flight_kernel_module",
    "note_campaign_compiling",
    "note_compiling",
    "register",
    "write_animation_cli",
]


def compile_note(module_file: str, label: str = "flight kernels", kernels: str = "*") -> str | None:
    """A line saying numba compiles the kernels of ``module_file`` now (its first run) and
    where the cache lives; None when the cache already holds them (or numba is off).
    ``kernels``: a glob of the functions' cache names (numba's ``<module>.<function>-<line>``
    index files) the command needs."""
    from rpfc import _jit

    if not _jit.available():
        return None
    import numba.core.config as numba_config

    src = Path(module_file)
    stem = src.stem
    custom = getattr(numba_config, "CACHE_DIR", "") or ""
    if custom:
        base = Path(custom)
        cached = any(base.rglob(f"{stem}.{kernels}.nbi")) if base.is_dir() else False
    else:
        base = src.parent / "__pycache__"
        cached = any(base.glob(f"{stem}.{kernels}.nbi"))
    if cached:
        return None
    return (
        f"compiling the {label} with numba (first run only, 15-30 s; the cache "
        f"lives in {base}, NUMBA_CACHE_DIR moves it) ..."
    )


def flight_kernel_module() -> str:  # the campaign's kernels live there too
    """The module whose numba cache holds the flight kernel (a compiled flight is a block
    of one of the lockstep kernel): the cache the compile note looks for."""
    from rpfc.sim.compiled import fly_block_of_one

    return str(fly_block_of_one.__module__)


def note_campaign_compiling(con: Console) -> bool:
    """:func:`note_compiling` for a campaign: its kernels are the lockstep kernel's with
    the vector maths (the campaign's default)."""
    return note_compiling(con, flight_kernel_module(), "campaign kernels", "_runs_py__*vector-*")


def note_compiling(
    con: Console, module: str, label: str = "flight kernels", kernels: str = "*_one*"
) -> bool:
    """Say that numba compiles now (the first run only) and where its cache lives; True
    if it does. ``kernels``: the cache entries of ``module`` the command needs (a glob;
    a single flight's kernels end in ``_one``, the campaign's vector ones in ``vector``)."""
    import importlib.util

    spec = importlib.util.find_spec(module)
    note = compile_note(spec.origin, label, kernels) if spec is not None and spec.origin else None
    if note is not None:
        con.print(f"  {escape(note)}")
    return note is not None


def check_animation_target(target: Path | None) -> None:
    """Refuse a video name rpfc cannot write before any work is done."""
    if target is not None and target.suffix.lower() not in (".mp4", ".gif"):
        from rpfc.errors import ScenarioError

        raise ScenarioError(f"--animation must end in .mp4 or .gif, got {target.name!r}")


def write_animation_cli(con: Console, result: Any, target: Path) -> None:
    """Render the replay video, or explain in one line which extra it needs."""
    from rpfc.errors import ScenarioError
    from rpfc.report.replay import write_animation

    con.print(f"rendering the replay to {escape(str(target))} ...")
    try:
        write_animation(result, target)
    except ImportError as exc:
        raise ScenarioError(
            f"--animation {target.name}: an MP4 needs imageio-ffmpeg "
            f"(pip install 'rpfc[video]'), or write a .gif ({exc.name})"
        ) from exc
    except ValueError as exc:
        raise ScenarioError(str(exc)) from exc
    con.print(f"  wrote {escape(str(target))}")


def _load_folder_flights(folder: Path) -> dict[str, Any]:
    from rpfc.report.archive import load_flight_archive
    from rpfc.report.pages import FLIGHTS_DIR

    flights_dir = folder / FLIGHTS_DIR
    return {p.stem: load_flight_archive(p) for p in sorted(flights_dir.glob("*.npz"))}


def _data_links(folder: Path, patterns: tuple[str, ...]) -> list[tuple[str, Path]]:
    out = []
    for pattern in patterns:
        for p in sorted(folder.glob(pattern)):
            out.append((p.name, p))
    return out


def _view(args: argparse.Namespace, con: Console) -> tuple[Path, Any]:
    """Write the page of ``args.result``; return it and the flight to animate (or None)."""
    from rpfc.errors import ScenarioError
    from rpfc.report import pages
    from rpfc.report.archive import read_json_object
    from rpfc.report.pages import FLIGHTS_DIR

    src: Path = args.result
    if not os.path.lexists(src):
        raise ScenarioError(f"{src} does not exist")
    if not src.is_dir():
        if src.suffix != ".npz":
            raise ScenarioError(
                f"{src} is not a saved flight (.npz): give a flight archive "
                "(rpfc simulate --html writes one), a comparison, campaign or "
                "reproduction folder"
            )
        from rpfc.report.archive import load_flight_archive

        result = load_flight_archive(src)
        page = args.out or src.with_suffix(".html")
        links = _data_links(
            src.parent, (f"{src.stem}.csv", f"{src.stem}.csv.gz", f"{src.stem}.units.json")
        )
        pages.write_flight_page(result, page, data_files=[*links, (src.name, src)])
        return page, result
    if (src / "compare.json").is_file():
        from rpfc.report.compare import (
            comparison_from_flights,
            comparison_markdown_html,
            ratio_caption,
        )

        flights = _load_folder_flights(src)
        if not flights:
            raise ScenarioError(f"{src} has compare.json but no {FLIGHTS_DIR}/*.npz to show")
        cmp = comparison_from_flights(flights)
        page = args.out or src / "compare.html"
        links = _data_links(src, ("compare.json", "compare.md", "compare.png"))
        links += _data_links(src / FLIGHTS_DIR, ("*.npz", "*.csv", "*.csv.gz", "*.units.json"))
        pages.write_comparison_page(
            cmp,
            page,
            table_html=comparison_markdown_html(cmp),
            table_caption=ratio_caption(cmp),
            data_files=links,
        )
        return page, next(iter(flights.values()))
    if (src / "summary.json").is_file() and (src / "results.parquet").is_file():
        from rpfc.report.archive import ArchiveError, read_result_rows
        from rpfc.report.campaign_page import write_campaign_page

        page = args.out or src / "report.html"
        summary = read_json_object(
            src / "summary.json",
            "a campaign summary",
            {"runs": (int,), "controllers": (dict,)},
        )
        rows = read_result_rows(src / "results.parquet")
        try:
            write_campaign_page(src, page, rows=rows, summary=summary)
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
            raise ArchiveError(
                f"{src}: summary.json and results.parquet do not have the shape rpfc writes "
                f"({type(exc).__name__}: {exc})"
            ) from None
        return page, None
    if (src / "runs.json").is_file():
        flights = _load_folder_flights(src)
        if not flights:
            raise ScenarioError(
                f"{src} has runs.json but no {FLIGHTS_DIR}/*.npz: rerun rpfc reproduce "
                "with this version to save the flights"
            )
        page = args.out or src / "interactive.html"
        runs = read_json_object(src / "runs.json", "a reproduction's runs", {"runs": (list,)})
        pages.write_flights_page(
            flights,
            page,
            title=f"rpfc — {len(runs.get('runs', []))} flights of {src.name}",
            data_files=_data_links(src, ("*.md", "*.csv", "runs.json", "report.html")),
        )
        return page, next(iter(flights.values()))
    raise ScenarioError(
        f"{src} holds no result rpfc can show: expected a flight .npz, or a folder with "
        "compare.json, summary.json + results.parquet (a campaign) or runs.json"
    )


def _cmd_view(args: argparse.Namespace) -> int:
    check_animation_target(args.animation)
    con = CleanConsole(highlight=False, soft_wrap=True)
    page, flight = _view(args, con)
    con.print(f"[bold]page: {escape(str(page))}[/]")
    if args.animation:
        if flight is None:
            from rpfc.errors import ScenarioError

            raise ScenarioError("--animation needs a flight (a .npz, comparison or reproduction)")
        write_animation_cli(con, flight, args.animation)
    if args.open:
        import webbrowser

        webbrowser.open(page.resolve().as_uri())
    return 0


def register(sub: Any) -> None:
    """Add ``rpfc view`` to the ``rpfc`` parser."""
    p = sub.add_parser(
        "view",
        help="write (and with --open, open) the interactive page of a saved flight (.npz), "
        "a comparison, a campaign or a reproduction folder",
        description="Write the interactive HTML page of saved results, from their data files "
        "(no flight is flown again): FLIGHT.npz (from rpfc simulate --html) gives FLIGHT.html "
        "with the 3-D replay, time series and settings; a folder of rpfc compare --out gives "
        "compare.html; a campaign folder (results.parquet, summary.json) gives report.html; "
        "a folder of rpfc reproduce gives interactive.html. --open opens the page in the "
        "browser, --animation also renders a flight's replay as .mp4 or .gif.",
    )
    p.add_argument("result", type=Path, help="FLIGHT.npz or a results folder")
    p.add_argument("--out", type=Path, help="page to write (default beside the result)")
    p.add_argument("--open", action="store_true", help="open the page in the web browser")
    p.add_argument(
        "--animation",
        type=Path,
        metavar="FILE",
        help="also render the replay as a video: .mp4 (needs rpfc[video]) or .gif",
    )
    p.set_defaults(func=_cmd_view)


def links_for(paths: Mapping[str, Path]) -> list[tuple[str, Path]]:
    """(label, file) links of a ``{name: path}`` mapping of written files."""
    return [(f"{name}: {p.name}", p) for name, p in paths.items()]
