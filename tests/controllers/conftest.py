"""Fixtures of the controller tests: a reference on a rolling ship and a measurement near it."""

from __future__ import annotations

import numpy as np
import pytest
from controller_harness import roll_ship

from stewart_pin.hydraulics.design_model import DesignModel
from stewart_pin.reference import ReferenceGenerator


@pytest.fixture(scope="session")
def design() -> DesignModel:
    return DesignModel()


@pytest.fixture(scope="session")
def rolling_case(paper_params):
    """(ship, reference) on a ship rolling 8 deg at 0.1 Hz, at t = 1.3 s (moving, accelerating)."""
    ship = roll_ship(1.3, np.deg2rad(8.0), 0.1)
    return ship, ReferenceGenerator(paper_params)(ship)
