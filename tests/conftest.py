"""Shared fixtures: the six paper flights are flown once per test session."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

if os.environ.get("CI") == "true":
    # CI explores the same examples on every run (a red CI then means a change broke
    # something, not that a new random example was drawn); a developer's run draws new
    # examples and keeps the failing ones in .hypothesis/ (hypothesis's default).
    from hypothesis import settings

    settings.register_profile("ci", derandomize=True, print_blob=True)
    settings.load_profile("ci")


@pytest.fixture(scope="session")
def paper_flights():
    """{(controller, condition): FlightResult} for the six paper scenarios."""
    from rpfc.report.reproduce import run_paper_flights

    return run_paper_flights()


@pytest.fixture(scope="session")
def compiled_kernels():
    """The compiled flight and campaign kernels, compiled (or loaded from numba's cache)
    once per test run: a test that flies compiled asks for this fixture, so the first
    compilation is paid here, once, and not inside a test's own time. False without numba."""
    from rpfc import _jit

    if not _jit.available():
        return False
    import rpfc
    from rpfc.campaign.batch import fly_batch
    from rpfc.sim.scenario import SimulationSettings

    s = rpfc.paper_scenario("pfc", 1).replace(simulation=SimulationSettings(duration=0.05))
    rpfc.simulate(s, engine="compiled")
    fly_batch([s], threads=1)
    fly_batch([s], threads=1, kernel="per-flight")
    return True


INTEGRATION = Path(__file__).parent / "integration"


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """The quick run (``-m "not integration"``) does not import the modules of
    tests/integration/: every one of them is marked integration as a whole (checked by
    tests/unit/test_test_suite.py), so none of their tests would run, and importing them
    (compilers, firmware helpers, module-level designs) costs seconds of collection."""
    if (config.option.markexpr or "").strip() != "not integration":
        return None
    if collection_path == INTEGRATION or INTEGRATION in collection_path.parents:
        return True
    return None
