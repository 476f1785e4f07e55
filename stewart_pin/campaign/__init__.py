"""Campaigns: many runs over a grid of run-spec values, or a search for a limiting value, on
Dask distributed; operability envelopes, summary tables and plots (``stewart-pin campaign``).

This is the only part of the library that imports Dask (when a campaign runs); the simulation
knows nothing of it. See :mod:`.spec` for the campaign file, :mod:`.engine` for how it runs,
:mod:`.report` for what it writes.
"""

from .criteria import Criteria, flatten_metrics
from .search import Bisection, expected_runs
from .seeds import case_seed
from .spec import CampaignSpec, Case

__all__ = [
    "CampaignSpec",
    "Case",
    "Criteria",
    "Bisection",
    "expected_runs",
    "case_seed",
    "flatten_metrics",
    "run_campaign",
]


def run_campaign(*args, **kwargs):
    """See :func:`stewart_pin.campaign.engine.run_campaign` (imported on use: Dask loads then)."""
    from .engine import run_campaign as run

    return run(*args, **kwargs)
