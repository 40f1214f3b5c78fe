"""The compiled kernels, compiled (or loaded from numba's cache) once per test run.

Registered as a plugin by tests/conftest.py, so that its fixtures reach the doctests of
src/rpfc too (a conftest's fixtures reach only the tests below its folder). A test or
doctest that may fly compiled gets :func:`compiled_kernels` first: a cold numba cache is
then paid once, in that fixture's setup, and never inside a test's own time.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

#: Calls that fly (the default engine is "auto": compiled wherever it can be).
FLIES = re.compile(
    r"\b(simulate|fly|fly_batch|fly_compiled|compute_chunk|run_campaign|run_paper_flights"
    r"|reproduce|tune|main)\("
)
_FLIES_IN: dict[str, bool] = {}


def _may_fly(path: str | None) -> bool:
    """Does the module at ``path`` call anything that flies? (Read once per file.)"""
    if path is None:
        return False
    if path not in _FLIES_IN:
        try:
            _FLIES_IN[path] = FLIES.search(Path(path).read_text(encoding="utf-8")) is not None
        except (OSError, UnicodeDecodeError):
            _FLIES_IN[path] = False
    return _FLIES_IN[path]


@pytest.fixture(scope="session")
def compiled_kernels():
    """Every variant of the flight kernels (:data:`rpfc.sim.lockstep._KERNELS`: with and
    without the limits' code, a single flight and a batch, IEEE and vector maths) and the
    Crazyflie loop's plant step, compiled or loaded once per test run. False without
    numba."""
    from rpfc import _jit

    if not _jit.available():
        return False
    import rpfc
    from rpfc.campaign.batch import fly_batch

    short = {"simulation": {"duration": 0.05}, "command": {"kind": "step"}}
    free = rpfc.load_scenario({**short, "controller": {"kind": "pfc"}})
    limited = rpfc.load_scenario(
        {**short, "controller": {"kind": "rpfc"}, "limits": {"max_tilt": 30.0}}
    )
    for s in (free, limited):
        rpfc.simulate(s, engine="compiled")
        fly_batch([s], threads=1)
        fly_batch([s], threads=1, maths="vector")
    _crazyflie_flight()
    return True


class _HoverSpeed:
    """A controller that commands the vehicle's hover speed on every rotor."""

    name = "hover-speed"

    def __init__(self, speed: float) -> None:
        self.speed = speed

    def reset(self) -> None:
        pass

    def step(self, x, position_command, **kw):
        from rpfc.crazyflie.adapters import FirmwareOutput

        s = (self.speed,) * 4
        return FirmwareOutput("force_torque", 1.0, (0.0, 0.0, 0.0), (0,) * 4, (1,) * 4,
                              False, (0.0,) * 4, s, True)  # fmt: skip


def _crazyflie_flight() -> None:
    """The Crazyflie flight loop's compiled RK4 step (:mod:`rpfc.crazyflie.flight`)."""
    from rpfc.crazyflie.flight import fly
    from rpfc.crazyflie.vehicles import vehicle

    v = vehicle("cf21B_500")
    fly(_HoverSpeed(v.hover_speed), v, "hover")


@pytest.fixture(autouse=True)
def _kernels_before_flights(request: pytest.FixtureRequest) -> None:
    """Give :func:`compiled_kernels` to every test whose module may fly."""
    module = getattr(request.node, "module", None) or getattr(request.node, "dtest", None)
    path = getattr(module, "__file__", None) or getattr(module, "filename", None)
    if _may_fly(path):
        request.getfixturevalue("compiled_kernels")
