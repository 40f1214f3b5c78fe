"""Run a campaign: chunks of batched flights, serial / process pool / Dask, resumable.

Output folder::

    manifest.json          campaign name, digest, size, chunk size (guards --resume),
                           and per finished chunk its row count and sha256
    chunks/chunk-NNNNNN.parquet   one file per finished chunk, each written atomically
    .rpfc-campaign.lock    held by the running campaign: a second writer is refused
    results.parquet, results.csv  one row per run, sorted by run
    summary.json, summary.md      per controller: median / p95 / max, share diverged
    ise_distributions.png, metric_vs_<parameter>.png

An interrupted campaign (Ctrl-C, a killed worker, a crash) keeps its finished chunks;
``resume=True`` verifies the finished ones and recomputes the missing or damaged ones.
Rows are identical whichever way the campaign runs: each run is an independent deterministic flight.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rpfc._jit import MATHS
from rpfc.campaign.chunk import compute_chunk
from rpfc.campaign.executors import (
    DASK_CONNECT_TIMEOUT,
    DASK_WORKER_WAIT,
    dask_client,
    die_with_parent,
    run_on_dask,
    spawn_context,
)
from rpfc.campaign.integrity import (
    assemble_rows,
    chunk_path,
    file_sha256,
    lock_output,
    read_manifest,
    trusted_chunks,
    write_rows,
)
from rpfc.campaign.spec import CampaignSpec, RunSpec
from rpfc.campaign.summary import summarize, write_outputs
from rpfc.errors import RpfcError, ScenarioError, SimulationError
from rpfc.io import atomic_path, ensure_dir, write_json
from rpfc.sim.designs import DesignedPacks, designed_packs

if TYPE_CHECKING:  # Dask is an extra, imported when a campaign uses it
    from distributed import Client, Future, LocalCluster

__all__ = ["CampaignResult", "check_out_folder", "run_campaign"]

DEFAULT_CHUNK = 250


@dataclass
class CampaignResult:
    """What :func:`run_campaign` produced.

    Attributes
    ----------
    out_dir : Path
        The campaign's folder.
    rows : list of dict
        One row per run (parameters, status, metrics: the columns of ``runs.csv``).
    summary : dict
        The summary written to ``summary.json`` (:func:`rpfc.campaign.summarize`).
    files : dict
        Output name -> path of the files written.
    computed_chunks, reused_chunks, repaired_chunks : int
        Chunks flown now, reused from an earlier run (``resume``), and flown again because
        their file was damaged.
    flown : int
        Flights computed by this invocation.
    seconds : float
        Wall time of this invocation, s.
    mode : str
        Where the chunks ran: "serial", ``"pool[N]"`` (N worker processes) or the Dask
        cluster's description.

    Examples
    --------
    >>> r = CampaignResult(out_dir=Path("out"), rows=[], summary={}, flown=100, seconds=2.0)
    >>> r.flights_per_second, r.mode
    (50.0, 'serial')
    >>> CampaignResult(Path("out"), [], {}).flights_per_second  # nothing flown yet
    nan
    """

    out_dir: Path
    rows: list[dict[str, Any]]
    summary: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)
    computed_chunks: int = 0
    reused_chunks: int = 0
    repaired_chunks: int = 0
    flown: int = 0
    seconds: float = 0.0
    mode: str = "serial"

    @property
    def flights_per_second(self) -> float:
        """Throughput of this invocation (flights computed now / wall time)."""
        return self.flown / self.seconds if self.seconds > 0 else math.nan


def _chunks(runs: list[RunSpec], size: int) -> list[list[RunSpec]]:
    return [runs[i : i + size] for i in range(0, len(runs), size)]


def _manifest(spec: CampaignSpec, chunk_size: int, maths: str) -> dict[str, Any]:
    return {
        "maths": maths,
        "name": spec.name,
        "digest": spec.digest(),
        "size": spec.size,
        "chunk_size": chunk_size,
        "seed": spec.seed,
        "parameters": spec.parameter_names,
    }


def _prepare(
    out: Path, spec: CampaignSpec, chunk_size: int, resume: bool, maths: str
) -> dict[str, Any]:
    """Check or start the manifest (the lock is held); return it."""
    man_path = out / "manifest.json"
    new = _manifest(spec, chunk_size, maths)
    old = read_manifest(man_path)
    if old is not None:
        _check_resume(old, new, out, resume)
        new["chunks"] = dict(old.get("chunks", {}))
    else:
        ensure_dir(out / "chunks", durable=True)  # a link named chunks/ is refused first
        if any((out / "chunks").iterdir()):
            raise SimulationError(f"{out}/chunks has files but no manifest.json; clean it first")
        new["chunks"] = {}
        write_json(man_path, new, durable=True)
    ensure_dir(out / "chunks", durable=True)
    for stale in (out / "chunks").glob(".chunk-*.tmp"):  # left by a killed writer
        stale.unlink(missing_ok=True)
    return new


def _check_resume(old: dict[str, Any], new: dict[str, Any], out: Path, resume: bool) -> None:
    """Refuse to go on in a folder that holds a campaign (``old``, its manifest) unless
    resuming the same one (``new``)."""
    if not resume:
        raise SimulationError(
            f"{out} already holds campaign {old.get('name')!r}; pass --resume to finish it "
            "or choose another --out folder"
        )
    for key in ("digest", "size", "chunk_size", "maths"):
        if old.get(key, "ieee") != new[key]:
            raise SimulationError(
                f"cannot resume: the campaign changed since {out} was started "
                f"({key} {old.get(key)!r} -> {new[key]!r}); use another --out folder"
            )


def check_out_folder(
    spec: CampaignSpec,
    out_dir: str | Path,
    *,
    resume: bool = False,
    chunk_size: int = DEFAULT_CHUNK,
    maths: str = "vector",
) -> None:
    """Refuse, before any work, an output folder :func:`run_campaign` would refuse with
    the same arguments: a file, a folder that holds another campaign, or one whose
    campaign changed (``resume``). Nothing is written; :func:`run_campaign` checks again
    under its lock.

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.
    out_dir : str or Path
        Its output folder (need not exist).
    resume : bool, optional
        Whether the campaign will be resumed there.
    chunk_size : int, optional
        Runs per chunk, as given to :func:`run_campaign`.
    maths : {"vector", "ieee"}, optional
        The kernel's special functions, as given to :func:`run_campaign`.

    Raises
    ------
    ScenarioError, SimulationError
        As :func:`run_campaign` would, naming the folder.

    Examples
    --------
    >>> import tempfile
    >>> from rpfc.campaign import load_campaign
    >>> spec = load_campaign({"name": "c", "base": "paper-rpfc-condition2", "grid": {}})
    >>> check_out_folder(spec, tempfile.mkdtemp())  # an empty folder: fine
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ScenarioError(f"--out {out} exists and is not a folder")
    old = read_manifest(out / "manifest.json") if out.is_dir() else None
    if old is not None:
        _check_resume(old, _manifest(spec, chunk_size, maths), out, resume)


def run_campaign(
    spec: CampaignSpec,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    dask_local: int | None = None,
    resume: bool = False,
    chunk_size: int = DEFAULT_CHUNK,
    threads: int | None = None,
    plots: bool = True,
    on_chunk: Callable[[int, int], None] | None = None,
    connect_timeout: float = DASK_CONNECT_TIMEOUT,
    worker_wait: float = DASK_WORKER_WAIT,
    maths: str = "vector",
) -> CampaignResult:
    """Run (or resume) a campaign into ``out_dir``.

    Parameters
    ----------
    spec : CampaignSpec
    out_dir : path
    workers : int, optional
        Local process pool of this many workers (each single-threaded).
    scheduler : str, optional
        Address of an existing Dask scheduler.
    dask_local : int, optional
        Start a Dask LocalCluster with this many single-threaded worker processes.
    resume : bool
        Continue a campaign in ``out_dir``, computing only the missing chunks.
    chunk_size : int
        Runs per chunk (the unit of work, of atomic output and of resume).
    threads : int, optional
        numba threads in serial mode (default all cores).
    plots : bool
        Write the summary figures.
    on_chunk : callable, optional
        Called with (flights done in this chunk, total flights) after each chunk.
    connect_timeout : float
        Seconds to wait for ``scheduler`` to answer (s).
    worker_wait : float
        Seconds a Dask cluster may have no worker before the campaign stops (s).
    maths : {"vector", "ieee"}
        The kernel's special functions (:func:`~rpfc.campaign.fly_batch`): the vector
        ones (default) or the IEEE library; recorded in the manifest (a resumed campaign
        must use the same).

    Returns
    -------
    CampaignResult
        The rows, the summary, the files written and what this invocation did.

    Raises
    ------
    CampaignEnvironmentError
        ``out_dir`` is in use by another campaign, the scheduler does not answer, or the
        cluster has no worker (finished chunks are kept; rerun with ``resume=True``).

    Examples
    --------
    Two 0.5 s flights into a fresh folder; running again with ``resume=True`` reuses the
    finished chunk instead of flying it again:

    >>> import pathlib, tempfile
    >>> import rpfc
    >>> from rpfc.campaign import load_campaign
    >>> from rpfc.sim.scenario import SimulationSettings, scenario_to_toml
    >>> base = rpfc.paper_scenario("pfc", 1).replace(simulation=SimulationSettings(duration=0.5))
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (tmp / "base.toml").write_text(scenario_to_toml(base))
    >>> spec = load_campaign({"name": "t", "base": "base.toml",
    ...                       "grid": {"controller.kind": ["pfc", "rpfc"]}}, folder=tmp)
    >>> res = run_campaign(spec, tmp / "out", plots=False, threads=1)
    >>> res.flown, res.computed_chunks, sorted(res.files)
    (2, 1, ['csv', 'parquet', 'summary_json', 'summary_md'])
    >>> [(r["controller"], r["status"]) for r in res.rows]
    [('pfc', 'ok'), ('rpfc', 'ok')]
    >>> again = run_campaign(spec, tmp / "out", resume=True, plots=False)
    >>> again.flown, again.reused_chunks, again.rows == res.rows
    (0, 1, True)
    """
    if chunk_size < 1:
        raise ScenarioError(f"chunk_size must be positive, got {chunk_size}")
    if maths not in MATHS:
        raise ScenarioError(f"maths must be one of {', '.join(map(repr, MATHS))}, got {maths!r}")
    if sum(x is not None for x in (workers, scheduler, dask_local)) > 1:
        raise ScenarioError("choose one of workers, scheduler, dask_local")
    out = Path(out_dir)
    client = cluster = None
    chunks = max(1, -(-spec.size // chunk_size))
    if scheduler is not None or dask_local is not None:  # before any file: fail fast
        # never more local workers than chunks: the rest would idle (and 1e6 never start)
        local = None if dask_local is None else min(dask_local, chunks)
        client, cluster = dask_client(scheduler, local, connect_timeout)
    try:
        if out.exists() and not out.is_dir():
            raise ScenarioError(f"--out {out} exists and is not a folder")
        ensure_dir(out, durable=True)
        with lock_output(out):
            return _run_locked(
                spec,
                out,
                resume,
                chunk_size,
                threads,
                plots,
                on_chunk,
                workers,
                client,
                f"dask[{scheduler or f'local {dask_local}'}]",
                worker_wait,
                maths,
            )
    finally:
        if client is not None:
            _close_dask(client, cluster)


def _run_locked(
    spec: CampaignSpec,
    out: Path,
    resume: bool,
    chunk_size: int,
    threads: int | None,
    plots: bool,
    on_chunk: Callable[[int, int], None] | None,
    workers: int | None,
    client: Client | None,
    dask_mode: str,
    worker_wait: float,
    maths: str,
) -> CampaignResult:
    manifest = _prepare(out, spec, chunk_size, resume, maths)
    runs = spec.runs()
    chunks = _chunks(runs, chunk_size)
    recorded = len(manifest["chunks"])
    trusted = trusted_chunks(out, manifest, [len(c) for c in chunks])
    pending = [i for i in range(len(chunks)) if i not in trusted]
    if on_chunk is not None and trusted:
        on_chunk(sum(len(chunks[i]) for i in trusted), len(runs))
    start = time.perf_counter()
    mode = "serial"

    def done(i: int, rows: list[dict[str, Any]]) -> None:
        # the record first, then the file's rename: a kill in between leaves a record
        # without a file (recomputed), never a file without a record
        with atomic_path(chunk_path(out, i), durable=True) as tmp:
            write_rows(tmp, rows)
            manifest["chunks"][str(i)] = {"rows": len(rows), "sha256": file_sha256(tmp)}
            write_json(out / "manifest.json", manifest, durable=True)
        if on_chunk is not None:
            on_chunk(len(rows), len(runs))

    packs = _shared_packs(spec, runs) if pending and (workers or client) else None
    if workers is not None:
        workers = min(workers, max(1, len(pending)))  # more would idle (and 1e6 never start)
        mode = f"pool[{workers}]"
        with ProcessPoolExecutor(
            max_workers=workers,
            mp_context=spawn_context(),
            initializer=die_with_parent,
            initargs=(os.getpid(),),
        ) as pool:
            futs = {
                pool.submit(compute_chunk, spec, chunks[i], 1, maths, packs): i for i in pending
            }
            try:
                for fut in as_completed(futs):
                    done(futs[fut], fut.result())
            except Exception as exc:
                for f in futs:
                    f.cancel()
                raise SimulationError(
                    f"a worker failed ({type(exc).__name__}: {exc}); finished chunks are kept, "
                    "rerun with --resume"
                ) from exc
    elif client is not None:
        mode = dask_mode

        def submit(i: int) -> Future:
            # the spec travels with each task (not scattered): a task whose workers all
            # left still runs when a worker comes back
            return client.submit(
                compute_chunk,
                spec,
                chunks[i],
                1,
                maths,
                packs,
                pure=False,
                key=f"rpfc-chunk-{spec.digest()}-{i}",
            )

        run_on_dask(client, submit, pending, done, worker_wait)
    else:
        for i in pending:
            done(i, compute_chunk(spec, chunks[i], threads, maths))
    seconds = time.perf_counter() - start
    rows = assemble_rows(out, len(chunks))
    summary = summarize(rows, spec)
    result = CampaignResult(
        out_dir=out,
        rows=rows,
        summary=summary,
        computed_chunks=len(pending),
        reused_chunks=len(trusted),
        repaired_chunks=max(0, recorded - len(trusted)),
        flown=sum(len(chunks[i]) for i in pending),
        seconds=seconds,
        mode=mode,
    )
    result.files.update(write_outputs(out, rows, summary, spec, plots))
    return result


def _shared_packs(spec: CampaignSpec, runs: list[RunSpec]) -> DesignedPacks:
    """The loop designs of the first draw of each grid point, made here once for every
    worker (a worker that meets another design, e.g. a drawn loop setting, makes it)."""
    scenarios = []
    for run in runs[:: spec.draws]:
        try:
            scenarios.append(spec.scenario(run))
        except RpfcError:  # the run reports it where it flies
            continue
    return designed_packs(scenarios)


def _close_dask(client: Client, cluster: LocalCluster | None) -> None:
    import logging

    quiet = logging.getLogger("distributed")
    level = quiet.level
    quiet.setLevel(logging.CRITICAL)  # workers may log a heartbeat error on shutdown
    try:
        client.close()
        if cluster is not None:
            cluster.close()
    finally:
        quiet.setLevel(level)
