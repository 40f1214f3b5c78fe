"""The Crazyflie's variant of the sample's parts (:mod:`rpfc.sim.sample`), compiled.

A flight whose ``RunInputs.plant`` is :data:`~rpfc.sim.packing.PLANT_XFRAME` (a scenario
with a ``[vehicle] preset``) flies the parts of :mod:`rpfc.sim.sample` compiled with
these compile-time constants in place of the paper's:

- ``_mixer``: the "x" frame's (:func:`~rpfc.quadrotor.cf_plant.xframe_mixer_into`: rotor
  speeds from the thrust polynomial, clipped to the preset's speed range) on the vehicle
  the controller knows, run per flight (``_MIX_LANES`` False: the paper's mixer runs
  across the flights);
- ``step_lanes``: the integrator stages with the Crazyflie's derivative
  (:func:`~rpfc.quadrotor.cf_plant.crazyflie_lanes`, which calls
  :func:`~rpfc.quadrotor.cf_plant.crazyflie_derivative_into`: one definition);
- ``lane_rows_into``, ``LANE_SIZE``: the lanes hold the plant's
  :func:`~rpfc.quadrotor.cf_plant.crazyflie_parameters`.

``RunInputs.xf`` holds, per run, the plant's parameter vector then the controller's
(each :data:`~rpfc.quadrotor.cf_plant.PARAMETER_SIZE` long). IEEE maths only. The
Python engine runs the same parts with the same constants un-jitted
(:func:`plain_parts`, :data:`XFRAME_PLAIN_LANES`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable, jitted, njit, with_globals
from rpfc.quadrotor.cf_plant import PARAMETER_SIZE, crazyflie_lanes, xframe_mixer_into
from rpfc.sim import sample
from rpfc.sim.packing import RunInputs
from rpfc.sim.sample import _controls_py, _plant_py

__all__ = ["XFRAME_LANES", "XFRAME_PARTS", "XFRAME_PLAIN", "XFRAME_PLAIN_LANES", "plain_parts"]

FloatArray = NDArray[np.float64]

jitable(xframe_mixer_into)


@jitable
def _xframe_lane_rows_into(ins: RunInputs, r: int, p: FloatArray, f: int) -> None:
    """:func:`lane_rows_into` of the Crazyflie's variant: run ``r``'s plant parameters
    (:func:`~rpfc.quadrotor.cf_plant.crazyflie_parameters`, the first half of its row of
    ``RunInputs.xf``)."""
    for i in range(PARAMETER_SIZE):
        p[i, f] = ins.xf[r, i]


@jitable
def _xframe_mixer(Fz: float, ur: FloatArray, ins: RunInputs, r: int, oc: FloatArray) -> bool:
    """:func:`_mixer` of the Crazyflie's variant: the "x" frame's, on the vehicle the
    controller knows (the second half of run ``r``'s row of ``RunInputs.xf``)."""
    return xframe_mixer_into(Fz, ur, ins.xf[r, PARAMETER_SIZE:], oc)


#: The constants of the Crazyflie's variant of the parts (module docstring) as plain
#: Python, by name: compiled in :data:`XFRAME_PARTS`, run as they are by the Python engine.
XFRAME_PLAIN: dict[str, Callable[..., Any]] = {
    "_mixer": _xframe_mixer,
    "step_lanes": crazyflie_lanes,
}
#: The lanes' parameters of the Crazyflie's variant as plain Python (the block's work).
XFRAME_PLAIN_LANES: dict[str, Any] = {
    "LANE_SIZE": PARAMETER_SIZE,
    "lane_rows_into": _xframe_lane_rows_into,
}


def _xframe_constants(limits: bool) -> dict[str, Any]:
    """The constants of the Crazyflie's variant of the controls (``limits``) or plant."""
    c: dict[str, Any] = {name: jitted(fn) for name, fn in XFRAME_PLAIN.items()}
    c["_MIX_LANES"] = False  # its mixer per flight
    if not limits:
        c["_LIMITS"] = False
    return c


#: The parts with the Crazyflie's plant (module docstring), by name: IEEE maths only.
XFRAME_PARTS = {
    "plant": njit(
        _plant_py,
        variant="xframe",
        constants=_xframe_constants(True),
        refcounts=False,
        noalias=True,
    ),
    "controls": njit(
        _controls_py, variant="xframe", constants=_xframe_constants(True), refcounts=False
    ),
    "controls_free": njit(
        _controls_py, variant="free_xframe", constants=_xframe_constants(False), refcounts=False
    ),
}
#: The lanes' parameters of the Crazyflie's variant (constants of the block's work).
XFRAME_LANES = {**XFRAME_PLAIN_LANES, "lane_rows_into": jitted(_xframe_lane_rows_into)}


def plain_parts() -> dict[str, Callable[..., Any]]:
    """The Crazyflie's parts as plain Python (:func:`rpfc.sim.sample.plain_parts` with the
    constants of :data:`XFRAME_PLAIN`), under the names the block schedule calls them."""
    return {name: with_globals(fn, XFRAME_PLAIN) for name, fn in sample.plain_parts().items()}
