"""One chunk of a campaign: its runs' scenarios, one batch of flights, one row per run.

Every way of running a campaign (serial, a process pool, Dask workers) calls
:func:`compute_chunk`; the rows are the same whichever calls it.
"""

from __future__ import annotations

import gc
import json
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from rpfc.campaign.batch import METRIC_NAMES, fly_batch
from rpfc.campaign.spec import CampaignSpec, RunSpec
from rpfc.errors import RpfcError
from rpfc.sim.designs import DesignedPacks, adopt_packs
from rpfc.sim.scenario import Scenario

__all__ = ["compute_chunk"]

#: A row's columns: these, the campaign's parameters, the status columns, the metrics,
#: the mixer's clipped samples and the rotors' saturated shares.
_FIRST = ("run", "seed")
_STATUS = ("controller", "status", "status_step", "message")
_SATURATION_NAMES = tuple(f"saturation_omega{i + 1}" for i in range(4))


def _jsonable(v: Any) -> Any:
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v)
    return v


@contextmanager
def _frozen_heap() -> Iterator[None]:
    """The objects alive on entry left out of the garbage collector's scans until exit
    (:func:`gc.freeze`); the chunk's own objects are collected as usual.

    A chunk makes and drops thousands of objects (scenarios, rows); their allocations
    trigger collections, and each full one walked every object of the process (numba's,
    the campaign's expanded runs): a quarter of the campaign's per-flight Python time.
    Left alone if the caller froze objects already (their freeze is theirs to undo)."""
    if gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def compute_chunk(
    spec: CampaignSpec,
    runs: list[RunSpec],
    threads: int | None = None,
    maths: str = "vector",
    packs: DesignedPacks | None = None,
) -> list[dict[str, Any]]:
    """Fly the runs of one chunk; one row per run (a run that raises gets status "error").

    ``maths`` chooses the kernel's special functions (:func:`~rpfc.campaign.fly_batch`):
    the vector ones (default: faster, each within 1 ulp of the library, every metric
    within 1e-9 of the IEEE kernel's) or the IEEE library ("ieee", the reference).

    Parameters
    ----------
    spec : CampaignSpec
        The campaign (its base scenario and parameters).
    runs : list of RunSpec
        The runs of the chunk (index, seed, parameters).
    threads : int, optional
        numba threads of the batch kernel (default: numba's setting).
    maths : {"vector", "ieee"}, optional
        The kernel's special functions.
    packs : dict, optional
        Loop designs made by the calling process
        (:func:`~rpfc.sim.designs.designed_packs`): a worker uses them instead of
        designing those loops again.

    Returns
    -------
    list of dict
        One row per run, in the order of ``runs``: run, seed, parameters, status,
        ``status_step`` (-1 if flown whole) and the metrics (ISE m^2 / rad^2, MSV
        (rad/s)^2, largest tilt deg, saturation shares).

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
    with _frozen_heap():
        if packs:
            adopt_packs(packs)
        scenarios: list[Scenario | BaseException] = []
        for run in runs:
            try:
                scenarios.append(spec.scenario(run))
            except RpfcError as exc:
                scenarios.append(exc)
        out = fly_batch(scenarios, threads=threads, maths=maths)
        metrics, saturation = out.metrics.tolist(), out.saturation.tolist()  # Python floats
        clipped = out.clipped.tolist()
        names = spec.parameter_names
        columns = (*_FIRST, *names, *_STATUS, *METRIC_NAMES, "clipped_steps", *_SATURATION_NAMES)
        rows = []
        for j, run in enumerate(runs):
            sc = scenarios[j]
            given = run.parameters
            step = out.status_step[j]
            values = (
                run.index,
                run.seed,
                *[_jsonable(given.get(key)) for key in names],
                sc.controller.kind if not isinstance(sc, BaseException) else None,
                out.status[j],
                -1 if step is None else step,
                out.messages[j],
                *metrics[j],
                clipped[j],
                *saturation[j],
            )
            rows.append(dict(zip(columns, values, strict=True)))
        return rows
