"""Reading a tune file and building its problem and knobs."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pydantic

from rpfc.errors import ScenarioError, TuneError
from rpfc.fields import error_message
from rpfc.io import read_toml
from rpfc.schema.tune import TuneFile
from rpfc.tuning.problem import TuneProblem
from rpfc.tuning.space import Knob, LoopBase, check_knobs, knobs_of

__all__ = ["build_problem", "knobs_for", "read_tune_file", "validate_tune"]


def validate_tune(data: Any) -> TuneFile:
    """Validate a parsed tune file against its declaration (:mod:`rpfc.schema.tune`).

    Raises
    ------
    TuneError
        Naming the dotted key at fault (a :class:`~rpfc.ScenarioError`).

    Examples
    --------
    >>> validate_tune({"design": "d.toml", "objectives": ["ise"], "space": {"first_poin": {}}})
    Traceback (most recent call last):
    ...
    rpfc.errors.TuneError: tune file: unknown key space.first_poin; allowed keys in [space]: ...
    """
    if not isinstance(data, dict):
        raise TuneError(f"a tune file must be a table, got {type(data).__name__}")
    try:
        return TuneFile.model_validate(data)
    except pydantic.ValidationError as exc:
        raise TuneError("tune file: " + error_message(exc, TuneFile)) from None


def read_tune_file(
    source: str | Path | dict[str, Any], folder: Path | None = None
) -> tuple[TuneFile, Path, str]:
    """(declaration, folder of its relative paths, study name) of a tune file or dict."""
    if isinstance(source, dict):
        data, here, stem = source, folder or Path.cwd(), "tune"
    else:
        path = Path(source)
        data = read_toml(path, TuneError, "tune")
        here, stem = path.parent, path.stem
    declared = validate_tune(data)
    return declared, here, declared.name or stem


def _loop_base(table: Any) -> LoopBase:
    spoints = getattr(table, "sigma_coincidence_points", None)
    return LoopBase(
        coincidence_points=tuple(table.coincidence_points),
        time_constant=float(table.time_constant),
        sigma_coincidence_points=None if spoints is None else tuple(spoints),
        sigma_time_constant=getattr(table, "sigma_time_constant", None),
    )


def build_problem(declared: TuneFile, here: Path) -> TuneProblem:
    """The :class:`TuneProblem` of a tune file (its design file or scenario, read now)."""
    if declared.design is not None:
        from rpfc.designfile import controller_from_dict, validate_design
        from rpfc.errors import DesignError

        path = Path(declared.design)
        path = path if path.is_absolute() else here / path
        data = read_toml(path, DesignError, "design")
        controller = controller_from_dict(data)  # validates, converts seconds to samples
        d = controller.design
        pfc: Any = getattr(d, "pfc", d)
        ctrl = validate_design(data).controller
        what = f"the design file's controller (kind {ctrl.kind})"
        check_knobs(declared.space, type(ctrl).model_fields, what)
        table = ctrl.model_copy(
            update={
                "coincidence_points": pfc.coincidence_points,
                "sigma_coincidence_points": getattr(d, "sigma_coincidence_points", None),
            }
        )
        mm = declared.mismatch
        mismatch = (
            None
            if mm is None
            else {
                "factors": {k: dict([dist.pick()]) for k, dist in mm.factors.items()},
                "plants": [p.model_dump(exclude_none=True) for p in mm.plants],
                "draws": len(mm.plants) or mm.draws,
                "seed": mm.seed,
                "quantile": mm.quantile,
            }
        )
        goals = tuple(dict.fromkeys([*declared.objectives, *declared.constraints]))
        problem = TuneProblem(
            kind="linear",
            target=data,
            bases={"": _loop_base(table)},
            dt=d.model.dt,
            goals=goals,
            mismatch=mismatch,
        )
        if mismatch is not None:
            from rpfc.tuning.mismatch import draw_plants

            draw_plants(data["plant"], mismatch, 1, mm.seed if mm else 0)  # refuse bad keys now
        return problem
    from rpfc.sim.scenario import load_scenario
    from rpfc.sim.scenario_file import is_preset_name

    target: str = declared.scenario or ""
    if not is_preset_name(target):
        p = Path(target)
        target = str(p if p.is_absolute() else (here / p).resolve())
    scenario = load_scenario(target)
    if scenario.controller.kind not in ("pfc", "rpfc"):
        raise ScenarioError(
            "scenario: controller.kind must be pfc or rpfc to tune, "
            f"got {scenario.controller.kind!r}"
        )
    for loop in ("translational", "rotational"):
        space, settings = getattr(declared.space, loop), getattr(scenario.controller, loop)
        if space is not None:
            what = f"the scenario's {loop} loop (kind {settings.KIND})"
            check_knobs(space, settings.keys, what, f"{loop}.")
    flights = declared.flights
    return TuneProblem(
        kind="flights",
        target=target,
        bases={
            loop: _loop_base(getattr(scenario.controller, loop))
            for loop in ("translational", "rotational")
        },
        dt=scenario.simulation.dt,
        random={k: dict([dist.pick()]) for k, dist in flights.random.items()},
        draws=flights.draws,
        seed=flights.seed,
        metric=flights.metric,
        weight=scenario.vehicle.mass * scenario.vehicle.gravity,
    )


def knobs_for(declared: TuneFile, problem: TuneProblem) -> list[Knob]:
    """Every Optuna parameter of the tune (``knob`` or ``loop.knob``)."""
    if problem.kind == "linear":
        return knobs_of(declared.space, problem.dt)
    knobs: list[Knob] = []
    for loop in ("translational", "rotational"):
        space = getattr(declared.space, loop)
        if space is not None:
            knobs += knobs_of(space, problem.dt, prefix=f"{loop}.")
    return knobs
