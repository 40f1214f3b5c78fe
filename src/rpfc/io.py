"""Small I/O helpers: atomic writes so that result files appear whole or not at all.

A temporary file is written beside its target under a recognisable name
(``.TARGET.rpfc-PID-XXXX.tmp``) and renamed onto the target when complete. A run killed
before the rename leaves that temporary behind; the next write to the same target removes
every such file whose writing process is gone. Only regular files are ever replaced: a
symlink, directory, FIFO or device node at the target is refused unless the caller passes
``replace_special=True``. Inside a command (:func:`output_transaction`, from
:mod:`rpfc._outputs`) a write into an output folder lands in the command's hidden staging
folder there and is moved into place when the command ends. What each error path leaves
on disk is described in docs/disk.md.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from rpfc._outputs import (
    add_output_root,
    check_replaceable,
    current_glob,
    current_path,
    ensure_dir,
    move_into_place,
    output_path,
    output_transaction,
    real_place,
    remove_stale_staging,
    remove_stale_temporaries,
    temporary_beside,
)
from rpfc.errors import ScenarioError
from rpfc.inputs import MAX_TEXT_BYTES, open_input, read_input, read_toml

__all__ = [
    "MAX_TEXT_BYTES",
    "add_output_root",
    "atomic_path",
    "atomic_write_text",
    "check_replaceable",
    "current_glob",
    "current_path",
    "ensure_dir",
    "figure_format",
    "json_safe",
    "move_into_place",
    "open_input",
    "output_path",
    "output_transaction",
    "read_input",
    "read_toml",
    "real_place",
    "remove_stale_staging",
    "remove_stale_temporaries",
    "write_json",
    "write_with",
]

#: The figure formats a figure's path may name by its suffix: those matplotlib writes
#: itself (Agg, its PDF, SVG and PostScript writers, Pillow), without LaTeX or any other
#: program. A path without a suffix is a PNG.
FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp")


def figure_format(path: str | os.PathLike[str], option: str = "the figure") -> str:
    """The format a figure written to ``path`` has: the one its suffix names
    (:data:`FIGURE_FORMATS`, any case), ``png`` without a suffix.

    Raises
    ------
    ScenarioError
        A suffix that is not a figure format, naming ``option`` and the formats.

    Examples
    --------
    >>> figure_format("fig.PDF"), figure_format("fig")
    ('pdf', 'png')
    >>> figure_format("fig.xyz", "--plot")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: --plot fig.xyz: .xyz is not a figure format; end the name in ...
    """
    suffix = Path(path).suffix
    fmt = suffix.lstrip(".").lower() or "png"
    if fmt not in FIGURE_FORMATS:
        raise ScenarioError(
            f"{option} {Path(path).name}: {suffix} is not a figure format; end the name in "
            f"one of {', '.join('.' + f for f in FIGURE_FORMATS)}"
        )
    return fmt


@contextmanager
def atomic_path(
    path: str | os.PathLike[str], *, replace_special: bool = False, durable: bool = False
) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    On any exception the temporary file is removed and ``path`` is left untouched.
    Temporaries left by killed runs are removed first (:func:`remove_stale_temporaries`);
    a target that is not a regular file is refused (:func:`check_replaceable`), and so is
    a link inside an output folder on the way (:func:`output_path`). Inside a command
    (:func:`output_transaction`) the file is taken back if the command fails later,
    unless ``durable``. A write error names the path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "a.txt") as tmp:
    ...     _ = tmp.write_text("hello")
    >>> (d / "a.txt").read_text()
    'hello'
    """
    target = output_path(path, durable=durable)
    check_replaceable(target, replace_special)
    ensure_dir(target.parent, durable=durable)
    remove_stale_temporaries(target)
    tmp = temporary_beside(target)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        move_into_place(tmp, target, durable=durable, replace_special=replace_special)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        named = exc.filename
        ours = named is None or (isinstance(named, str) and real_place(named) != named)
        if ours and exc.errno is not None:  # ENOSPC from a write, or naming the temporary
            raise OSError(exc.errno, exc.strerror or str(exc), os.fspath(path)) from exc
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(
    path: str | os.PathLike[str],
    text: str,
    *,
    replace_special: bool = False,
    durable: bool = False,
) -> Path:
    """Write ``text`` to ``path`` atomically; return the path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = atomic_write_text(pathlib.Path(tempfile.mkdtemp()) / "x.txt", "1")
    >>> p.read_text()
    '1'
    """
    with atomic_path(path, replace_special=replace_special, durable=durable) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float (NaN, inf) replaced by ``None``: strict JSON
    has no such numbers, and a reader must not mistake one for a value.

    Examples
    --------
    >>> json_safe({"gain": float("inf"), "ok": [1.5, float("nan")]})
    {'gain': None, 'ok': [1.5, None]}
    """
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(
    path: str | os.PathLike[str],
    data: Any,
    *,
    replace_special: bool = False,
    durable: bool = False,
) -> Path:
    """Write ``data`` as indented JSON, atomically (non-finite floats as ``null``).

    Examples
    --------
    >>> import tempfile, pathlib, json
    >>> p = write_json(pathlib.Path(tempfile.mkdtemp()) / "x.json", {"a": 1})
    >>> json.loads(p.read_text())
    {'a': 1}
    """
    text = json.dumps(json_safe(data), indent=2, allow_nan=False) + "\n"
    return atomic_write_text(path, text, replace_special=replace_special, durable=durable)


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
