"""The error boundary of the ``rpfc`` command: every failure becomes one line on stderr
and a documented exit code (docs/failures.md); warnings become one line each.

The exit code lives with the error type (``RpfcError.exit_code``); the exceptions that
are not rpfc's own (``OSError``, ``MemoryError``, ...) are translated here, once.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NoReturn

from rpfc.errors import (
    EXIT_BAD_INPUT,
    EXIT_ENVIRONMENT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_RESOURCE_BUDGET,
    RpfcError,
)

__all__ = ["OneLineParser", "failure", "input_file", "one_line_warnings", "output_file"]

#: Optional dependencies (top-level module name) -> the extra that installs them.
OPTIONAL_EXTRAS = {
    "osqp": "baselines",
    "dask": "distributed",
    "distributed": "distributed",
    "control": "control",
}


def _line(text: object) -> str:
    """One line: newlines folded, never empty."""
    s = " ".join(str(text).split())
    return s or "(no message)"


def failure(exc: BaseException) -> tuple[int, str]:
    """The exit code and the one-line message of an exception that ended a command."""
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
    if isinstance(exc, MemoryError):
        return EXIT_RESOURCE_BUDGET, (
            f"out of memory ({_line(exc) if str(exc) else 'MemoryError'}); ask for less "
            "(shorter flights, fewer runs) or see docs/failures.md"
        )
    if isinstance(exc, UnicodeDecodeError):
        return EXIT_BAD_INPUT, (
            f"the input is not UTF-8 text: byte {exc.object[exc.start : exc.start + 1]!r} "
            f"at position {exc.start}"
        )
    if isinstance(exc, RecursionError):
        return EXIT_BAD_INPUT, "the input is nested too deeply"
    if isinstance(exc, ValueError) and "integer string conversion" in str(exc):
        return EXIT_BAD_INPUT, f"an integer in the input has too many digits ({_line(exc)})"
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
    """Show each Python warning as ``rpfc COMMAND: warning: CATEGORY: message``."""

    def show(message: Any, category: type[Warning], *_: Any, **__: Any) -> None:
        print(f"rpfc {command}: warning: {category.__name__}: {_line(message)}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and exit 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {_line(message)} (see {self.prog} -h)\n")


def input_file(text: str) -> Path:
    """An input path: an existing, readable regular file (not a folder, not a device)."""
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"no such file: {text}")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"not a regular file: {text}")
    try:
        with path.open("rb") as fh:
            fh.read(1)
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"cannot read {text}: {exc.strerror or errno.errorcode.get(exc.errno or 0, exc)}"
        ) from None
    return path


def output_file(text: str) -> Path:
    """An output file path: not an existing folder."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"is a folder, not a file: {text}")
    return path


def output_folder(text: str) -> Path:
    """An output folder path: not an existing file."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"exists and is not a folder: {text}")
    return path


def positive_int(text: str) -> int:
    """A positive integer option (``--workers``, ``--chunk-size``)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def memory_size(text: str) -> int:
    """A ``--memory-budget`` size (bytes, or 512M, 4G)."""
    from rpfc.budget import parse_size

    try:
        return parse_size(text, "--memory-budget")
    except RpfcError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
