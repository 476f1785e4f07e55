"""The friction's equivalent slope and the operating point's checks."""

from __future__ import annotations

import math

import pytest

from stewart_pin.analysis import OperatingPoint
from stewart_pin.analysis.operating_point import friction_params
from stewart_pin.errors import OperatingPointError
from stewart_pin.hydraulics.params import HydraulicParams


def test_the_gaussian_equivalent_slope_tends_to_the_coulomb_limit_for_fast_pistons():
    p = HydraulicParams()
    sigma = 100 * p.friction_velocity
    extra = friction_params(p, sigma).viscous_friction - p.viscous_friction
    # E[F_c tanh'(v/v_s)] -> sqrt(2/pi) F_c / sigma for sigma >> v_s (tanh -> sign)
    assert extra == pytest.approx(math.sqrt(2 / math.pi) * p.coulomb_friction / sigma, rel=0.01)


def test_slow_pistons_see_the_slope_at_rest_and_sliding_drops_the_coulomb_part():
    p = HydraulicParams()
    slow = friction_params(p, 1e-3 * p.friction_velocity)
    rest = p.viscous_friction + p.coulomb_friction / p.friction_velocity
    assert slow.viscous_friction == pytest.approx(rest, rel=1e-5)
    sliding = friction_params(p, "sliding")
    assert sliding.viscous_friction == p.viscous_friction and sliding.coulomb_friction == 0.0


@pytest.mark.parametrize("friction", ["fast", -1.0, float("nan")])
def test_a_bad_friction_mode_is_refused(friction):
    with pytest.raises(OperatingPointError, match="friction"):
        OperatingPoint(friction=friction)
