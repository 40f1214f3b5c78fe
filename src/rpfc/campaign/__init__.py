"""Robustness campaigns: many disturbed, perturbed flights, batched and resumable."""

from rpfc.campaign.batch import METRIC_NAMES, fly_batch
from rpfc.campaign.runner import CampaignResult, compute_chunk, run_campaign, summarize
from rpfc.campaign.spec import CampaignSpec, RunSpec, apply_parameters, load_campaign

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
