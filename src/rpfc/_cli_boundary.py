"""The error boundary of the ``rpfc`` command: every failure becomes one line on stderr
and a documented exit code (docs/failures.md); warnings become one line each.

The exit code lives with the error type (``RpfcError.exit_code``); the exceptions that
are not rpfc's own (``OSError``, ``MemoryError``, ...) are translated here, once.
"""

from __future__ import annotations

import argparse
import asyncio
import concurrent.futures
import contextlib
import errno
import math
import re
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NoReturn

from rich.console import Console

from rpfc.errors import (
    EXIT_BAD_INPUT,
    EXIT_ENVIRONMENT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_RESOURCE_BUDGET,
    RpfcError,
)
from rpfc.io import check_replaceable

__all__ = [
    "CleanConsole",
    "OneLineParser",
    "check_paths",
    "clean",
    "failure",
    "input_path",
    "memory_size",
    "one_line_warnings",
    "output_roots",
]

#: Optional dependencies (top-level module name) -> the extra that installs them.
OPTIONAL_EXTRAS = {
    "osqp": "baselines",
    "dask": "distributed",
    "distributed": "distributed",
    "control": "control",
    "optuna": "tune",
}


#: Characters that drive a terminal (C0 and C1 controls, DEL) or reorder its text (the
#: bidirectional overrides): never printed as they are.
_CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


def clean(text: object) -> str:
    r"""``text`` with every terminal control character shown as its escape (``\x1b``):
    a file name, key or scenario name cannot retitle, clear or recolour the terminal.

    Examples
    --------
    >>> clean("a\x1b]0;PWN\x07b")
    'a\\x1b]0;PWN\\x07b'
    """

    def shown(m: re.Match[str]) -> str:
        c = ord(m.group())
        return f"\\x{c:02x}" if c < 0x100 else f"\\u{c:04x}"

    return _CONTROL.sub(shown, str(text))


class CleanConsole(Console):
    """A rich console that prints every string argument :func:`clean` (tabs and newlines
    kept)."""

    def print(self, *objects: Any, **kwargs: Any) -> None:
        super().print(*(clean(o) if isinstance(o, str) else o for o in objects), **kwargs)


def _line(text: object) -> str:
    """One line: newlines folded, control characters shown escaped, never empty."""
    s = " ".join(clean(text).split())
    return s or "(no message)"


def failure(exc: BaseException, source: Path | None = None) -> tuple[int, str]:
    """The exit code and the one-line message of an exception that ended a command;
    ``source`` is the command's input file, named by the messages about its text."""
    text = str(source) if source is not None else "the input"
    if isinstance(exc, RpfcError):
        return exc.exit_code, _line(exc)
    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPTED, "interrupted"
    if isinstance(exc, ImportError):
        top = (exc.name or "").partition(".")[0]
        extra = OPTIONAL_EXTRAS.get(top)
        if extra is not None:
            return EXIT_BAD_INPUT, (
                f"this needs the optional module {exc.name!r}: pip install 'rpfc[{extra}]'"
            )
        return EXIT_INTERNAL, (
            f"broken installation: {_line(exc)} (reinstall rpfc; rerun with --debug for "
            "the traceback)"
        )
    if isinstance(exc, MemoryError):
        return EXIT_RESOURCE_BUDGET, (
            f"out of memory ({_line(exc) if str(exc) else 'MemoryError'}); ask for less "
            "(shorter flights, fewer runs) or see docs/failures.md"
        )
    if isinstance(exc, UnicodeDecodeError):
        return EXIT_BAD_INPUT, (
            f"{text} is not UTF-8 text: byte {exc.object[exc.start : exc.start + 1]!r} "
            f"at position {exc.start}"
        )
    if isinstance(exc, RecursionError):
        return EXIT_BAD_INPUT, f"{text} is nested too deeply"
    if isinstance(exc, ValueError) and "integer string conversion" in str(exc):
        return EXIT_BAD_INPUT, (
            f"an integer in {text} has more than {sys.get_int_max_str_digits()} digits"
        )
    if isinstance(exc, OverflowError):  # a number of the input too large for a float
        return EXIT_BAD_INPUT, (
            f"a number in {text} is out of range ({_line(exc)}); give values a float can hold"
        )
    if isinstance(exc, ZeroDivisionError):
        return EXIT_BAD_INPUT, (
            f"a value in {text} gives a division by zero ({_line(exc)}); check the zeros "
            "and the tiny values of the file"
        )
    if isinstance(exc, (asyncio.CancelledError, concurrent.futures.CancelledError)):
        return EXIT_ENVIRONMENT, (
            f"the computation was cancelled ({type(exc).__name__}: {_line(exc)}): the "
            "scheduler or its workers were lost; finished chunks are kept, rerun with --resume"
        )
    if isinstance(exc, concurrent.futures.BrokenExecutor):
        return EXIT_ENVIRONMENT, (
            f"a worker process died ({_line(exc)}); finished chunks are kept, rerun with --resume"
        )
    if isinstance(exc, OSError):
        where = f": {exc.filename}" if exc.filename else ""
        reason = exc.strerror or _line(exc) or type(exc).__name__
        if isinstance(exc, TimeoutError) and not exc.strerror:
            reason = f"timed out ({_line(exc) if str(exc) else 'no answer'})"
        return EXIT_ENVIRONMENT, f"{reason}{where}"
    return EXIT_INTERNAL, (
        f"internal error {type(exc).__name__}: {_line(exc)} (a bug: please report it; "
        "rerun with --debug for the traceback)"
    )


@contextlib.contextmanager
def one_line_warnings(command: str) -> Iterator[None]:
    """Format each Python warning shown as ``rpfc COMMAND: warning: CATEGORY: message``
    (one line, no source line). Replaces ``warnings.formatwarning`` only, so a caller
    that records warnings (``catch_warnings(record=True)``) still gets them."""

    def one_line(message: Any, category: type[Warning], *_: Any, **__: Any) -> str:
        return f"rpfc {command}: warning: {category.__name__}: {_line(message)}\n"

    saved = warnings.formatwarning
    warnings.formatwarning = one_line
    try:
        yield
    finally:
        warnings.formatwarning = saved


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and exit 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {_line(message)} (see {self.prog} -h)\n")


def _input_file(path: Path) -> None:
    """An input path that exists must be a readable regular file (not a folder, a device
    or a FIFO: refused at once, never waited on); a missing one is reported by its loader."""
    from rpfc.inputs import open_input

    try:
        with open_input(path, RpfcError, "the input") as fh:
            fh.read(1)
    except FileNotFoundError:
        return
    except OSError as exc:
        reason = exc.strerror or errno.errorcode.get(exc.errno or 0, str(exc))
        raise RpfcError(f"cannot read {path}: {reason}") from None


def _output_file(path: Path) -> None:
    """An output file may be new or a regular file: never a folder, a symlink, a FIFO or
    a device (refused before the work, by the same rule the atomic writer applies)."""
    check_replaceable(path)


def _output_folder(path: Path) -> None:
    if path.exists() and not path.is_dir():
        raise RpfcError(f"{path} exists and is not a folder")


#: The subcommands whose ``--out`` is a folder (``rpfc view --out`` is a page).
FOLDER_OUT = frozenset({"reproduce", "campaign", "export-c", "compare", "tune"})
#: The output-file options of the subcommands.
_OUTPUT_FILES = ("json", "csv", "plot", "html", "animation")

#: The path arguments of the subcommands and their check (before any work).
_PATH_CHECKS = {
    "file": _input_file,
    "scenario": _input_file,
    "campaign": _input_file,
    **dict.fromkeys(_OUTPUT_FILES, _output_file),
    "out": _output_folder,
}


def output_roots(args: argparse.Namespace) -> list[Path]:
    """The output folders of a command: its ``--out`` folder and the folder of each
    output file (resolved once by the writer; no link below them is followed)."""
    roots = []
    for name in (*_OUTPUT_FILES, "out"):
        value = getattr(args, name, None)
        if isinstance(value, Path):
            folder = name == "out" and args.command in FOLDER_OUT
            roots.append(value if folder else value.parent)
    return roots


def input_path(args: argparse.Namespace) -> Path | None:
    """The input file of a command, if it has one."""
    for name in ("file", "scenario", "campaign"):
        value = getattr(args, name, None)
        if isinstance(value, Path):
            return value
    return None


def check_paths(args: argparse.Namespace) -> None:
    """Refuse, naming the path, an input that is not a readable file or an output that
    is of the wrong kind (a folder as ``--json``, a file as ``--out``)."""
    for name, check in _PATH_CHECKS.items():
        value = getattr(args, name, None)
        if isinstance(value, Path):
            if name == "out" and args.command not in FOLDER_OUT:
                check = _output_file
            check(value)


def positive_int(text: str) -> int:
    """A positive integer option (``--workers``, ``--chunk-size``)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def positive_seconds(text: str) -> float:
    """A positive, finite duration option in seconds (``--connect-timeout``)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text}")
    return value


def memory_size(text: str) -> int:
    """A ``--memory-budget`` size (bytes, or 512M, 4G)."""
    from rpfc.budget import parse_size

    try:
        return parse_size(text, "--memory-budget")
    except RpfcError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
