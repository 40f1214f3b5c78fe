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
    "remove_stale_staging",
    "remove_stale_temporaries",
    "temporary_beside",
]

_TMP_TAG = ".rpfc-"
_TMP_PID = re.compile(r"\.rpfc-(\d+)-[^/]*\.tmp\Z")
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
