"""What each engine flies: one table, checked when the package loads.

The engines are the readable Python engine ("python"), the compiled single flight
("compiled", :func:`rpfc.simulate`) and the compiled batch kernels of the campaigns
("batch", :func:`rpfc.campaign.batch.fly_batch`: lockstep or per-flight). Each row of
:data:`SUPPORT` names a scenario feature, how to recognise it and the engines that fly
it; a scenario an engine cannot fly is refused with the feature's name (the batch flies
such a run through the compiled single flight when that one can).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

from rpfc._jit import available
from rpfc.sim.kinds import COMPILED_CONTROLLER_KINDS, CONTROLLER_KINDS, ENGINE_NAMES
from rpfc.sim.layout import LOOP_NAMES
from rpfc.sim.packing import INTEGRATOR_CODES, packable

if TYPE_CHECKING:
    from rpfc.sim.loops import ControllerSpec
    from rpfc.sim.specs import Scenario, SimulationSettings

__all__ = [
    "ENGINES",
    "NO_NUMBA",
    "SUPPORT",
    "Feature",
    "support_markdown",
    "table_reason",
    "unsupported_reason",
]

#: The engines of the table.
ENGINES: tuple[str, ...] = ("python", "compiled", "batch")


class Feature(NamedTuple):
    """One row of :data:`SUPPORT`: a scenario feature and the engines that fly it."""

    name: str
    reads: str  # the scenario's section that shows the feature
    # of that section (whichever its type): None, or what it uses
    present: Callable[[Any], str | None]
    engines: frozenset[str]


def _loop_kinds(c: ControllerSpec) -> str | None:
    for loop in LOOP_NAMES:
        kind = getattr(c, loop).kind or c.kind
        if kind not in COMPILED_CONTROLLER_KINDS:
            return f"controller kind {kind!r} ({loop} loop)"
    return None


def _integrator(simulation: SimulationSettings) -> str | None:
    name = simulation.integrator
    return None if name in INTEGRATOR_CODES else f"integrator {name!r}"


def _component(what: str) -> Callable[[Any], str | None]:
    def present(section: Any) -> str | None:
        components = getattr(type(section), "components", None)
        if components is not None:  # a declared kind: its component's class answers
            built: Any = components[section.kind]
        else:  # a user's object
            built = section.build()
        return None if packable(built) else f"a {what} without parameters()"

    return present


def _flag(label: str) -> Callable[[Any], str | None]:
    return lambda section: label if section.active else None


_ALL = frozenset(ENGINES)
#: The table: a feature the scenario has (``present`` returns what) flies on these
#: engines only.
SUPPORT: tuple[Feature, ...] = (
    Feature(
        "controller kinds other than pfc/rpfc", "controller", _loop_kinds, frozenset({"python"})
    ),
    Feature("integrators other than rk4/euler", "simulation", _integrator, frozenset({"python"})),
    Feature("custom commands", "command", _component("command"), frozenset({"python"})),
    Feature("custom disturbances", "disturbance", _component("disturbance"), frozenset({"python"})),
    Feature("wind", "wind", _flag("wind"), frozenset({"python", "compiled"})),
    Feature("sensor noise", "sensors", _flag("sensor noise"), frozenset({"python", "compiled"})),
)


def _check_table() -> None:
    """The table names only known engines, and the compiled kinds are controller kinds."""
    for row in SUPPORT:
        if not row.engines <= _ALL or "python" not in row.engines:
            raise RuntimeError(f"engine table: bad engines in row {row.name!r}")
    if not set(COMPILED_CONTROLLER_KINDS) <= set(CONTROLLER_KINDS):
        raise RuntimeError("engine table: a compiled controller kind is not a controller kind")
    if not {"compiled", "python"} <= set(ENGINE_NAMES):
        raise RuntimeError("engine table: the scenario engines changed")


_check_table()


def unsupported_reason(scenario: Scenario, engine: str = "compiled") -> str | None:
    """Why ``engine`` (one of :data:`ENGINES`) cannot fly ``scenario``, or None.

    Examples
    --------
    >>> import rpfc
    >>> s = rpfc.paper_scenario("pfc", 1)
    >>> unsupported_reason(s, "python") is None
    True
    >>> d = s.to_dict(); d["wind"] = {"steady": [1.0, 0.0, 0.0]}
    >>> unsupported_reason(rpfc.load_scenario(d), "batch")
    'the batch engine does not fly wind (wind)'
    """
    if engine not in _ALL:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    if engine != "python" and not available():
        return NO_NUMBA
    return table_reason(scenario, engine)


#: Why no compiled engine flies (:func:`rpfc._jit.available` is False).
NO_NUMBA = "numba is not installed (pip install numba) or RPFC_DISABLE_NUMBA=1"


def table_reason(scenario: Scenario, engine: str) -> str | None:
    """The first row of :data:`SUPPORT` that keeps ``engine`` from flying ``scenario``,
    as :func:`unsupported_reason` says it, or None; numba's presence is not checked
    (a batch checks it once for all its runs).

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    engine : str
        One of :data:`ENGINES`.

    Returns
    -------
    str or None
        The reason, or None if the table lets ``engine`` fly ``scenario``.
    """
    for i, row in enumerate(SUPPORT):
        if engine in row.engines:
            continue
        section = getattr(scenario, row.reads)
        hit = _ANSWERS.get((i, id(section)))
        if hit is None or hit[0] is not section:
            if len(_ANSWERS) >= 4096:
                _ANSWERS.clear()
            hit = _ANSWERS[i, id(section)] = (section, row.present(section))
        if hit[1] is not None:
            return f"the {engine} engine does not fly {row.name} ({hit[1]})"
    return None


#: Each row's answer, remembered by the very (immutable) section it read, which it holds
#: (its id is not reused meanwhile): the runs of a campaign share most of their sections.
_ANSWERS: dict[tuple[int, int], tuple[object, str | None]] = {}


def support_markdown() -> str:
    """The table as Markdown (the docs' performance page shows it).

    Examples
    --------
    >>> print(support_markdown().splitlines()[0])
    | feature | python | compiled | batch |
    """
    lines = ["| feature | " + " | ".join(ENGINES) + " |", "|---" * (len(ENGINES) + 1) + "|"]
    for row in SUPPORT:
        marks = ("yes" if e in row.engines else "no" for e in ENGINES)
        lines.append(f"| {row.name} | " + " | ".join(marks) + " |")
    return "\n".join(lines)
