"""The offline designs of a scenario's loops, cached for the compiled engines.

A design depends only on the loop's frozen settings, the controller kind, the loop, the
vehicle the controller knows and the control period (its linear model,
:mod:`rpfc.quadrotor.models`), and on the weight and the cascade-limit flag that
:meth:`~rpfc.sim.specs.LoopSettings.design` takes. Designs are immutable, so one cached
design serves every flight with the same key: :func:`rpfc.simulate` and the campaign
batches (:mod:`rpfc.campaign.batch`) both call :func:`loop_packs` instead of redoing the
pole placement and the LMI-free RPFC algebra (about 2.5 ms per flight) each time.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any

from rpfc.control.kernel import GainPack, LimitPack, gain_pack, limit_pack
from rpfc.control.law import LoopDesign
from rpfc.quadrotor.models import rotational_model, translational_model
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.sim.layout import LOOP_NAMES
from rpfc.sim.loops import LoopSettings, UserLoop
from rpfc.sim.xframe import clear_designs, xframe_packs

if TYPE_CHECKING:
    from rpfc.sim.specs import Scenario

__all__ = [
    "adopt_packs",
    "clear_design_cache",
    "designed_packs",
    "flight_packs",
    "loop_design",
    "loop_packs",
    "pack_keys",
]

#: Designs kept (least recently used dropped first): a campaign grid rarely has more.
CACHE_SIZE = 256


@functools.lru_cache(maxsize=CACHE_SIZE)
def loop_design(
    settings: LoopSettings | UserLoop,
    kind: str,
    loop: str,
    vehicle: QuadrotorParams,
    dt: float,
    weight: float | None = None,
    limited: bool = False,
) -> LoopDesign:
    """The design of one loop (``loop`` in :data:`~rpfc.sim.layout.LOOP_NAMES`) on the
    linear model of ``vehicle`` at the period ``dt`` (s), cached.

    ``weight`` (N) and ``limited`` are passed to
    :meth:`~rpfc.sim.specs.LoopSettings.design`; errors are not cached (they are
    raised again on the next call).

    Examples
    --------
    >>> import rpfc
    >>> s = rpfc.paper_scenario("rpfc", 2)
    >>> args = (s.controller.rotational, "rpfc", "rotational", s.vehicle, 0.01)
    >>> loop_design(*args) is loop_design(*args)
    True
    """
    make = translational_model if loop == "translational" else rotational_model
    return settings.design(make(vehicle, dt), kind, loop, weight, limited)


@functools.lru_cache(maxsize=CACHE_SIZE)
def loop_packs(
    settings: LoopSettings | UserLoop,
    kind: str,
    loop: str,
    vehicle: QuadrotorParams,
    dt: float,
    weight: float | None = None,
    limited: bool = False,
) -> tuple[GainPack, LimitPack]:
    """The gain-form matrices and the input limits of :func:`loop_design`'s design, as
    the compiled kernels take them (cached; the kernels only read them)."""
    design = loop_design(settings, kind, loop, vehicle, dt, weight, limited)
    return gain_pack(design), limit_pack(design)


#: The key of one loop's packs: :func:`loop_packs`'s arguments, or for a Crazyflie
#: preset ``(XFRAME, preset, kind, loop, dt)`` (:func:`~rpfc.sim.xframe.xframe_packs`).
PackKey = tuple[Any, ...]
#: The packs of many loops by key (:func:`designed_packs`, :func:`adopt_packs`).
DesignedPacks = dict[PackKey, tuple[GainPack, LimitPack]]
XFRAME = "crazyflie"

#: Packs handed over by another process (:func:`adopt_packs`), looked up first.
_ADOPTED: DesignedPacks = {}


def pack_keys(scenario: Scenario) -> tuple[PackKey, PackKey]:
    """The :func:`loop_packs` arguments of both loops of a validated scenario
    (translational, rotational): the designs of
    :meth:`~rpfc.sim.specs.Scenario.flight_controller`, which depend on the vehicle the
    controller knows, not on the plant's mismatch."""
    dt = scenario.simulation.dt
    kind = scenario.controller.kind
    vehicle = scenario.vehicle
    if vehicle.preset is not None:  # the library's design for the preset (rpfc.sim.xframe)
        name = vehicle.preset
        return (XFRAME, name, kind, LOOP_NAMES[0], dt), (XFRAME, name, kind, LOOP_NAMES[1], dt)
    on = scenario.cascade_limits() is not None
    weight = vehicle.mass * vehicle.gravity
    c = scenario.controller
    return (
        (getattr(c, LOOP_NAMES[0]), kind, LOOP_NAMES[0], vehicle, dt, weight, on),
        (getattr(c, LOOP_NAMES[1]), kind, LOOP_NAMES[1], vehicle, dt, None, on),
    )


def _packs(key: PackKey) -> tuple[GainPack, LimitPack]:
    adopted = _ADOPTED.get(key)
    if adopted is not None:
        return adopted
    if key[0] == XFRAME:
        return xframe_packs(*key[1:])
    return loop_packs(*key)


def flight_packs(scenario: Scenario) -> tuple[GainPack, GainPack, LimitPack, LimitPack]:
    """The packs of both loops of a validated scenario: translational and rotational
    gains, then their limits. The designs are those of
    :meth:`~rpfc.sim.specs.Scenario.flight_controller` (the same calls, cached)."""
    kt, kr = pack_keys(scenario)
    gt, mt = _packs(kt)
    gr, mr = _packs(kr)
    return gt, gr, mt, mr


def designed_packs(scenarios: list[Scenario]) -> DesignedPacks:
    """The packs of every loop of ``scenarios`` (designed here, cached), by key: what a
    campaign hands to its worker processes (:func:`adopt_packs`), so that a worker flies
    without designing (and without loading the design's libraries). A scenario whose
    loops cannot be designed is left out (its run reports the error where it flies)."""
    out: DesignedPacks = {}
    for sc in scenarios:
        try:
            for key in pack_keys(sc):
                if key not in out:
                    out[key] = _packs(key)
        except Exception:  # reported by the run itself
            continue
    return out


def adopt_packs(packs: DesignedPacks) -> None:
    """Use ``packs`` (from :func:`designed_packs` in another process, the same designs
    bit for bit) instead of designing those loops again in this process."""
    if len(_ADOPTED) + len(packs) > CACHE_SIZE:
        _ADOPTED.clear()
    _ADOPTED.update(packs)


def clear_design_cache() -> None:
    """Forget every cached design (e.g. to time the design step)."""
    loop_packs.cache_clear()
    loop_design.cache_clear()
    clear_designs()
    _ADOPTED.clear()
