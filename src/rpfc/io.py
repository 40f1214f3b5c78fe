"""Small I/O helpers: atomic writes so that result files appear whole or not at all.

A temporary file is written beside its target under a recognisable name
(``.TARGET.rpfc-PID-XXXX.tmp``) and renamed onto the target when complete. A run killed
before the rename leaves that temporary behind; the next write to the same target removes
every such file whose writing process is gone. Only regular files are ever replaced: a
symlink, directory, FIFO or device node at the target is refused unless the caller passes
``replace_special=True``. What each error path leaves on disk is described in docs/disk.md.
"""

from __future__ import annotations

import glob
import json
import os
import re
import stat
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from rpfc.errors import ScenarioError

__all__ = [
    "atomic_path",
    "atomic_write_text",
    "check_replaceable",
    "read_toml",
    "remove_stale_temporaries",
    "write_json",
    "write_with",
]

_TMP_TAG = ".rpfc-"
_TMP_PID = re.compile(r"\.rpfc-(\d+)-[^/]*\.tmp\Z")


def _kind(mode: int) -> str:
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


def check_replaceable(path: str | os.PathLike[str], replace_special: bool = False) -> None:
    """Refuse a target that exists and is not a regular file (symlink, directory, FIFO, device).

    Raises
    ------
    ScenarioError
        Naming the path and what it is, unless ``replace_special`` (a directory is always
        refused: it cannot be replaced by a file).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> check_replaceable(d / "new.txt")  # missing: fine
    >>> check_replaceable(d)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: refusing to write ...: it is a directory, not a regular file
    """
    target = Path(path)
    try:
        mode = os.lstat(target).st_mode
    except FileNotFoundError:
        return
    if stat.S_ISREG(mode):
        return
    kind = _kind(mode)
    if stat.S_ISDIR(mode):
        raise ScenarioError(f"refusing to write {target}: it is {kind}, not a regular file")
    if not replace_special:
        raise ScenarioError(
            f"refusing to write {target}: it is {kind}, not a regular file "
            "(only regular files are replaced; remove it or choose another path)"
        )


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def remove_stale_temporaries(path: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporaries of ``path`` left by writers that no longer run; return them.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / ".r.csv.rpfc-999999999-abc.tmp").write_text("half")  # no such pid
    >>> [p.name for p in remove_stale_temporaries(d / "r.csv")]
    ['.r.csv.rpfc-999999999-abc.tmp']
    """
    target = Path(path)
    removed = []
    pattern = str(target.parent / f".{glob.escape(target.name)}{_TMP_TAG}*.tmp")
    for name in glob.glob(pattern, include_hidden=True):
        m = _TMP_PID.search(name)
        if m is None or _pid_alive(int(m.group(1))):
            continue
        p = Path(name)
        try:
            if stat.S_ISREG(os.lstat(p).st_mode):
                p.unlink()
                removed.append(p)
        except FileNotFoundError:  # another process cleaned it first
            pass
    return removed


@contextmanager
def atomic_path(path: str | os.PathLike[str], *, replace_special: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    On any exception the temporary file is removed and ``path`` is left untouched.
    Temporaries left by killed runs are removed first (:func:`remove_stale_temporaries`);
    a target that is not a regular file is refused (:func:`check_replaceable`).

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
    check_replaceable(target, replace_special)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(target)
    fd, tmp_name = tempfile.mkstemp(
        prefix=f".{target.name}{_TMP_TAG}{os.getpid()}-", suffix=".tmp", dir=target.parent
    )
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        check_replaceable(target, replace_special)  # may have appeared meanwhile
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(
    path: str | os.PathLike[str], text: str, *, replace_special: bool = False
) -> Path:
    """Write ``text`` to ``path`` atomically; return the path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = atomic_write_text(pathlib.Path(tempfile.mkdtemp()) / "x.txt", "1")
    >>> p.read_text()
    '1'
    """
    with atomic_path(path, replace_special=replace_special) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json(path: str | os.PathLike[str], data: Any, *, replace_special: bool = False) -> Path:
    """Write ``data`` as indented JSON, atomically.

    Examples
    --------
    >>> import tempfile, pathlib, json
    >>> p = write_json(pathlib.Path(tempfile.mkdtemp()) / "x.json", {"a": 1})
    >>> json.loads(p.read_text())
    {'a': 1}
    """
    text = json.dumps(data, indent=2, allow_nan=False) + "\n"
    return atomic_write_text(path, text, replace_special=replace_special)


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
    path: str | os.PathLike[str],
    writer: Callable[[IO[Any]], None],
    mode: str = "w",
    *,
    replace_special: bool = False,
) -> Path:
    """Open a temporary file, let ``writer`` fill it, then rename it onto ``path``."""
    with atomic_path(path, replace_special=replace_special) as tmp, open(tmp, mode) as fh:
        writer(fh)
    return Path(path)
