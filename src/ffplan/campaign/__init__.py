"""Campaigns: many plans (planners × seeds × grid values), local processes or a Dask cluster."""

from ffplan.campaign.report import write_reports
from ffplan.campaign.runner import CampaignResult, run_campaign
from ffplan.campaign.spec import CampaignSpec, RunSpec, load_campaign

__all__ = [
    "CampaignResult",
    "CampaignSpec",
    "RunSpec",
    "load_campaign",
    "run_campaign",
    "write_reports",
]
