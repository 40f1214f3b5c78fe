"""Shared fixtures: the six paper flights are flown once per test session."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# One BLAS thread per test process: pytest-xdist already runs one worker per core, and
# OpenBLAS's own threads (it reads this when numpy loads, in each worker: the workers
# start after this file is read) would oversubscribe the cores and spin. Measured on
# 2 cores: the quick suite 37 s with the default, 26 s with one thread.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# Modules of the hostile catalogue hold no doctests: collected by --doctest-modules they
# would be imported a second time under another name and register every case twice.
collect_ignore = [
    "hostile_catalogue.py",
    "hostile_cases.py",
    "hostile_cases_hangs.py",
    "hostile_cases_inputs.py",
]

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


def pytest_configure(config: pytest.Config) -> None:
    """The compiled kernels' fixtures (tests/kernels_plugin.py) as a plugin: they reach
    the doctests of src/rpfc too, which this file's fixtures do not."""
    import kernels_plugin

    if not config.pluginmanager.is_registered(kernels_plugin):
        config.pluginmanager.register(kernels_plugin, "rpfc-compiled-kernels")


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


#: The quick run's share of each property's examples: 1 / QUICK_SHARE of them, at least
#: QUICK_FLOOR and at most QUICK_CAP (never more than the test asks for).
QUICK_SHARE, QUICK_FLOOR, QUICK_CAP = 4, 10, 25


def _light_examples(config: pytest.Config) -> bool:
    """A developer's quick run (``-m "not integration"``, not CI, RPFC_ALL_EXAMPLES unset)
    draws fewer hypothesis examples; CI and every other run draw them all."""
    return (
        (config.option.markexpr or "").strip() == "not integration"
        and os.environ.get("CI") != "true"
        and not os.environ.get("RPFC_ALL_EXAMPLES")
    )


def pytest_report_header(config: pytest.Config) -> str | None:
    if _light_examples(config):
        return (
            f"hypothesis: quick run, 1/{QUICK_SHARE} of each property's examples "
            f"({QUICK_FLOOR} to {QUICK_CAP}; RPFC_ALL_EXAMPLES=1 or CI=true: all of them)"
        )
    return None


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """In a developer's quick run, each hypothesis test draws 1/QUICK_SHARE of its
    examples (QUICK_FLOOR to QUICK_CAP, never more than it asks for); CI's counts are
    untouched."""
    if not _light_examples(config):
        return
    from hypothesis import settings

    done: set[int] = set()
    for item in items:
        test = getattr(item, "obj", None)
        own = getattr(test, "_hypothesis_internal_use_settings", None)
        if own is None or not hasattr(test, "hypothesis") or id(test) in done:
            continue
        done.add(id(test))
        share = min(QUICK_CAP, max(QUICK_FLOOR, own.max_examples // QUICK_SHARE))
        fewer = min(own.max_examples, share)
        test._hypothesis_internal_use_settings = settings(own, max_examples=fewer)  # type: ignore[union-attr]
