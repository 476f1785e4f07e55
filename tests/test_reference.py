"""The reference (Eq. 14): the platform fixed in the world, seen from the moving ship."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_pin.errors import StrokeLimitError
from stewart_pin.kinematics import inverse_kinematics, leg_jacobian, leg_jacobian_derivative
from stewart_pin.reference import ReferenceGenerator
from stewart_pin.ship import motion_from_spec

MOTIONS = [
    {"type": "scenario", "name": "roll-sine"},
    {"type": "scenario", "name": "heave-sine"},
    {
        "type": "sine",
        "components": [
            {"dof": "roll", "amplitude": "5 deg", "frequency": "0.12 Hz"},
            {"dof": "pitch", "amplitude": "3 deg", "frequency": "0.2 Hz", "phase": 0.4},
            {"dof": "yaw", "amplitude": "2 deg", "frequency": "0.07 Hz"},
            {"dof": "x", "amplitude": 0.1, "frequency": "0.15 Hz"},
            {"dof": "z", "amplitude": 0.15, "frequency": "0.3 Hz"},
        ],
        "centre": [0.5, -0.3, 1.5],
    },
]


@pytest.mark.parametrize("spec", MOTIONS)
def test_reference_holds_the_platform_still_and_its_rates_are_derivatives(paper_params, spec):
    motion = motion_from_spec(spec)
    generator = ReferenceGenerator(paper_params)
    h = 1e-4
    for t in (0.7, 2.3, 4.1):
        ref = generator(motion.state(t))
        # the desired pose, carried by the ship, is the world-fixed pose
        pose_world = motion.state(t).pose_ship_in_world * ref.platform.pose_platform_in_ship
        np.testing.assert_allclose(
            pose_world.homogeneous, generator.pose_platform_in_world.homogeneous, atol=1e-12
        )
        # leg lengths are the IK of that pose, rates and accelerations its time derivatives
        lengths = inverse_kinematics(paper_params.geometry, ref.platform.pose_platform_in_ship)
        np.testing.assert_allclose(ref.leg_lengths, lengths.lengths, atol=1e-14)
        before, after = generator(motion.state(t - h)), generator(motion.state(t + h))
        rate_fd = (after.leg_lengths - before.leg_lengths) / (2 * h)
        acc_fd = (after.leg_lengths - 2 * ref.leg_lengths + before.leg_lengths) / h**2
        # central differences: O(h^2 l''') ~ 1e-9 for rates; rounding 1e-16 / h^2 ~ 1e-8 for acc
        np.testing.assert_allclose(ref.leg_rates, rate_fd, atol=1e-8)
        np.testing.assert_allclose(ref.leg_accelerations, acc_fd, atol=2e-6)
        assert np.abs(ref.leg_rates).max() > 1e-3  # the legs really move


def test_compiled_reference_equals_the_plain_formulas(paper_params):
    motion = motion_from_spec(MOTIONS[2])
    generator = ReferenceGenerator(paper_params)
    for t in (0.3, 1.9):
        ship = motion.state(t)
        ref = generator(ship)
        plain = generator.platform_state(ship)
        np.testing.assert_allclose(ref.platform.twist.vector, plain.twist.vector, atol=1e-14)
        np.testing.assert_allclose(
            ref.platform.acceleration.vector, plain.acceleration.vector, atol=1e-14
        )
        pose = plain.pose_platform_in_ship
        legs = inverse_kinematics(paper_params.geometry, pose)
        xi = plain.twist.vector
        np.testing.assert_allclose(ref.leg_rates, leg_jacobian(paper_params.geometry, pose) @ xi)
        expected = (
            legs.jacobian() @ plain.acceleration.vector + leg_jacobian_derivative(legs, xi) @ xi
        )
        np.testing.assert_allclose(ref.leg_accelerations, expected, atol=1e-13)


def test_reference_out_of_stroke_raises(paper_params):
    motion = motion_from_spec({"type": "sine", "dof": "z", "amplitude": 0.5, "frequency": 0.1})
    generator = ReferenceGenerator(paper_params)
    with pytest.raises(StrokeLimitError):
        generator(motion.state(2.5))  # z = 0.5 m: legs beyond 1.95 m or below 1.35 m


def test_reference_block_equals_one_call_per_state(paper_params):
    motion = motion_from_spec(MOTIONS[2])
    generator = ReferenceGenerator(paper_params)
    times = np.linspace(0.0, 3.0, 17)
    ship = motion.sample(times)
    block = generator.block(ship.rotation, ship.position, ship.twist, ship.acceleration)
    assert len(block) == times.size
    for k, t in enumerate(times):
        one, ahead = generator(motion.state(t)), block.at(k)
        # the same compiled formulas on the same inputs: equal to rounding of the sampling
        np.testing.assert_allclose(ahead.leg_lengths, one.leg_lengths, rtol=0, atol=1e-14)
        np.testing.assert_allclose(ahead.leg_rates, one.leg_rates, rtol=0, atol=1e-13)
        np.testing.assert_allclose(
            ahead.leg_accelerations, one.leg_accelerations, rtol=0, atol=1e-12
        )
        assert ahead.platform.pose_platform_in_ship.isApprox(
            one.platform.pose_platform_in_ship, 1e-14
        )
        # (held as the block's arrays: its Pinocchio values and its arrays the same)
        assert ahead.platform.twist.isApprox(one.platform.twist, 1e-12)
        assert ahead.platform.acceleration.isApprox(one.platform.acceleration, 1e-12)
        for mine, theirs in zip(ahead.platform.arrays(), one.platform.arrays(), strict=True):
            np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-12)


def test_reference_block_checks_the_stroke(paper_params):
    motion = motion_from_spec({"type": "sine", "dof": "z", "amplitude": 0.5, "frequency": 0.1})
    ship = motion.sample(np.array([0.0, 2.5]))
    with pytest.raises(StrokeLimitError):
        ReferenceGenerator(paper_params).block(
            ship.rotation, ship.position, ship.twist, ship.acceleration
        )
