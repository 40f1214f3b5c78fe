"""The paper's six flights (Tables 1-4) and their "as printed" variants, by name.

A preset name is ``paper-<controller>-condition<1|2|3>[-<variant>]``, e.g.
``paper-rpfc-condition2`` or ``paper-pfc-condition3-as-printed-disturbance``; the
readings behind the variants are in docs/readings.md.
"""

from __future__ import annotations

import math

from rpfc.errors import ScenarioError
from rpfc.sim.kinds import CONTROLLER_KINDS
from rpfc.sim.specs import (
    PAPER_DISTURBANCE_FREQUENCY,
    CommandSpec,
    ControllerSpec,
    DisturbanceSpec,
    Scenario,
)

__all__ = [
    "PAPER_DISTURBANCE_FREQUENCY",
    "PAPER_FORCE",
    "PAPER_MOMENT",
    "PAPER_VARIANTS",
    "PRINTED_DISTURBANCE_FREQUENCY",
    "paper_scenario",
    "parse_preset_name",
]

#: Paper-scenario variants: the fitted reading, and the printed Table 1/4 and eq. 90.
PAPER_VARIANTS = ("paper", "as-printed-disturbance", "as-printed-command", "as-printed")
#: Table 1 disturbance magnitudes: force per axis, N; moment per axis, N m.
PAPER_FORCE = 0.5
PAPER_MOMENT = 0.07
#: w_d as Table 1 prints it, rad/s (the fitted value is PAPER_DISTURBANCE_FREQUENCY).
PRINTED_DISTURBANCE_FREQUENCY = 2.0 * math.pi / 3.0


def parse_preset_name(name: str) -> tuple[str, int, str]:
    """Split a preset name into (controller, condition, variant).

    Examples
    --------
    >>> parse_preset_name("paper-rpfc-condition2-as-printed")
    ('rpfc', 2, 'as-printed')
    >>> parse_preset_name("paper-pfc-condition1")
    ('pfc', 1, 'paper')
    >>> parse_preset_name("paper-rpfc-two")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: preset name must look like 'paper-rpfc-condition2[-variant]', ...
    """
    parts = name.split("-") if isinstance(name, str) else []
    cond = parts[2].removeprefix("condition") if len(parts) > 2 else ""
    if (
        len(parts) < 3
        or parts[0] != "paper"
        or not parts[2].startswith("condition")
        or not cond.isdigit()
    ):
        raise ScenarioError(
            f"preset name must look like 'paper-rpfc-condition2[-variant]', got {name!r}"
        )
    variant = "-".join(parts[3:]) or "paper"
    if variant not in PAPER_VARIANTS:
        raise ScenarioError(
            f"preset variant must be one of {', '.join(map(repr, PAPER_VARIANTS))}, got {variant!r}"
        )
    return parts[1], int(cond), variant


def paper_scenario(controller: str, condition: int, variant: str = "paper") -> Scenario:
    """One of the paper's six flights (Tables 1-4), or an "as printed" variant.

    Parameters
    ----------
    controller : {"pfc", "rpfc"}
        Or a baseline kind ("mpc", "pid", "ismc", "ismc-bl") flying the same condition.
    condition : {1, 2, 3}
        1 nominal, 2 constant, 3 periodic disturbance (Table 4).
    variant : str, optional
        "paper" — the fitted reading that reproduces Tables 5-6 (docs/readings.md);
        "as-printed-disturbance" — Table 1/4 as printed (all components positive,
        w_d = 2 pi / 3); "as-printed-command" — eq. 90 as printed (diverges);
        "as-printed" — both.

    Returns
    -------
    Scenario

    Examples
    --------
    >>> paper_scenario("pfc", 3).disturbance.moment
    (0.07, 0.07, -0.07)
    """
    if controller not in CONTROLLER_KINDS:
        raise ScenarioError(f"controller must be 'pfc' or 'rpfc', got {controller!r}")
    if condition not in (1, 2, 3):
        raise ScenarioError(f"condition must be 1, 2 or 3, got {condition!r}")
    if variant not in PAPER_VARIANTS:
        raise ScenarioError(
            f"variant must be one of {', '.join(map(repr, PAPER_VARIANTS))}, got {variant!r}"
        )
    printed_dist = variant in ("as-printed-disturbance", "as-printed")
    printed_cmd = variant in ("as-printed-command", "as-printed")
    f, mo = PAPER_FORCE, PAPER_MOMENT
    if printed_dist:
        force, moment, wd = (f, f, f), (mo, mo, mo), PRINTED_DISTURBANCE_FREQUENCY
    else:
        force, moment, wd = (f, -f, f), (mo, mo, -mo), PAPER_DISTURBANCE_FREQUENCY
    kind = {1: "none", 2: "constant", 3: "periodic"}[condition]
    if condition == 1:
        disturbance = DisturbanceSpec()
    elif condition == 2:  # a constant disturbance reads no frequency
        disturbance = DisturbanceSpec(kind, force, moment)
    else:
        disturbance = DisturbanceSpec(kind, force, moment, wd)
    titles = {1: "nominal", 2: "constant disturbance", 3: "periodic disturbance"}
    suffix = "" if variant == "paper" else f"-{variant}"
    return Scenario(
        name=f"paper-{controller}-condition{condition}{suffix}",
        description=f"Masuda & Uchiyama (2025), {controller.upper()}, Condition {condition} "
        f"({titles[condition]}){'' if variant == 'paper' else ', ' + variant}",
        condition=condition,
        command=CommandSpec(kind="as-printed" if printed_cmd else "paper"),
        disturbance=disturbance,
        controller=ControllerSpec(kind=controller),
    )
