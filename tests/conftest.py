"""Shared fixtures: the six paper flights are flown once per test session."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def paper_flights():
    """{(controller, condition): FlightResult} for the six paper scenarios."""
    from rpfc.report.reproduce import run_paper_flights

    return run_paper_flights()
