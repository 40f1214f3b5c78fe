"""Robustness campaigns: many disturbed, perturbed flights, batched and resumable.

The names are imported on first use (PEP 562), so that the command line's options
(:mod:`rpfc.campaign.executors`) load no engine.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rpfc._lazy import lazy_names

if TYPE_CHECKING:
    from rpfc.campaign.batch import METRIC_NAMES, fly_batch
    from rpfc.campaign.chunk import compute_chunk
    from rpfc.campaign.runner import CampaignResult, run_campaign, summarize
    from rpfc.campaign.spec import CampaignSpec, RunSpec, apply_parameters, load_campaign

#: Where each name lives (the ``if TYPE_CHECKING`` block says the same for the type
#: checkers; tests/unit/test_imports.py checks that they agree).
_LAZY: dict[str, str] = {
    **dict.fromkeys(("METRIC_NAMES", "fly_batch"), "rpfc.campaign.batch"),
    "compute_chunk": "rpfc.campaign.chunk",
    **dict.fromkeys(("CampaignResult", "run_campaign", "summarize"), "rpfc.campaign.runner"),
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


__getattr__, __dir__ = lazy_names(__name__, _LAZY, __all__)
