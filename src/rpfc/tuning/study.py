"""``rpfc.tune``: an Optuna study over the knobs of a design file or a scenario.

The study runs in batches: ``batch`` trials are asked together, evaluated in parallel
(local processes, a Dask cluster, or in this process), and told back in the order they
were asked, so a seed gives the same trials whatever the number of workers and however
long each trial takes. The study lives in SQLite (``OUT/study.sqlite3``): rerunning the
same tune resumes it (trials that were running when it stopped are marked failed and
asked again). The study records the tune's objectives, space and constraints; a rerun
with any of them changed is refused.
"""

from __future__ import annotations

import contextlib
import json
import math
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, Protocol

from rpfc.errors import DesignError, ScenarioError
from rpfc.schema.tune import MAXIMIZED, TuneFile
from rpfc.tuning.outputs import TuneResult, feasible_front, write_outputs
from rpfc.tuning.problem import safe_evaluate
from rpfc.tuning.setup import build_problem, knobs_for, read_tune_file

if TYPE_CHECKING:  # Optuna is an extra, imported when a tune runs
    from optuna import Study
    from optuna.samplers import BaseSampler
    from optuna.trial import FrozenTrial, Trial

__all__ = ["TuneResult", "tune"]


def _optuna() -> ModuleType:
    try:
        import optuna
    except ImportError as exc:
        raise DesignError("rpfc tune needs Optuna: pip install 'rpfc[tune]'") from exc
    return optuna


def _sampler(
    optuna: ModuleType,
    declared: TuneFile,
    constraints: Callable[[FrozenTrial], Sequence[float]],
    done: int,
) -> BaseSampler:
    """The sampler of the batch that starts after ``done`` finished trials, seeded from the
    file's seed and ``done``: a study resumed at a batch boundary asks the same trials as
    one that never stopped."""
    seed = (declared.seed * 1_000_003 + done) % 2**32
    # Optuna >= 5 reads the constraints the trial stores (Trial.set_constraint); 4.x needs
    # constraints_func (deprecated in 5).
    extra = {} if _STORES_CONSTRAINTS(optuna) else {"constraints_func": constraints}
    # Optuna 4.x flags multivariate and constraints_func as experimental on every sampler
    # made (one a batch): chosen on purpose here, so not the user's warning.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if declared.sampler == "nsga2":
            return optuna.samplers.NSGAIISampler(seed=seed, **extra)
        if declared.sampler == "random":
            return optuna.samplers.RandomSampler(seed=seed)
        return optuna.samplers.TPESampler(
            seed=seed, multivariate=True, n_startup_trials=10, **extra
        )


def _STORES_CONSTRAINTS(optuna: ModuleType) -> bool:
    return hasattr(optuna.trial.Trial, "set_constraint")


def violations(goals: dict[str, float], limits: dict[str, tuple[float, float]]) -> list[float]:
    """Optuna's constraint values (<= 0 feasible) of a trial's goals.

    Examples
    --------
    An infinite goal is what it says: a gain margin of ``inf`` (no gain destabilises the
    loop) meets any minimum and breaks any maximum.

    >>> violations({"overshoot": 3.0, "ise": 1.0}, {"overshoot": (-math.inf, 2.0)})
    [1.0]
    >>> violations({"gain_margin": math.inf}, {"gain_margin": (6.0, math.inf)})
    [-1.0]
    >>> violations({"gain_margin": -math.inf}, {"gain_margin": (6.0, math.inf)})
    [1e+30]
    """
    out: list[float] = []
    for name, (lo, hi) in limits.items():
        v = goals.get(name, math.nan)
        if math.isnan(v):
            out.append(1e30)
            continue
        over = -1.0 if not math.isfinite(hi) else (1e30 if v == math.inf else v - hi)
        under = -1.0 if not math.isfinite(lo) else (1e30 if v == -math.inf else lo - v)
        out.append(max(over, under) if math.isfinite(v) else max(over, under, -1.0))
    return out


def _limits(declared: TuneFile, baseline: dict[str, float]) -> dict[str, tuple[float, float]]:
    out = {}
    for name, lim in declared.constraints.items():
        hi = baseline[name] if lim.max == "baseline" else lim.max
        out[name] = (
            -math.inf if lim.min is None else float(lim.min),
            math.inf if hi is None else float(hi),
        )
    return out


class _Pending(Protocol):
    """A trial's evaluation under way: a local or a Dask future."""

    def result(self, timeout: float | None = None) -> Any: ...


@contextmanager
def _executor(workers: int, scheduler: str | None) -> Iterator[Callable[..., _Pending] | None]:
    """A ``submit(fn, *args)`` on local processes or Dask; None: evaluate in this process."""
    if scheduler:
        from rpfc.campaign.executors import DASK_CONNECT_TIMEOUT, dask_client

        client, cluster = dask_client(scheduler, None, DASK_CONNECT_TIMEOUT)
        try:
            yield client.submit
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        return
    if workers <= 1:
        yield None
        return
    import os

    from rpfc.campaign.executors import die_with_parent, spawn_context

    pool = ProcessPoolExecutor(
        workers, mp_context=spawn_context(), initializer=die_with_parent, initargs=(os.getpid(),)
    )
    try:
        yield pool.submit
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def tune(
    source: str | Path | dict[str, Any],
    out: str | Path = "tune-out",
    *,
    trials: int | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    validate: bool = True,
    progress: Callable[[int, int, dict[str, Any] | None, float], None] | None = None,
    folder: Path | None = None,
) -> TuneResult:
    """Tune the knobs of a design file or a scenario for the goals of a tune file.

    Parameters
    ----------
    source : path or dict
        The tune file (:mod:`rpfc.schema.tune`, ``rpfc schema tune``) or its dictionary.
    out : path
        Output folder: ``study.sqlite3`` (the study; rerun to resume), ``pareto.csv``,
        ``pareto.md``, ``pareto.png``, ``importance.json``, ``tuned.toml`` (the chosen
        design, a design or scenario file) and ``summary.json``.
    trials : int, optional
        Override the file's ``trials`` (the study's total, resumed trials included).
    workers : int
        Local processes evaluating trials (1: this process).
    scheduler : str, optional
        A Dask scheduler address instead of local processes.
    validate : bool
        Flights: fly the base and the chosen design on the fresh validation draw.
    progress : callable, optional
        ``progress(done, total, best, eta_seconds)`` after each batch.
    folder : Path, optional
        Where the paths of a dictionary ``source`` are relative to (default: cwd).

    Returns
    -------
    TuneResult

    Raises
    ------
    ScenarioError, DesignError
        A bad tune file (naming the key) or target (a knob it has not), or ``out`` holding
        the study of a tune with other objectives, space or constraints.
    """
    optuna = _optuna()

    declared, here, name = read_tune_file(source, folder)
    problem = build_problem(declared, here)
    knobs = knobs_for(declared, problem)
    total = declared.trials if trials is None else trials
    if total < 1:
        raise DesignError(f"trials must be >= 1, got {total}")
    if workers < 1:
        raise DesignError(f"workers must be >= 1, got {workers}")
    from rpfc.budget import check_tune

    if problem.kind == "flights":
        check_tune(total, problem.draws, declared.flights.validate_draws)
    else:
        check_tune(total)
    from rpfc.io import check_replaceable, ensure_dir, output_path

    out_dir = ensure_dir(out)  # removed again if the tune is refused before its study
    from rpfc.tuning.outputs import OUTPUT_FILES

    for fname in ("study.sqlite3", *OUTPUT_FILES):  # a link or FIFO is refused before the work
        check_replaceable(output_path(out_dir / fname))
    # the workers (or the scheduler) before the study: a bad --scheduler is refused before
    # anything is written; a pool of more processes than trials asked together would idle
    pool = contextlib.ExitStack()
    submit = pool.enter_context(_executor(min(workers, declared.batch, total), scheduler))
    with pool:
        start = time.perf_counter()
        baseline = safe_evaluate(problem, {})
        if "error" in baseline:
            raise DesignError(f"the base design cannot be evaluated: {baseline['error']}")
        limits = _limits(declared, baseline)

        def constraints(trial: FrozenTrial) -> list[float]:
            return list(trial.user_attrs.get("constraints", [1e30] * len(limits)))

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        # the study is the tune's resumable state: written in place, not staged with the outputs
        storage = f"sqlite:///{(ensure_dir(out, durable=True) / 'study.sqlite3').resolve()}"
        directions = ["maximize" if g in MAXIMIZED else "minimize" for g in declared.objectives]
        study = optuna.create_study(
            study_name=name,
            storage=storage,
            load_if_exists=True,
            directions=directions,
            sampler=_sampler(optuna, declared, constraints, 0),
        )
        if study.directions != [optuna.study.StudyDirection[d.upper()] for d in directions]:
            raise ScenarioError(
                f"{Path(out) / 'study.sqlite3'} holds study {name!r} with other objectives; "
                "use another --out or name"
            )
        _same_tune(study, declared, Path(out) / "study.sqlite3")
        running = optuna.trial.TrialState.RUNNING
        for t in study.get_trials(deepcopy=False, states=(running,)):
            study.tell(t.number, state=optuna.trial.TrialState.FAIL)  # interrupted: asked again
            study.enqueue_trial(t.params, skip_if_exists=True)
        done = _done(optuna, study)
        evaluated = 0
        deadline = None if declared.timeout is None else start + declared.timeout
        while done < total and (deadline is None or time.perf_counter() < deadline):
            study.sampler = _sampler(optuna, declared, constraints, done)
            asked = [study.ask() for _ in range(min(declared.batch, total - done))]
            values = [{k.name: k.suggest(t) for k in knobs} for t in asked]
            if submit is None:
                results = [safe_evaluate(problem, v) for v in values]
            else:
                futures = [submit(safe_evaluate, problem, v) for v in values]
                results = [f.result() for f in futures]
            for trial, goals in zip(asked, results, strict=True):
                _tell(optuna, study, trial, goals, declared, limits)
            done += len(asked)
            evaluated += len(asked)
            if progress is not None:
                elapsed = time.perf_counter() - start
                eta = elapsed / max(evaluated, 1) * (total - done)
                progress(done, total, _best(study, declared), eta)
        path = None if isinstance(source, dict) else Path(source)
        result = write_outputs(
            study, declared, problem, baseline, limits, out_dir, validate, path, space_knobs=knobs
        )
        result.seconds = time.perf_counter() - start
        result.evaluated = evaluated
        return result


#: The parts of a tune file a resumed study must share with the one that made it
#: (recorded in the study's user attributes when it is made).
RECORDED = ("objectives", "space", "constraints")


def _tune_record(declared: TuneFile) -> dict[str, Any]:
    """What :data:`RECORDED` holds for ``declared``, as JSON reads it back.

    Examples
    --------
    >>> from rpfc.tuning.setup import validate_tune
    >>> d = validate_tune({"design": "d.toml", "objectives": ["ise"],
    ...                    "space": {"time_constant": {"low": 0.1, "high": 1}}})
    >>> _tune_record(d)["space"]
    {'time_constant': {'low': 0.1, 'high': 1.0, 'log': True}}
    """
    record = {
        "objectives": list(declared.objectives),
        "space": declared.space.model_dump(mode="json", exclude_none=True),
        "constraints": {
            goal: limit.model_dump(mode="json", exclude_none=True)
            for goal, limit in declared.constraints.items()
        },
    }
    return dict(json.loads(json.dumps(record)))


def _changes(old: Any, new: Any, where: str) -> list[str]:
    """The dotted keys where ``new`` differs from ``old``, each ``key: old -> new``."""
    if isinstance(old, dict) and isinstance(new, dict):
        out: list[str] = []
        for k in [*old, *(k for k in new if k not in old)]:
            out += _changes(old.get(k, "(none)"), new.get(k, "(none)"), f"{where}.{k}")
        return out
    return [] if old == new else [f"{where}: {old} -> {new}"]


def _same_tune(study: Study, declared: TuneFile, path: Path) -> None:
    """Refuse to resume ``study`` with another space, constraints or objectives than the
    tune that made it; record them on a study that has none (a new one)."""
    record = _tune_record(declared)
    held = study.user_attrs
    if not all(part in held for part in RECORDED):  # new, or made before the record
        for part in RECORDED:
            study.set_user_attr(part, record[part])
        return
    changed = [c for part in RECORDED for c in _changes(held[part], record[part], part)]
    if changed:
        shown = "; ".join(changed[:4]) + ("; ..." if len(changed) > 4 else "")
        raise ScenarioError(
            f"{path} holds study {study.study_name!r} of another tune ({shown}); its trials "
            "were asked in the old space and judged by the old goals: use another --out or "
            "name, or the old tune file to resume it"
        )


def _done(optuna: ModuleType, study: Study) -> int:
    """Trials evaluated: complete, or failed because the package refused the design (a
    trial interrupted while running is failed without an error and asked again)."""
    s = optuna.trial.TrialState
    return sum(
        t.state in (s.COMPLETE, s.PRUNED) or (t.state == s.FAIL and "error" in t.user_attrs)
        for t in study.get_trials(deepcopy=False)
    )


def _tell(
    optuna: ModuleType,
    study: Study,
    trial: Trial,
    goals: dict[str, Any],  # the goals (floats), or {"error": why}
    declared: TuneFile,
    limits: dict[str, tuple[float, float]],
) -> None:
    if "error" in goals:
        trial.set_user_attr("error", goals["error"])
        study.tell(trial, state=optuna.trial.TrialState.FAIL)
        return
    trial.set_user_attr("goals", goals)
    cons = violations(goals, limits)
    trial.set_user_attr("constraints", cons)
    if _STORES_CONSTRAINTS(optuna):
        for name, value in zip(limits, cons, strict=True):
            trial.set_constraint(name, value)
    vals = []
    for g in declared.objectives:
        v = goals[g]
        if math.isnan(v):  # a goal that could not be measured: the worst value
            v = -1e30 if g in MAXIMIZED else 1e30
        elif math.isinf(v):  # Optuna refuses inf: +-1e30 keeps its meaning
            v = math.copysign(1e30, v)
        vals.append(v)
    study.tell(trial, vals)


def _best(study: Study, declared: TuneFile) -> dict[str, Any] | None:
    front = feasible_front(study, declared)
    return front[0] if front else None
