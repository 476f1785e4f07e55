"""Shared fixtures: the paper's model (built once per session) and seeded random states."""

from __future__ import annotations

import pytest
from stewart_helpers import REPO_ROOT, SHARED  # noqa: F401  (re-exported for old imports)

from stewart_pin.model import StewartModel
from stewart_pin.params import PayloadParams, PlatformParams


@pytest.fixture(scope="session")
def paper_params() -> PlatformParams:
    return PlatformParams.paper()


@pytest.fixture(scope="session")
def paper_model(paper_params) -> StewartModel:
    return StewartModel(paper_params)


@pytest.fixture(scope="session")
def plant_model(paper_params) -> StewartModel:
    """The platform carrying the paper's 21 t payload."""
    return StewartModel(paper_params.with_payload(PayloadParams.paper_plant()))
