"""The output folders of a running command: links below them refused, every write staged
in a hidden folder and moved into place at the end (:func:`output_transaction`), and the
check that a target is a regular file. The writers themselves are in :mod:`rpfc.io`; what
each error path leaves on disk is described in docs/disk.md.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import sys
import tempfile
import threading
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rpfc._leftovers import (
    STAGING_TAG,
    real_place,
    remove_stale_staging,
    remove_stale_temporaries,
    temporary_beside,
)
from rpfc.errors import EnvironmentFailureError, ScenarioError
from rpfc.inputs import kind_of

__all__ = [
    "add_output_root",
    "check_replaceable",
    "current_glob",
    "current_path",
    "ensure_dir",
    "move_into_place",
    "output_path",
    "output_transaction",
    "real_place",
    "remove_stale_staging",
    "remove_stale_temporaries",
    "temporary_beside",
]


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
    real = _real_target(target)
    if real is not None:  # a staged file: what it will replace is checked too
        check_replaceable(real, replace_special)
    try:
        mode = os.lstat(target).st_mode
    except FileNotFoundError:
        return
    if stat.S_ISREG(mode):
        return
    kind = kind_of(mode)
    if stat.S_ISDIR(mode):
        raise ScenarioError(f"refusing to write {target}: it is {kind}, not a regular file")
    if not replace_special:
        raise ScenarioError(
            f"refusing to write {target}: it is {kind}, not a regular file "
            "(only regular files are replaced; remove it or choose another path)"
        )


class _Journal:
    """What the running command has written: its staging folders (one per output
    folder, moved into place at the end) and, outside every output folder, the files it
    replaced or created (undone whole if the command fails)."""

    def __init__(self, roots: list[Path]) -> None:
        self.lock = threading.RLock()
        self.roots: list[tuple[str, Path]] = []
        self.staging: dict[Path, Path] = {}  # resolved root -> its staging folder
        self.new_files: list[Path] = []
        self.backups: list[tuple[Path, Path]] = []  # (backup, target)
        self.new_dirs: list[Path] = []
        for root in roots:
            self.add_root(root)

    def add_root(self, root: Path) -> None:
        given = os.path.abspath(root)
        real = Path(os.path.realpath(given))  # resolved once: a link AT the root is the user's
        with self.lock:
            self.roots.append((given, real))
            self.roots.sort(key=lambda r: -len(r[0]))  # the deepest root first

    def locate(self, target: Path) -> tuple[Path, tuple[str, ...]] | None:
        """(resolved root, parts below it) of ``target``, or None outside every root."""
        absolute = os.path.abspath(target)
        for given, real in self.roots:
            for base in (given, str(real)):
                if absolute == base or absolute.startswith(base.rstrip(os.sep) + os.sep):
                    rel = os.path.relpath(absolute, base)
                    return real, () if rel == "." else tuple(Path(rel).parts)
        return None

    def staged(self, root: Path) -> Path:
        """The staging folder of ``root``, made (with ``root`` itself) on first use;
        staging folders of killed runs found there are removed first."""
        with self.lock:
            folder = self.staging.get(root)
            if folder is not None:
                return folder
            _make_dirs(root, self)
            remove_stale_staging(root)
            folder = Path(tempfile.mkdtemp(prefix=f"{STAGING_TAG}{os.getpid()}-", dir=root))
            self.staging[root] = folder
            return folder


_journal: _Journal | None = None


def _state() -> dict[str, Any]:
    """The namespace holding the running command's journal: that of the module registered
    as ``rpfc.io`` (one journal even if this file was imported twice, as a test runner's
    doctest collection does)."""
    module = sys.modules.get(__name__)
    return vars(module) if module is not None else globals()


def _active() -> _Journal | None:
    journal: _Journal | None = _state().get("_journal")
    return journal


def _refuse_link_below(root: Path, parts: tuple[str, ...], target: Path, folder: bool) -> Path:
    """``root / parts`` after checking that no existing folder below ``root`` is a link or
    not a folder (a link inside an output folder is never followed)."""
    here = root
    try:
        mode = os.stat(root).st_mode
    except FileNotFoundError:
        return root.joinpath(*parts)
    if not stat.S_ISDIR(mode):
        raise ScenarioError(f"refusing to write {target}: {root} is not a folder")
    for part in parts if folder else parts[:-1]:
        here = here / part
        try:
            mode = os.lstat(here).st_mode
        except FileNotFoundError:
            return root.joinpath(*parts)
        if not stat.S_ISDIR(mode):
            raise ScenarioError(
                f"refusing to write {target}: {here} is {kind_of(mode)}, not a folder "
                "(links inside an output folder are never followed; remove it)"
            )
    return root.joinpath(*parts)


def _make_dirs(folder: Path, journal: _Journal | None, durable: bool = False) -> None:
    """Create ``folder`` and its missing parents, recording them in ``journal`` (removed
    again if the command fails) unless ``durable``."""
    missing = []
    here = folder
    while True:
        try:
            mode = os.stat(here).st_mode  # links below an output folder were refused before
        except FileNotFoundError:
            missing.append(here)
            here = here.parent
            continue
        if not stat.S_ISDIR(mode):
            raise ScenarioError(f"refusing to write into {folder}: {here} is {kind_of(mode)}")
        break
    for d in reversed(missing):
        try:
            os.mkdir(d)
        except FileExistsError:
            continue
        if journal is not None and not durable:
            with journal.lock:
                journal.new_dirs.append(d)


def _staged_parts(journal: _Journal, root: Path, parts: tuple[str, ...]) -> bool:
    """Whether ``root / parts`` is already inside the command's staging folder of ``root``."""
    folder = journal.staging.get(root)
    return bool(parts) and folder is not None and parts[0] == folder.name


def output_path(
    path: str | os.PathLike[str], *, folder: bool = False, durable: bool = False
) -> Path:
    """Where a write to ``path`` lands: inside an output folder of the running command
    (:func:`output_transaction`), its place in the command's staging folder, after
    refusing every link, FIFO or device on the way in the output folder itself (``path``
    too if it is a ``folder``); with ``durable`` (resumable state) the path below the
    output folder resolved once, written in place; elsewhere ``path`` itself."""
    target = Path(path)
    journal = _active()
    found = journal.locate(target) if journal is not None else None
    if journal is None or found is None:
        return target
    root, parts = found
    if _staged_parts(journal, root, parts):
        return root.joinpath(*parts)
    real = _refuse_link_below(root, parts, target, folder) if parts else root
    if durable:
        return real
    try:
        staging = journal.staged(root)
    except OSError as exc:  # named by the user's path, not the staging folder's
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise EnvironmentFailureError(
            f"cannot write {target}: making a file in {root} failed: {reason}"
        ) from exc
    return staging.joinpath(*parts)


def _real_target(path: Path) -> Path | None:
    """The place in its output folder of a path inside the running command's staging
    folder (None for any other path)."""
    journal = _active()
    found = journal.locate(path) if journal is not None else None
    if journal is None or found is None:
        return None
    root, parts = found
    return root.joinpath(*parts[1:]) if _staged_parts(journal, root, parts) else None


def current_path(path: str | os.PathLike[str]) -> Path:
    """Where an output of the running command is now: its staged copy if the command has
    written it (it is moved into place when the command ends), else ``path`` itself. For
    a command that reads back what it wrote (a figure embedded in its report).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from rpfc.io import atomic_write_text
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with output_transaction([d]):
    ...     _ = atomic_write_text(d / "fig.txt", "new")
    ...     current_path(d / "fig.txt").read_text(), (d / "fig.txt").exists()
    ('new', False)
    """
    target = Path(path)
    staged = _staged_place(target)
    return staged if staged is not None and os.path.lexists(staged) else target


def _staged_place(target: Path) -> Path | None:
    """The place of ``target`` in the running command's staging folder, if it has one."""
    journal = _active()
    found = journal.locate(target) if journal is not None else None
    if journal is None or found is None:
        return None
    root, parts = found
    staging = journal.staging.get(root)
    if staging is None or _staged_parts(journal, root, parts):
        return None
    return staging.joinpath(*parts)


def current_glob(folder: str | os.PathLike[str], pattern: str) -> list[Path]:
    """The entries of ``folder`` matching ``pattern``, as they will be when the running
    command ends: those already there and those it has staged, by their real path
    (sorted; read them through :func:`current_path`)."""
    base = Path(folder)
    names = {p.name for p in base.glob(pattern)}
    staged = _staged_place(base)
    if staged is not None:
        names |= {p.name for p in staged.glob(pattern)}
    return [base / n for n in sorted(names)]


def ensure_dir(path: str | os.PathLike[str], *, durable: bool = False) -> Path:
    """Create the folder ``path`` (and its parents) if missing; return it.

    Inside an output folder of a running command the folder is made in the command's
    staging folder (moved into place when the command succeeds) unless ``durable`` (a
    campaign's resumable state: made in place and kept); the path returned is still the
    folder's place in the output folder, so paths built on it name the real outputs (the
    writers stage them). Elsewhere a folder made by a command that then fails is removed
    again. An existing link or file on the way is refused inside an output folder
    (:func:`output_path`).
    """
    folder = output_path(path, folder=True, durable=durable)
    _make_dirs(folder, _active(), durable)
    real = _real_target(folder)
    return folder if real is None else real


def _commit(journal: _Journal) -> None:
    """Move every staged file into place (creating its folders), after checking every
    target first: no link below an output folder, no non-regular file replaced. If a
    move fails, those already made are taken back (by the caller's rollback)."""
    moves: list[tuple[Path, Path]] = []
    folders: list[Path] = []
    for root, staging in journal.staging.items():
        for here, dirs, files in os.walk(staging):
            dirs.sort()
            rel = Path(here).relative_to(staging).parts
            for name in dirs:
                folders.append(_refuse_link_below(root, (*rel, name), root / name, True))
            for name in sorted(files):
                target = _refuse_link_below(root, (*rel, name), root.joinpath(*rel, name), False)
                check_replaceable(target)
                moves.append((Path(here, name), target))
    for d in folders:
        _make_dirs(d, journal)
    for src, target in moves:
        move_into_place(src, target)


@contextmanager
def output_transaction(roots: Iterable[str | os.PathLike[str]] = ()) -> Iterator[None]:
    """Run a command's writes as one. Every file it writes into an output folder goes
    to a hidden staging folder there (``.rpfc-staging-PID-XXXXXXXX``), moved into place
    (renames) when the block succeeds; if the block fails, the staging folders are
    removed, so nothing new appears. Files written with ``durable=True`` (a campaign's
    resumable state) are written in place and stay. Outside the output folders, a file
    the block wrote is removed, a file it replaced is restored and a folder it made is
    removed if it fails.

    ``roots`` are the command's output folders (``--out``) and the folders of its output
    files: each is resolved once, and below it no link is followed.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from rpfc.io import atomic_write_text
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> try:
    ...     with output_transaction([d]):
    ...         _ = atomic_write_text(d / "sub" / "a.txt", "half of the outputs")
    ...         raise RuntimeError("the command fails")
    ... except RuntimeError:
    ...     pass
    >>> list(d.iterdir())
    []
    >>> with output_transaction([d]):
    ...     _ = atomic_write_text(d / "sub" / "a.txt", "all of the outputs")
    >>> [p.name for p in d.iterdir()], (d / "sub" / "a.txt").read_text()
    (['sub'], 'all of the outputs')
    """
    state = _state()
    saved = state.get("_journal")
    journal = state["_journal"] = _Journal([Path(r) for r in roots])
    try:
        try:
            yield
            _commit(journal)
        finally:
            for folder in journal.staging.values():
                shutil.rmtree(folder, ignore_errors=True)
    except BaseException:
        for f in reversed(journal.new_files):
            with contextlib.suppress(OSError):
                f.unlink()
        for bak, target in reversed(journal.backups):
            with contextlib.suppress(OSError):
                os.replace(bak, target)
        for d in reversed(journal.new_dirs):
            with contextlib.suppress(OSError):
                d.rmdir()
        raise
    else:
        for bak, _ in journal.backups:
            with contextlib.suppress(OSError):
                bak.unlink()
    finally:
        state["_journal"] = saved


def add_output_root(path: str | os.PathLike[str]) -> None:
    """Declare ``path`` an output folder of the running command (no-op outside one)."""
    journal = _active()
    if journal is not None:
        journal.add_root(Path(path))


def move_into_place(
    src: Path, target: Path, *, durable: bool = False, replace_special: bool = False
) -> None:
    """Rename the finished file ``src`` onto ``target`` (same folder), recording it in the
    running command's journal so that a failure later in the command takes it back."""
    check_replaceable(target, replace_special)  # may have appeared meanwhile
    journal = None if durable else _active()
    if journal is None or _real_target(target) is not None:  # durable, or into staging
        os.replace(src, target)
        return
    backup = None
    if os.path.lexists(target) and stat.S_ISREG(os.lstat(target).st_mode):
        backup = temporary_beside(target, ".bak.tmp")
        os.unlink(backup)
        try:
            os.link(target, backup)
        except OSError:
            shutil.copy2(target, backup)
    os.replace(src, target)
    with journal.lock:
        if backup is not None:
            journal.backups.append((backup, target))
        else:
            journal.new_files.append(target)
