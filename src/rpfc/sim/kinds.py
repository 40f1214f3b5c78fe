"""The names a scenario chooses from: one home for each list of kinds.

Every validator, parser, schema, engine and error message takes its list from here.
"""

from __future__ import annotations

__all__ = [
    "COMMAND_KINDS",
    "COMPILED_CONTROLLER_KINDS",
    "CONTROLLER_KINDS",
    "DISTURBANCE_KINDS",
    "ENGINE_NAMES",
    "FRAMES",
    "TURBULENCE_KINDS",
]

#: ``[simulation] engine``: "auto" = compiled wherever supported, else Python.
ENGINE_NAMES: tuple[str, ...] = ("auto", "compiled", "python")
#: ``[controller] kind`` and ``[controller.<loop>] kind``.
CONTROLLER_KINDS: tuple[str, ...] = ("pfc", "rpfc", "mpc", "pid", "ismc", "ismc-bl")
#: The controller kinds the compiled engine flies (the others fly on the Python engine).
COMPILED_CONTROLLER_KINDS: tuple[str, ...] = ("pfc", "rpfc")
#: ``[command] kind``.
COMMAND_KINDS: tuple[str, ...] = ("paper", "as-printed", "hover", "step")
#: ``[disturbance] kind``.
DISTURBANCE_KINDS: tuple[str, ...] = ("none", "constant", "periodic")
#: ``[disturbance] frame`` (the frame of the force; the moment is always body frame).
FRAMES: tuple[str, ...] = ("body", "inertial")
#: ``[wind] turbulence``.
TURBULENCE_KINDS: tuple[str, ...] = ("none", "light", "moderate", "severe", "custom")
