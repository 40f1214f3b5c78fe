"""The campaign output folder's integrity: one writer (a lock), a readable manifest, and
chunks verified by row count and sha256 before ``--resume`` trusts them.

The manifest records, per finished chunk, its row count and the sha256 of its file;
a chunk whose file is missing, unreadable, of another size or another checksum (or that
has no record: the writer was killed between writing it and recording it) is computed
again. What stays on disk after each failure is listed in docs/disk.md.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rpfc.campaign.errors import CampaignEnvironmentError
from rpfc.errors import ScenarioError

__all__ = [
    "LOCK_NAME",
    "assemble_rows",
    "chunk_ok",
    "chunk_path",
    "file_sha256",
    "lock_output",
    "read_manifest",
    "trusted_chunks",
    "write_rows",
]

#: The lock file in the output folder (held by the running campaign, free otherwise).
LOCK_NAME = ".rpfc-campaign.lock"


@contextmanager
def lock_output(out: Path) -> Iterator[Path]:
    """Hold the output folder's lock for the block; refuse if another process holds it.

    The lock is an advisory ``flock`` (via :mod:`filelock`); the kernel releases it when
    the holder exits, even by ``kill -9``, so a lock never outlives its campaign.

    Raises
    ------
    CampaignEnvironmentError
        Another campaign writes into ``out``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with lock_output(d) as lock:
    ...     lock.name
    '.rpfc-campaign.lock'
    """
    import filelock

    from rpfc.io import check_replaceable, output_path

    path = output_path(out / LOCK_NAME, durable=True)  # no link on the way followed
    check_replaceable(path)  # a link, FIFO or device there is refused, never opened
    lock = filelock.FileLock(str(path), timeout=0)
    try:
        lock.acquire()
    except filelock.Timeout:
        raise CampaignEnvironmentError(
            f"{out} is in use by another running campaign (lock {path}); wait for it to "
            "finish or choose another --out folder"
        ) from None
    try:
        yield path
    finally:
        lock.release()


def read_manifest(path: Path) -> dict[str, Any] | None:
    """The manifest as a dict, None if missing.

    Raises
    ------
    ScenarioError
        The file is not a JSON object (corrupt, truncated, hand-edited), naming the file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "manifest.json"
    >>> read_manifest(p) is None
    True
    >>> _ = p.write_text('{"name": ')
    >>> read_manifest(p)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: .../manifest.json is corrupt (not valid JSON: ...); ...
    """
    from rpfc.io import read_input

    try:
        raw = read_input(path, ScenarioError, "campaign manifest")
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise ScenarioError(f"{path} cannot be read: {exc.strerror}") from None
    hint = "delete the output folder (or choose another --out) and start again"
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ScenarioError(f"{path} is corrupt (not valid JSON: {exc}); {hint}") from None
    if not isinstance(data, dict) or not isinstance(data.get("chunks", {}), dict):
        raise ScenarioError(f"{path} is corrupt (not a campaign manifest); {hint}")
    return data


def file_sha256(path: Path) -> str:
    """Hex sha256 of a file's bytes.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a"
    >>> _ = p.write_bytes(b"abc")
    >>> file_sha256(p)[:16]
    'ba7816bf8f01cfea'
    """
    from rpfc.io import open_input

    h = hashlib.sha256()
    with open_input(path, ScenarioError, "campaign chunk") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def chunk_ok(path: Path, record: Any, expected_rows: int) -> bool:
    """Whether the chunk file can be trusted: recorded, same sha256, readable, right rows."""
    if not isinstance(record, dict) or record.get("rows") != expected_rows:
        return False
    try:
        if file_sha256(path) != record.get("sha256"):
            return False
        import pyarrow.parquet as pq

        return bool(pq.ParquetFile(path).metadata.num_rows == expected_rows)
    except Exception:  # missing, unreadable or not parquet: recompute
        return False


def chunk_path(out: Path, i: int) -> Path:
    """The file of chunk ``i`` in the output folder ``out``."""
    return out / "chunks" / f"chunk-{i:06d}.parquet"


def write_rows(path: Path, rows: list[dict[str, Any]]) -> None:
    """Write a chunk's rows as Parquet at ``path`` (a temporary file: see
    :func:`rpfc.io.atomic_path`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.Table.from_pylist(rows), path)


def _read_rows(path: Path) -> list[dict[str, Any]]:
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


def trusted_chunks(out: Path, manifest: dict[str, Any], sizes: list[int]) -> set[int]:
    """The chunks (of ``sizes[i]`` runs each) whose file matches its manifest record;
    the others' files and records are removed."""
    good = set()
    for i, n in enumerate(sizes):
        path = chunk_path(out, i)
        if chunk_ok(path, manifest["chunks"].get(str(i)), n):
            good.add(i)
        else:
            from rpfc.io import check_replaceable

            check_replaceable(path)  # a link, FIFO, device or folder there: refused, kept
            manifest["chunks"].pop(str(i), None)
            path.unlink(missing_ok=True)
    return good


def assemble_rows(out: Path, n_chunks: int) -> list[dict[str, Any]]:
    """Every chunk's rows, sorted by run."""
    rows: list[dict[str, Any]] = []
    for i in range(n_chunks):
        rows.extend(_read_rows(chunk_path(out, i)))
    rows.sort(key=lambda r: r["run"])
    return rows
