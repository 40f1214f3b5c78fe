"""The one input reader: regular files only, size-capped before parsing.

An input (scenario, design, campaign or tune file, a base scenario or design it names, a
campaign manifest or chunk, a saved result) is opened without waiting (a FIFO with no
writer is refused, not waited on), checked to be a regular file (a FIFO, device or folder
is refused at once, exit 2, naming the path) and read only up to a cap.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from rpfc.errors import ScenarioError

__all__ = ["MAX_TEXT_BYTES", "kind_of", "open_input", "read_input", "read_toml"]


def kind_of(mode: int) -> str:
    """What a file of ``mode`` (from ``os.lstat``) is, in words ("a FIFO")."""
    for test, kind in (
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return kind
    return "not a regular file"


#: The largest text input (TOML, JSON) read, bytes: far above any real file, far below
#: what would hold the machine up parsing it.
MAX_TEXT_BYTES = 16 * 1024**2


@contextmanager
def open_input(
    path: str | os.PathLike[str], error: type[Exception] = ScenarioError, what: str = "input"
) -> Iterator[IO[bytes]]:
    """Open an input for reading, refusing at once (``error``, naming the path) anything
    but a regular file: a FIFO is not waited on, a device or a folder is not read.

    Raises
    ------
    FileNotFoundError
        The path does not exist (the callers name what was missing).

    Examples
    --------
    >>> import tempfile
    >>> with open_input(tempfile.mkdtemp()) as fh:
    ...     pass
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: ... is a directory, not a regular file (input)
    """
    target = Path(path)
    # O_NONBLOCK: opening a FIFO with no writer would otherwise wait forever
    fd = os.open(target, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise error(f"{target} is {kind_of(mode)}, not a regular file ({what})")
        os.set_blocking(fd, True)
        fh = os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
    with fh:
        yield fh


def read_input(
    path: str | os.PathLike[str],
    error: type[Exception] = ScenarioError,
    what: str = "input",
    limit: int = MAX_TEXT_BYTES,
) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (checked before reading,
    and again while reading: a file that grows is cut off), else ``error`` naming it."""
    with open_input(path, error, what) as fh:
        size = os.fstat(fh.fileno()).st_size
        data = fh.read(limit + 1) if size <= limit else b""
        if size > limit or len(data) > limit:
            raise error(
                f"{path} is larger than the {limit / 1024**2:.0f} MiB rpfc reads as a {what} "
                "file; is it the right file?"
            )
    return data


def read_toml(path: str | os.PathLike[str], error: type[Exception], what: str) -> dict[str, Any]:
    """Parse a TOML file; a missing file or bad TOML raises ``error`` naming ``what``;
    only a regular file of at most :data:`MAX_TEXT_BYTES` is read (:func:`read_input`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a.toml"
    >>> _ = p.write_text("x = 1")
    >>> read_toml(p, ValueError, "scenario")
    {'x': 1}
    >>> read_toml(p.with_name("missing.toml"), ValueError, "scenario")
    Traceback (most recent call last):
    ...
    ValueError: scenario file not found: ...missing.toml
    """
    import tomllib

    target = Path(path)
    try:
        raw = read_input(target, error, what)
    except FileNotFoundError as exc:
        raise error(f"{what} file not found: {target}") from exc
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{target} is not valid TOML: {exc}") from exc
