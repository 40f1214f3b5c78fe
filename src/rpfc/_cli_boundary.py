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
import os
import re
import shlex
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
from rpfc.io import check_replaceable, figure_format, real_place

__all__ = [
    "CleanConsole",
    "OneLineParser",
    "check_distinct_outputs",
    "check_paths",
    "clean",
    "close_stdout",
    "failure",
    "input_path",
    "memory_size",
    "non_negative_int",
    "one_line_warnings",
    "output_roots",
    "shell_path",
    "stdout_closed",
    "write_stdout",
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
    kept). When its reader closes standard output (``rpfc simulate ... | head -1``) the
    command goes on quietly (:func:`close_stdout`): its output files do not depend on it."""

    def print(self, *objects: Any, **kwargs: Any) -> None:
        super().print(*(clean(o) if isinstance(o, str) else o for o in objects), **kwargs)

    def on_broken_pipe(self) -> None:
        """Stop printing and go on (rich's default ends the process with exit code 1)."""
        self.quiet = True
        close_stdout()


#: Whether the running command's standard output was closed by its reader.
_STDOUT = {"closed": False}


def close_stdout() -> None:
    """Standard output's reader went away: the rest of what the command prints, and
    Python's flush at exit, go to ``os.devnull`` (the Python docs' note on SIGPIPE), and
    :func:`stdout_closed` is true until the next command."""
    _STDOUT["closed"] = True
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a file (a test's capture)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


def write_stdout(text: str) -> None:
    """Write ``text`` to standard output and flush it; a closed one is noted
    (:func:`close_stdout`), never an error."""
    if _STDOUT["closed"]:
        return
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:
        close_stdout()


def stdout_closed(reset: bool = False) -> bool:
    """Whether the running command's standard output was closed (:func:`close_stdout`);
    ``reset`` forgets it (a new command starts)."""
    closed = _STDOUT["closed"]
    if reset:
        _STDOUT["closed"] = False
    return closed


def shell_path(path: object) -> str:
    """``path`` as one word of a shell command printed for the user to paste: quoted when
    it holds a space, a quote or another character the shell reads (:func:`shlex.quote`),
    and ``./``-prefixed when it starts with ``-`` (never read as an option).

    Examples
    --------
    >>> print(shell_path("out/c"), shell_path("sp ace/q'x"), shell_path("-o"))
    out/c 'sp ace/q'"'"'x' ./-o
    """
    text = str(path)
    if text.startswith("-"):
        text = f"./{text}"
    return shlex.quote(text)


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
    if isinstance(exc, OSError):  # a staged file is named by its place (the user's path)
        where = f": {real_place(exc.filename)}" if exc.filename else ""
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


def _figure_file(path: Path) -> None:
    """A figure (``--plot``): an output file whose suffix names a figure format."""
    figure_format(path, "--plot")
    _output_file(path)


def _output_folder(path: Path) -> None:
    """An output folder may be new or a folder: never a file, nor below a file, nor in a
    folder this process may not write (refused before the work: a Monte Carlo of minutes
    used to fail at its first write)."""
    if path.exists() and not path.is_dir():
        raise RpfcError(f"{path} exists and is not a folder")
    if path.is_dir():
        return
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise RpfcError(f"cannot make the folder {path}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise RpfcError(f"cannot make the folder {path}: {parent} is not writable")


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
    "plot": _figure_file,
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
    """Refuse, naming the path, an input that is not a readable file, an output that
    is of the wrong kind (a folder as ``--json``, a file as ``--out``, ``--plot`` in no
    figure format) or two outputs that are one file (:func:`check_distinct_outputs`)."""
    for name, check in _PATH_CHECKS.items():
        value = getattr(args, name, None)
        if isinstance(value, Path):
            if name == "out" and args.command not in FOLDER_OUT:
                check = _output_file
            check(value)
    check_distinct_outputs(args)


def _output_files(args: argparse.Namespace) -> list[tuple[str, Path]]:
    """(option, file) of every output file a command's options name: the output-file
    options, ``--out`` where it is a file (``rpfc view``), and the files ``rpfc simulate``
    writes beside them (the flight files beside ``--html PAGE``, the column units beside
    ``--csv``)."""
    files = []
    for name in (*_OUTPUT_FILES, "out"):
        value = getattr(args, name, None)
        if not isinstance(value, Path) or (name == "out" and args.command in FOLDER_OUT):
            continue
        option = f"--{name}"
        files.append((option, value))
        if name == "html" and args.command == "simulate":
            for suffix in (".npz", ".csv", ".units.json"):
                beside = value.parent / f"{value.stem}{suffix}"  # as save_flight_files names it
                files.append((f"{option} (its {suffix} beside it)", beside))
        if name == "csv" and args.command == "simulate":  # a flight's column units sidecar
            stem = Path(value.stem).stem if value.suffix == ".gz" else value.stem
            files.append(
                (f"{option} (its .units.json beside it)", value.with_name(f"{stem}.units.json"))
            )
    return files


def _same_file(a: Path, b: Path) -> bool:
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)  # hard links of one file
    except OSError:  # one of them does not exist yet
        return False


def check_distinct_outputs(args: argparse.Namespace) -> None:
    """Refuse two output options that name one file (after resolving the paths: ``a.out``
    and ``./d/../a.out``, a link to it, a hard link), naming both options: the second
    write would silently replace the first."""
    files = _output_files(args)
    for i, (option, path) in enumerate(files):
        for other, earlier in files[:i]:
            if _same_file(path, earlier):
                raise RpfcError(
                    f"{other} and {option} name the same file {os.path.realpath(path)}; "
                    "give each output its own path"
                )


def _whole_number(text: str, low: int, what: str) -> int:
    """``text`` as an integer ``>= low``, else argparse's error saying ``what`` it must be."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"must be {what}, got {value}")
    return value


def positive_int(text: str) -> int:
    """A positive integer option (``--workers``, ``--chunk-size``)."""
    return _whole_number(text, 1, "a positive integer")


def non_negative_int(text: str) -> int:
    """A whole number >= 0 (``rpfc compare --monte-carlo``, ``--seed``)."""
    return _whole_number(text, 0, "a whole number >= 0")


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
