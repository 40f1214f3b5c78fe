"""The outputs of a tune: the Pareto front (table and figure), the chosen design as a file,
each knob's importance, the validation on a fresh draw, and ``summary.json``."""

from __future__ import annotations

import copy
import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rpfc.io import atomic_path, atomic_write_text, write_json
from rpfc.schema.tune import FLIGHT_GOAL_UNITS, GOAL_UNITS, KNOB_UNITS, MAXIMIZED, TuneFile
from rpfc.tuning._toml import compact_toml
from rpfc.tuning.problem import TuneProblem, design_dict, flight_goals, fly, scenario_parameters
from rpfc.tuning.validation import bound_warnings, held_knobs, linear_validation

if TYPE_CHECKING:  # Optuna is an extra, imported when a tune runs
    from optuna import Study
    from optuna.trial import FrozenTrial

    from rpfc.tuning.space import Knob

__all__ = [
    "TuneResult",
    "chosen_file_text",
    "compact_toml",
    "feasible_front",
    "goal_unit",
    "knob_text",
    "knobs_text",
    "number",
    "write_outputs",
]

#: Below this magnitude a goal is printed as 0 (a float round-off such as 8.9e-14 %).
ZERO_FLOOR = 1e-9


def number(value: float, digits: int = 4) -> str:
    """``value`` to ``digits`` significant digits, 0 below :data:`ZERO_FLOOR`.

    Examples
    --------
    >>> number(8.881784197001252e-14), number(0.0361789), number(310.42), number(-2e-9)
    ('0', '0.03618', '310.4', '-2e-09')
    """
    if math.isfinite(value) and abs(value) < ZERO_FLOOR:
        return "0"
    return f"{value:.{digits}g}"


def goal_unit(goal: str, metric: str | None = None) -> str:
    """The unit of a goal: of a design file (``metric`` None,
    :data:`rpfc.schema.tune.GOAL_UNITS`) or of flights (``metric`` "position" or
    "attitude", :data:`rpfc.schema.tune.FLIGHT_GOAL_UNITS`; an attitude ISE is in rad²).

    Examples
    --------
    >>> goal_unit("median_ise"), goal_unit("median_ise", "position")
    ('output² s', 'm²')
    >>> goal_unit("p95_ise", "attitude")
    'rad²'
    """
    if metric is None:
        return GOAL_UNITS.get(goal, "")
    if metric == "attitude" and goal in ("median_ise", "p95_ise"):
        return "rad²"
    return FLIGHT_GOAL_UNITS.get(goal, "")


def knob_text(name: str, value: float, dt: float, sampled: float | None = None) -> str:
    """``name = value unit``; a point also in seconds (``first_point = 4 samples (0.04 s)``);
    ``sampled``: the value Optuna sampled, named when it prints otherwise than ``value``
    (the value the tuned controller holds, :func:`~rpfc.tuning.validation.held_knobs`).

    Examples
    --------
    >>> knob_text("first_point", 4, 0.01), knob_text("translational.time_constant", 0.2, 0.01)
    ('first_point = 4 samples (0.04 s)', 'translational.time_constant = 0.2 s')
    >>> knob_text("point_spread", 3.0, 0.01, sampled=2.089)
    'point_spread = 3 (ratio; sampled 2.089, rounded to the points in whole samples)'
    """
    unit = KNOB_UNITS.get(name.rsplit(".", 1)[-1], "")
    text = f"{name} = {number(value)}"
    note = ""
    if sampled is not None and number(sampled) != number(value):
        note = f"sampled {number(sampled)}, rounded to the points in whole samples"
    if unit == "samples":
        return f"{text} samples ({number(value * dt)} s{'; ' + note if note else ''})"
    if unit == "ratio":
        return f"{text} (ratio{'; ' + note if note else ''})"
    text = f"{text} {unit}" if unit else text
    return f"{text} ({note})" if note else text


def knobs_text(chosen: dict[str, Any], dt: float) -> str:
    """The chosen trial's knobs (:func:`knob_text`): the values the tuned file holds
    (``chosen["knobs"]``), each with the sampled one where they differ.

    Parameters
    ----------
    chosen : dict
        A Pareto row: ``params`` (as sampled) and ``knobs`` (as held; optional).
    dt : float
        Sampling time, s (a point is also given in seconds).
    """
    held = chosen.get("knobs", chosen["params"])
    return ", ".join(knob_text(k, held.get(k, v), dt, v) for k, v in chosen["params"].items())


@dataclass
class TuneResult:
    """What :func:`tune` found.

    Attributes
    ----------
    study : optuna.Study
    declared : TuneFile
    problem : TuneProblem
    baseline : dict
        The base design's goals (the same evaluation as a trial).
    chosen : dict
        ``{"number", "params", "goals", "knobs"}`` of the chosen trial (feasible, on the
        Pareto front, best first objective): ``params`` as Optuna sampled them, ``knobs``
        the values the tuned file holds (a spread after its points are rounded to whole
        samples); None if no trial was feasible.
    pareto : list of dict
        The feasible Pareto front, one dict per trial (the same keys).
    importance : dict
        Knob -> importance (0-1) for the first objective (``optuna.importance``).
    validation : dict
        ``{"baseline": goals, "chosen": goals, "draws", "seed"}`` on a fresh draw (flights,
        or the true plants of a design file's ``[mismatch]``).
    warnings : list of str
        Chosen knobs that sit at a bound of the space.
    files : dict
        Output name -> path.
    seconds : float
        Wall time of this invocation, s.
    evaluated : int
        Trials evaluated by this invocation (flights: times the per-trial draws).
    """

    study: Study
    declared: TuneFile
    problem: TuneProblem
    baseline: dict[str, float]
    chosen: dict[str, Any] | None
    pareto: list[dict[str, Any]]
    importance: dict[str, float]
    validation: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    files: dict[str, Path] = field(default_factory=dict)
    seconds: float = 0.0
    evaluated: int = 0


def _finite(v: Any) -> Any:
    """``v`` with every non-finite float as None (JSON has no inf)."""
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _feasible(t: FrozenTrial) -> bool:
    return all(c <= 0.0 for c in t.user_attrs.get("constraints", [1.0]))


def feasible_front(study: Study, declared: TuneFile) -> list[dict[str, Any]]:
    """The feasible, non-dominated trials, best first objective first."""
    import optuna

    done = [
        t
        for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
        if _feasible(t)
    ]
    signs = [-1.0 if g in MAXIMIZED else 1.0 for g in declared.objectives]

    def key(t: FrozenTrial) -> list[float]:
        return [s * v for s, v in zip(signs, t.values, strict=True)]

    keys = {t.number: key(t) for t in done}

    def dominated(a: FrozenTrial) -> bool:
        ka = keys[a.number]
        return any(
            all(x <= y for x, y in zip(keys[b.number], ka, strict=True)) and keys[b.number] != ka
            for b in done
        )

    front = sorted((t for t in done if not dominated(t)), key=lambda t: (keys[t.number], t.number))
    return [
        {"number": t.number, "params": dict(t.params), "goals": dict(t.user_attrs["goals"])}
        for t in front
    ]


def _table(
    front: list[dict[str, Any]],
    baseline: dict[str, float],
    declared: TuneFile,
    metric: str | None,
) -> str:
    goals = list(declared.objectives) + [
        g for g in declared.constraints if g not in declared.objectives
    ]
    knobs = sorted({k for row in front for k in row["params"]})

    def titled(name: str, unit: str) -> str:
        return f"{name} ({unit})" if unit and unit != "1" else name

    head = [
        "trial",
        *(titled(g, goal_unit(g, metric)) for g in goals),
        *(titled(k, KNOB_UNITS.get(k.rsplit(".", 1)[-1], "")) for k in knobs),
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    base = ["base", *(number(baseline[g]) for g in goals), *("" for _ in knobs)]
    lines.append("| " + " | ".join(base) + " |")
    for row in front:
        cells = [str(row["number"]), *(number(row["goals"][g]) for g in goals)]
        held = row.get("knobs", row["params"])
        cells += [number(held[k]) if k in held else "" for k in knobs]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _figure(study: Study, front: list[dict[str, Any]], baseline: dict[str, float],
            declared: TuneFile, path: Path) -> None:  # fmt: skip
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    goals = list(declared.objectives)
    gx = goals[0]
    gy = goals[1] if len(goals) > 1 else None
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    trials = [t for t in study.trials if "goals" in t.user_attrs]
    ok = [t for t in trials if _feasible(t)]
    bad = [t for t in trials if not _feasible(t)]

    def xy(ts: list[FrozenTrial]) -> tuple[list[float], list[float]]:
        xs = [t.user_attrs["goals"][gx] for t in ts]
        ys = [t.user_attrs["goals"][gy] if gy else t.number for t in ts]
        return xs, ys

    styles: tuple[tuple[list[FrozenTrial], dict[str, Any]], ...] = (
        (bad, {"c": "0.8", "label": "infeasible"}),
        (ok, {"c": "tab:blue", "alpha": 0.5, "label": "feasible trials"}),
    )
    for ts, style in styles:
        xs, ys = xy(ts)
        fin = [(a, b) for a, b in zip(xs, ys, strict=True) if math.isfinite(a) and math.isfinite(b)]
        if fin:
            px, py = zip(*fin, strict=True)
            ax.scatter(px, py, s=12, **style)
    if front:
        fx = [r["goals"][gx] for r in front]
        fy = [r["goals"][gy] if gy else r["number"] for r in front]
        ax.plot(fx, fy, "o-", c="tab:red", ms=5, label="Pareto front")
        ax.scatter([fx[0]], [fy[0]], marker="*", s=180, c="tab:red", zorder=5, label="chosen")
    by = baseline[gy] if gy else 0
    if math.isfinite(baseline[gx]) and math.isfinite(by):
        ax.scatter([baseline[gx]], [by], marker="s", s=60, c="k", zorder=5, label="base design")
    near = [(r["goals"][gx], r["goals"][gy] if gy else r["number"]) for r in front]
    near.append((baseline[gx], by))
    near = [(a, b) for a, b in near if math.isfinite(a) and math.isfinite(b)]
    if near and gy:  # the front and the base design, not the diverged trials
        xs_, ys_ = zip(*near, strict=True)
        pad_x = 0.25 * (max(xs_) - min(xs_)) or 0.1 * abs(max(xs_)) or 1.0
        pad_y = 0.25 * (max(ys_) - min(ys_)) or 0.1 * abs(max(ys_)) or 1.0
        ax.set_xlim(min(xs_) - pad_x, max(xs_) + 2 * pad_x)
        ax.set_ylim(min(ys_) - pad_y, max(ys_) + 2 * pad_y)
    metric = declared.flights.metric if declared.scenario is not None else None

    def label(goal: str) -> str:
        unit = goal_unit(goal, metric)
        return f"{goal} ({unit})" if unit and unit != "1" else goal

    ax.set_xlabel(label(gx))
    ax.set_ylabel(label(gy) if gy else "trial")
    ax.set_title(f"{study.study_name}: {len(trials)} trials", parse_math=False)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def chosen_file_text(problem: TuneProblem, params: dict[str, float], header: str = "") -> str:
    """The chosen design as a file: a design file (linear) or a scenario file (flights),
    with ``header`` (lines) as comments on top."""
    if problem.kind == "linear":
        return compact_toml(design_dict(problem, params), header)
    from rpfc.campaign.spec import apply_parameters
    from rpfc.sim.scenario import load_scenario, scenario_to_toml

    scenario = apply_parameters(load_scenario(problem.target), scenario_parameters(problem, params))
    comments = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines())
    return comments + ("\n" if comments else "") + scenario_to_toml(scenario)


def versions() -> dict[str, str]:
    """The versions a study's trials depend on: rpfc's (the designs and flights) and
    Optuna's (its samplers ask other trials from one release to the next: the same tune
    file and seed can choose another trial)."""
    import optuna

    import rpfc

    return {"rpfc": rpfc.__version__, "optuna": optuna.__version__}


def made_with() -> str:
    """:func:`versions` as text, e.g. ``"rpfc 0.9.0, Optuna 5.1.0"``."""
    v = versions()
    return f"rpfc {v['rpfc']}, Optuna {v['optuna']}"


def _header(
    study: Study,
    declared: TuneFile,
    problem: TuneProblem,
    chosen: dict[str, Any],
    baseline: dict[str, float],
    source: Path | None,
) -> str:
    """What the tuned file is: the tune, its source, seed, goals and knobs."""
    metric = problem.metric if problem.kind == "flights" else None
    goals = list(dict.fromkeys([*declared.objectives, *declared.constraints]))

    def values(g: dict[str, float]) -> str:
        units = {k: goal_unit(k, metric) for k in goals}
        return ", ".join(
            f"{k} = {number(g[k])}" + (f" {units[k]}" if units[k] not in ("", "1") else "")
            for k in goals
            if k in g
        )

    target = declared.design if declared.design is not None else declared.scenario
    where = f" ({source})" if source is not None else ""
    lines = [
        f"Tuned by rpfc tune: study {study.study_name!r}{where}, trial {chosen['number']} "
        f"of {len(study.trials)}, sampler {declared.sampler}, seed {declared.seed} "
        f"({made_with()}).",
        f"Base: {target}. Objectives: {', '.join(declared.objectives)} (the first chooses "
        "on the Pareto front).",
    ]
    limits = [
        f"{g} <= {lim.max}"
        if lim.min is None
        else f"{lim.min} <= {g}"
        if lim.max is None
        else f"{lim.min} <= {g} <= {lim.max}"
        for g, lim in declared.constraints.items()
    ]
    if limits:
        lines.append("Constraints: " + ", ".join(limits) + ".")
    lines.append("Goals: " + values(chosen["goals"]) + ".")
    lines.append("Base design: " + values(baseline) + ".")
    lines.append("Knobs: " + knobs_text(chosen, problem.dt) + ".")
    return "\n".join(lines)


def _importance(study: Study, declared: TuneFile) -> dict[str, float]:
    import optuna

    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    if len(done) < 4 or not done[0].params:
        return {}
    import warnings

    # PED-ANOVA needs no scikit-learn (fANOVA does); Optuna marks it experimental
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        warnings.simplefilter("ignore", UserWarning)  # its notes on the target and quantiles
        evaluator = optuna.importance.PedAnovaImportanceEvaluator()
        try:
            imp = optuna.importance.get_param_importances(
                study, evaluator=evaluator, target=lambda t: t.values[0]
            )
        except (RuntimeError, ValueError):  # too few distinct values
            return {}
    return {k: float(v) for k, v in imp.items()}


#: The files :func:`write_outputs` writes into the output folder (beside study.sqlite3).
OUTPUT_FILES = (
    "pareto.csv",
    "pareto.md",
    "pareto.png",
    "importance.json",
    "tuned.toml",
    "summary.json",
)


def write_outputs(
    study: Study,
    declared: TuneFile,
    problem: TuneProblem,
    baseline: dict[str, float],
    limits: dict[str, tuple[float, float]],
    out: Path,
    validate: bool,
    source: Path | None = None,
    space_knobs: list[Knob] | None = None,
) -> TuneResult:
    """Write every output of a finished study; return the :class:`TuneResult`
    (``source``: the tune file, named in the tuned file's header)."""
    front = feasible_front(study, declared)
    for row in front:  # the values the design of each trial holds
        row["knobs"] = held_knobs(problem, row["params"])
    chosen = front[0] if front else None
    files: dict[str, Path] = {"study": out / "study.sqlite3"}
    with atomic_path(out / "pareto.csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        goals = sorted({g for r in front for g in r["goals"]})
        knobs = sorted({k for r in front for k in r["params"]})
        w.writerow(["trial", *goals, *knobs])
        for r in front:
            w.writerow(
                [r["number"], *(r["goals"][g] for g in goals), *(r["knobs"][k] for k in knobs)]
            )
    files["pareto.csv"] = out / "pareto.csv"
    metric = problem.metric if problem.kind == "flights" else None
    atomic_write_text(out / "pareto.md", _table(front, baseline, declared, metric))
    files["pareto.md"] = out / "pareto.md"
    _figure(study, front, baseline, declared, out / "pareto.png")
    files["pareto.png"] = out / "pareto.png"
    importance = _importance(study, declared)
    write_json(out / "importance.json", importance)
    files["importance.json"] = out / "importance.json"
    if chosen is not None:
        header = _header(study, declared, problem, chosen, baseline, source)
        atomic_write_text(out / "tuned.toml", chosen_file_text(problem, chosen["params"], header))
        files["tuned.toml"] = out / "tuned.toml"
    validation: dict[str, Any] = {}
    fl = declared.flights
    if validate and problem.kind == "flights" and chosen is not None and fl.validate_draws > 0:
        base_rows = fly(problem, {}, fl.validate_draws, fl.validate_seed)
        rows = fly(problem, scenario_parameters(problem, chosen["params"]), fl.validate_draws,
                   fl.validate_seed)  # fmt: skip
        validation = {
            "draws": fl.validate_draws,
            "seed": fl.validate_seed,
            "baseline": flight_goals(base_rows, problem.metric),
            "chosen": flight_goals(rows, problem.metric),
        }
    mm = declared.mismatch
    if validate and mm is not None and chosen is not None and mm.validate_draws > 0:
        validation = linear_validation(problem, chosen["params"], mm.validate_draws,
                                       mm.validate_seed)  # fmt: skip
    notes = (
        []
        if chosen is None
        else bound_warnings(space_knobs or [], chosen["params"], chosen["knobs"])
    )
    summary = {
        "study": study.study_name,
        "objectives": list(declared.objectives),
        "constraints": {k: list(v) for k, v in limits.items()},
        "trials": len(study.trials),
        "versions": versions(),
        "baseline": baseline,
        "chosen": copy.deepcopy(chosen),
        "pareto": front,
        "importance": importance,
        "validation": validation,
        "warnings": notes,
    }
    write_json(out / "summary.json", _finite(summary))
    files["summary.json"] = out / "summary.json"
    return TuneResult(
        study=study,
        declared=declared,
        problem=problem,
        baseline=baseline,
        chosen=chosen,
        pareto=front,
        importance=importance,
        validation=validation,
        warnings=notes,
        files=files,
    )
