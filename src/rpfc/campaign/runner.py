"""Run a campaign: chunks of batched flights, serial / process pool / Dask, resumable.

Output folder::

    manifest.json          campaign name, digest, size, chunk size (guards --resume)
    chunks/chunk-NNNNNN.parquet   one file per finished chunk, each written atomically
    results.parquet, results.csv  one row per run, sorted by run
    summary.json, summary.md      per controller: median / p95 / max, share diverged
    ise_distributions.png, metric_vs_<parameter>.png

An interrupted campaign (Ctrl-C, a killed worker, a crash) keeps its finished chunks;
``resume=True`` recomputes only the missing ones. Rows are identical whichever way the
campaign runs: each run is an independent deterministic flight.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rpfc.campaign.batch import METRIC_NAMES, fly_batch
from rpfc.campaign.spec import CampaignSpec, RunSpec
from rpfc.errors import RpfcError, ScenarioError, SimulationError
from rpfc.io import atomic_path, write_json

__all__ = ["CampaignResult", "compute_chunk", "run_campaign"]

DEFAULT_CHUNK = 250


@dataclass
class CampaignResult:
    """What :func:`run_campaign` produced.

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
    flown: int = 0
    seconds: float = 0.0
    mode: str = "serial"

    @property
    def flights_per_second(self) -> float:
        """Throughput of this invocation (flights computed now / wall time)."""
        return self.flown / self.seconds if self.seconds > 0 else math.nan


def _jsonable(v: Any) -> Any:
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v)
    return v


def compute_chunk(
    spec: CampaignSpec, runs: list[RunSpec], threads: int | None = None
) -> list[dict[str, Any]]:
    """Fly the runs of one chunk; one row per run (a run that raises gets status "error").

    Examples
    --------
    A two-run campaign on a 0.5 s base flight, written as a scenario file:

    >>> import pathlib, tempfile
    >>> import rpfc
    >>> from rpfc.campaign import load_campaign
    >>> from rpfc.sim.scenario import SimulationSettings, scenario_to_toml
    >>> base = rpfc.paper_scenario("pfc", 1).replace(simulation=SimulationSettings(duration=0.5))
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "base.toml"
    >>> _ = path.write_text(scenario_to_toml(base))
    >>> spec = load_campaign({"name": "t", "base": str(path),
    ...                       "grid": {"controller.kind": ["pfc", "rpfc"]}})
    >>> rows = compute_chunk(spec, spec.runs(), threads=1)
    >>> [(r["run"], r["controller"], r["status"]) for r in rows]
    [(0, 'pfc', 'ok'), (1, 'rpfc', 'ok')]
    >>> rows[0]["status_step"], "ise_z" in rows[0], "saturation_omega4" in rows[0]
    (-1, True, True)
    """
    scenarios: list[Any] = []
    for run in runs:
        try:
            scenarios.append(spec.scenario(run))
        except RpfcError as exc:
            scenarios.append(exc)
    out = fly_batch(scenarios, threads=threads)
    rows = []
    for j, run in enumerate(runs):
        sc = scenarios[j]
        row: dict[str, Any] = {"run": run.index, "seed": run.seed}
        for key in spec.parameter_names:
            row[key] = _jsonable(run.parameters.get(key))
        row["controller"] = sc.controller.kind if not isinstance(sc, BaseException) else None
        row["status"] = out.status[j]
        row["status_step"] = -1 if out.status_step[j] is None else out.status_step[j]
        row["message"] = out.messages[j]
        for name, value in zip(METRIC_NAMES, out.metrics[j], strict=True):
            row[name] = float(value)
        row["clipped_steps"] = int(out.clipped[j])
        for i in range(4):
            row[f"saturation_omega{i + 1}"] = float(out.saturation[j, i])
        rows.append(row)
    return rows


def _chunks(runs: list[RunSpec], size: int) -> list[list[RunSpec]]:
    return [runs[i : i + size] for i in range(0, len(runs), size)]


def _chunk_path(out: Path, i: int) -> Path:
    return out / "chunks" / f"chunk-{i:06d}.parquet"


def _write_rows(path: Path, rows: list[dict[str, Any]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(rows)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def _read_rows(path: Path) -> list[dict[str, Any]]:
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


def _manifest(spec: CampaignSpec, chunk_size: int) -> dict[str, Any]:
    return {
        "name": spec.name,
        "digest": spec.digest(),
        "size": spec.size,
        "chunk_size": chunk_size,
        "seed": spec.seed,
        "parameters": spec.parameter_names,
    }


def _prepare(out: Path, spec: CampaignSpec, chunk_size: int, resume: bool) -> None:
    man_path = out / "manifest.json"
    new = _manifest(spec, chunk_size)
    if man_path.exists():
        old = json.loads(man_path.read_text())
        if not resume:
            raise SimulationError(
                f"{out} already holds campaign {old.get('name')!r}; pass --resume to finish it "
                "or choose another --out folder"
            )
        for key in ("digest", "size", "chunk_size"):
            if old.get(key) != new[key]:
                raise SimulationError(
                    f"cannot resume: the campaign changed since {out} was started "
                    f"({key} {old.get(key)!r} -> {new[key]!r}); use another --out folder"
                )
    else:
        if (out / "chunks").exists() and any((out / "chunks").iterdir()):
            raise SimulationError(f"{out}/chunks has files but no manifest.json; clean it first")
        write_json(man_path, new)
    (out / "chunks").mkdir(parents=True, exist_ok=True)
    for stale in (out / "chunks").glob(".chunk-*.tmp"):  # left by a killed writer
        stale.unlink(missing_ok=True)


def _dask_client(scheduler: str | None, dask_local: int | None) -> tuple[Any, Any]:
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:
        raise SimulationError(
            "Dask execution needs the optional extra: pip install 'rpfc[distributed]'"
        ) from exc
    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(
        n_workers=dask_local,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    )
    return Client(cluster), cluster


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
    if sum(x is not None for x in (workers, scheduler, dask_local)) > 1:
        raise ScenarioError("choose one of workers, scheduler, dask_local")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _prepare(out, spec, chunk_size, resume)
    runs = spec.runs()
    chunks = _chunks(runs, chunk_size)
    pending = [i for i in range(len(chunks)) if not _chunk_path(out, i).exists()]
    reused = len(chunks) - len(pending)
    if on_chunk is not None and reused:
        on_chunk(sum(len(chunks[i]) for i in range(len(chunks)) if i not in pending), len(runs))
    start = time.perf_counter()
    mode = "serial"

    def done(i: int, rows: list[dict[str, Any]]) -> None:
        _write_rows(_chunk_path(out, i), rows)
        if on_chunk is not None:
            on_chunk(len(rows), len(runs))

    if workers is not None:
        mode = f"pool[{workers}]"
        with ProcessPoolExecutor(max_workers=workers, mp_context=_spawn()) as pool:
            futs = {pool.submit(compute_chunk, spec, chunks[i], 1): i for i in pending}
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
    elif scheduler is not None or dask_local is not None:
        client, cluster = _dask_client(scheduler, dask_local)
        mode = f"dask[{scheduler or f'local {dask_local}'}]"
        try:
            from dask.distributed import as_completed as das_completed

            spec_f = client.scatter(spec, broadcast=True)
            futs = {
                client.submit(
                    compute_chunk,
                    spec_f,
                    chunks[i],
                    1,
                    pure=False,
                    key=f"rpfc-chunk-{spec.digest()}-{i}",
                ): i
                for i in pending
            }
            for fut in das_completed(list(futs)):
                done(futs[fut], fut.result())
        finally:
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
    else:
        for i in pending:
            done(i, compute_chunk(spec, chunks[i], threads))
    seconds = time.perf_counter() - start
    rows = _assemble(out, len(chunks))
    summary = summarize(rows, spec)
    result = CampaignResult(
        out_dir=out,
        rows=rows,
        summary=summary,
        computed_chunks=len(pending),
        reused_chunks=reused,
        flown=sum(len(chunks[i]) for i in pending),
        seconds=seconds,
        mode=mode,
    )
    result.files.update(_write_outputs(out, rows, summary, spec, plots))
    return result


def _spawn() -> Any:
    import multiprocessing

    return multiprocessing.get_context("spawn")


def _assemble(out: Path, n_chunks: int) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    for i in range(n_chunks):
        rows.extend(_read_rows(_chunk_path(out, i)))
    rows.sort(key=lambda r: r["run"])
    return rows


METRICS_SUMMARIZED = (*METRIC_NAMES, "clipped_steps")


def summarize(rows: Iterable[dict[str, Any]], spec: CampaignSpec | None = None) -> dict[str, Any]:
    """Per controller kind: runs, share diverged, errors, and median/p95/max of each metric
    over the runs that flew the whole duration.

    Examples
    --------
    A diverged run counts in ``diverged_share`` but not in the metrics:

    >>> def row(status, value):
    ...     return {"controller": "pfc", "status": status,
    ...             **dict.fromkeys(METRICS_SUMMARIZED, value)}
    >>> s = summarize([row("ok", 1.0), row("ok", 3.0), row("tilt_exceeded", 99.0)])
    >>> e = s["controllers"]["pfc"]
    >>> e["runs"], e["ok"], round(e["diverged_share"], 4), e["errors"]
    (3, 2, 0.3333, 0)
    >>> e["metrics"]["ise_x"]
    {'median': 2.0, 'p95': 2.9, 'max': 3.0}
    """
    rows = list(rows)
    out: dict[str, Any] = {"runs": len(rows), "controllers": {}}
    if spec is not None:
        out["campaign"] = spec.name
    kinds = sorted({str(r["controller"]) for r in rows})
    for kind in kinds:
        sub = [r for r in rows if str(r["controller"]) == kind]
        ok = [r for r in sub if r["status"] == "ok"]
        entry: dict[str, Any] = {
            "runs": len(sub),
            "ok": len(ok),
            "diverged_share": sum(r["status"] not in ("ok", "error") for r in sub) / len(sub),
            "errors": sum(r["status"] == "error" for r in sub),
            "metrics": {},
        }
        for name in METRICS_SUMMARIZED:
            vals = np.array([r[name] for r in ok], dtype=float)
            if vals.size:
                entry["metrics"][name] = {
                    "median": float(np.median(vals)),
                    "p95": float(np.percentile(vals, 95)),
                    "max": float(np.max(vals)),
                }
        out["controllers"][kind] = entry
    return out


def summary_markdown(summary: dict[str, Any]) -> str:
    """The summary as Markdown tables."""
    lines = [f"# Campaign {summary.get('campaign', '')}: {summary['runs']} runs\n"]
    for kind, e in summary["controllers"].items():
        lines.append(
            f"## {kind.upper()}: {e['runs']} runs, {e['ok']} ok, "
            f"diverged {100 * e['diverged_share']:.1f} %, errors {e['errors']}\n"
        )
        lines.append("| metric | median | p95 | max |")
        lines.append("|---|---|---|---|")
        for name, s in e["metrics"].items():
            lines.append(f"| {name} | {s['median']:.6g} | {s['p95']:.6g} | {s['max']:.6g} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def _write_outputs(
    out: Path, rows: list[dict[str, Any]], summary: dict[str, Any], spec: CampaignSpec, plots: bool
) -> dict[str, Path]:
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from rpfc.io import atomic_write_text

    files: dict[str, Path] = {}
    table = pa.Table.from_pylist(rows)
    with atomic_path(out / "results.parquet") as tmp:
        pq.write_table(table, tmp)
    files["parquet"] = out / "results.parquet"
    with atomic_path(out / "results.csv") as tmp:
        pacsv.write_csv(table, tmp)
    files["csv"] = out / "results.csv"
    files["summary_json"] = write_json(out / "summary.json", summary)
    files["summary_md"] = atomic_write_text(out / "summary.md", summary_markdown(summary))
    if plots:
        from rpfc.campaign.plots import plot_ise_distributions, plot_metric_vs_parameter
        from rpfc.report.plots import save_figure

        files["ise_distributions"] = save_figure(
            plot_ise_distributions(rows), out / "ise_distributions.png"
        )
        for key in spec.parameter_names:
            vals = [r.get(key) for r in rows]
            numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals)
            if numeric and len(set(vals)) > 1:
                safe = key.replace(".", "_")
                files[f"vs_{safe}"] = save_figure(
                    plot_metric_vs_parameter(rows, key), out / f"metric_vs_{safe}.png"
                )
    return files
