"""What writers killed mid-command leave behind, and its cleanup: the names rpfc gives its
temporaries (``.TARGET.rpfc-PID-XXXXXXXX.tmp``, beside their target) and its staging
folders (``.rpfc-staging-PID-XXXXXXXX``, in an output folder), each carrying the writer's
process id, so that a later command removes those of processes that no longer run.
:mod:`rpfc._outputs` stages and moves the files; what each error path leaves on disk is
described in docs/disk.md.
"""

from __future__ import annotations

import contextlib
import glob
import os
import re
import shutil
import stat
import tempfile
from pathlib import Path

__all__ = [
    "STAGING_TAG",
    "real_place",
    "remove_stale_staging",
    "remove_stale_temporaries",
    "temporary_beside",
]

_TMP_TAG = ".rpfc-"
_TMP_PID = re.compile(r"\.rpfc-(\d+)-[^/]*\.tmp\Z")
_TMP_NAME = re.compile(r"\A\.(.+)\.rpfc-\d+-[a-z0-9_]+(?:\.bak)?\.tmp\Z")
STAGING_TAG = ".rpfc-staging-"
_STAGING_PID = re.compile(r"\A\.rpfc-staging-(\d+)-[^/]+\Z")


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
    pattern = str(target.parent / f"{glob.escape(_tmp_prefix(target.name))}{_TMP_TAG}*.tmp")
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


def remove_stale_staging(folder: str | os.PathLike[str]) -> list[Path]:
    """Remove the staging folders (``.rpfc-staging-PID-XXXXXXXX``) that runs killed
    before their end left in the output folder ``folder``; return them. The staging
    folder of a process that still runs is left alone.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> (d / ".rpfc-staging-999999999-abc").mkdir()  # no such pid
    >>> [p.name for p in remove_stale_staging(d)]
    ['.rpfc-staging-999999999-abc']
    """
    removed: list[Path] = []
    try:
        names = os.listdir(folder)
    except (FileNotFoundError, NotADirectoryError):
        return removed
    for name in names:
        m = _STAGING_PID.match(name)
        if m is None or _pid_alive(int(m.group(1))):
            continue
        p = Path(folder, name)
        with contextlib.suppress(FileNotFoundError):
            if stat.S_ISDIR(os.lstat(p).st_mode):  # never a link's target
                shutil.rmtree(p, ignore_errors=True)
                removed.append(p)
    return removed


def _tmp_prefix(name: str) -> str:
    """The temporaries' prefix of a file ``name``; a name too long to carry the suffix
    (file names are at most 255 bytes) is shortened, by whole characters."""
    prefix = f".{name}"
    while len(f"{prefix}{_TMP_TAG}{os.getpid()}-XXXXXXXX.bak.tmp".encode()) > 255:
        prefix = prefix[:-1]
    return prefix if prefix == f".{name}" else f"{prefix}~"


def temporary_beside(target: Path, suffix: str = ".tmp") -> Path:
    """A new empty file ``.TARGET.rpfc-PID-XXXXXXXX{suffix}`` in ``target``'s folder (the
    one place rpfc names its temporaries: :func:`remove_stale_temporaries` finds those of
    killed writers by this name); made with mode 0600 (``mkstemp``), closed.

    Examples
    --------
    >>> import tempfile, pathlib, os
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> tmp = temporary_beside(d / "r.csv")
    >>> tmp.name.startswith(".r.csv.rpfc-%d-" % os.getpid()), tmp.name.endswith(".tmp")
    (True, True)
    """
    fd, name = tempfile.mkstemp(
        prefix=f"{_tmp_prefix(target.name)}{_TMP_TAG}{os.getpid()}-",
        suffix=suffix,
        dir=target.parent,
    )
    os.close(fd)
    return Path(name)


def real_place(path: str | os.PathLike[str]) -> str:
    """The path a user asked for, named by a path of rpfc's own: a file in a staging
    folder (``.rpfc-staging-PID-XXXXXXXX``) named by its place in the output folder, a
    temporary (``.NAME.rpfc-PID-XXXXXXXX.tmp``) by its target; any other path unchanged.
    For the messages: a write error names the user's file, never rpfc's hidden ones.

    Examples
    --------
    >>> real_place("out/.rpfc-staging-12-abc/flights/.r.csv.rpfc-12-x1y2.tmp")
    'out/flights/r.csv'
    >>> real_place("out/r.csv")
    'out/r.csv'
    """
    text = os.fspath(path)
    parts = [p for p in Path(text).parts if not _STAGING_PID.match(p)]
    if not parts:
        return text
    m = _TMP_NAME.match(parts[-1])
    if m is not None:
        parts[-1] = m.group(1)
    return str(Path(*parts))
