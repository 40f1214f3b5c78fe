"""Small I/O helpers: atomic writes so that result files appear whole or not at all."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_path", "atomic_write_text", "read_toml", "write_json"]


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    On any exception the temporary file is removed and ``path`` is left untouched.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "a.txt") as tmp:
    ...     _ = tmp.write_text("hello")
    >>> (d / "a.txt").read_text()
    'hello'
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically; return the path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = atomic_write_text(pathlib.Path(tempfile.mkdtemp()) / "x.txt", "1")
    >>> p.read_text()
    '1'
    """
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json(path: str | os.PathLike[str], data: Any) -> Path:
    """Write ``data`` as indented JSON, atomically.

    Examples
    --------
    >>> import tempfile, pathlib, json
    >>> p = write_json(pathlib.Path(tempfile.mkdtemp()) / "x.json", {"a": 1})
    >>> json.loads(p.read_text())
    {'a': 1}
    """
    return atomic_write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def read_toml(path: str | os.PathLike[str], error: type[Exception], what: str) -> dict[str, Any]:
    """Parse a TOML file; a missing file or bad TOML raises ``error`` naming ``what``.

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
        with target.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError as exc:
        raise error(f"{what} file not found: {target}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{target} is not valid TOML: {exc}") from exc


def write_with(
    path: str | os.PathLike[str], writer: Callable[[IO[Any]], None], mode: str = "w"
) -> Path:
    """Open a temporary file, let ``writer`` fill it, then rename it onto ``path``."""
    with atomic_path(path) as tmp, open(tmp, mode) as fh:
        writer(fh)
    return Path(path)
