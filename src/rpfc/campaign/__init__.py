"""Robustness campaigns: many disturbed, perturbed flights, batched and resumable.

The names are imported on first use (PEP 562), so that the command line's options
(:mod:`rpfc.campaign.executors`) load no engine.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rpfc.campaign.batch import METRIC_NAMES, fly_batch
    from rpfc.campaign.runner import CampaignResult, compute_chunk, run_campaign, summarize
    from rpfc.campaign.spec import CampaignSpec, RunSpec, apply_parameters, load_campaign

#: Where each name lives (the ``if TYPE_CHECKING`` block says the same for the type
#: checkers; tests/unit/test_imports.py checks that they agree).
_LAZY: dict[str, str] = {
    **dict.fromkeys(("METRIC_NAMES", "fly_batch"), "rpfc.campaign.batch"),
    **dict.fromkeys(
        ("CampaignResult", "compute_chunk", "run_campaign", "summarize"), "rpfc.campaign.runner"
    ),
    **dict.fromkeys(
        ("CampaignSpec", "RunSpec", "apply_parameters", "load_campaign"), "rpfc.campaign.spec"
    ),
}

__all__ = [
    "METRIC_NAMES",
    "CampaignResult",
    "CampaignSpec",
    "RunSpec",
    "apply_parameters",
    "compute_chunk",
    "fly_batch",
    "load_campaign",
    "run_campaign",
    "summarize",
]


def __getattr__(name: str) -> object:
    """A public name, imported from its module on first use (then cached here)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'rpfc.campaign' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
