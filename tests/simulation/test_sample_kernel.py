"""The compiled output-sample figures against the same figures from Pinocchio's SE3 algebra."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.kinematics import legs_and_jacobians
from stewart_pin.params import PlatformParams
from stewart_pin.simulation._step import (
    SAMPLE_CURRENTS,
    SAMPLE_LEGS_DESIRED,
    SAMPLE_POSE_IN_SHIP,
    SAMPLE_PRESSURES,
    SAMPLE_RESIDUAL,
    SAMPLE_SHIP_AT_PLATFORM,
    measurement_arrays,
    sample_row,
)
from stewart_pin.small_linalg import rpy_into


def _rotation(rng, scale):
    return pin.rpy.rpyToMatrix(*rng.uniform(-scale, scale, 3))


def _pose_error(pose_desired: pin.SE3, pose: pin.SE3) -> np.ndarray:
    return np.concatenate(
        [
            pose.translation - pose_desired.translation,
            pin.rpy.matrixToRpy(pose_desired.rotation.T @ pose.rotation),
        ]
    )


def test_rpy_matches_pinocchio_away_from_gimbal_lock():
    rng = np.random.default_rng(3)
    out = np.empty(3)
    for _ in range(500):
        rpy = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi])
        rotation = pin.rpy.rpyToMatrix(*rpy)
        rpy_into(rotation, out, 0)
        # 1e-12 rad: rounding of two atan2 formulas of the same angles (seen 4e-16)
        np.testing.assert_allclose(out, pin.rpy.matrixToRpy(rotation), atol=1e-12)
        np.testing.assert_allclose(out, rpy, atol=1e-12)


def test_sample_row_matches_se3_algebra():
    params = PlatformParams.paper()
    geometry = params.geometry
    base, top = geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform
    neutral = pin.SE3(np.eye(3), np.array([0.0, 0.0, -geometry.neutral_height]))
    world_target = pin.SE3(_rotation(np.random.default_rng(1), 0.05), np.array([0.1, 0.0, -2.0]))
    rng = np.random.default_rng(7)
    for _ in range(50):
        ship = pin.SE3(_rotation(rng, 0.3), rng.uniform(-0.5, 0.5, 3))
        pose = pin.SE3(_rotation(rng, 0.1), neutral.translation + rng.uniform(-0.1, 0.1, 3))
        hyd = rng.uniform(0.0, 2e7, 24)
        u = rng.uniform(-20.0, 20.0, 6)
        row = sample_row(
            base, top, ship.rotation, ship.translation, pose.rotation, pose.translation,
            world_target.rotation, world_target.translation, neutral.rotation,
            neutral.translation, hyd, u, 10.0,
        )  # fmt: skip
        # tolerances: 1e-12 m / rad, rounding of 3x3 products and atan2 (seen ~1e-16)
        np.testing.assert_allclose(
            row[SAMPLE_RESIDUAL : SAMPLE_RESIDUAL + 6],
            _pose_error(world_target, ship * pose),
            atol=1e-12,
        )
        np.testing.assert_allclose(
            row[SAMPLE_SHIP_AT_PLATFORM : SAMPLE_SHIP_AT_PLATFORM + 6],
            _pose_error(world_target, ship * neutral),
            atol=1e-12,
        )
        np.testing.assert_allclose(
            row[SAMPLE_POSE_IN_SHIP : SAMPLE_POSE_IN_SHIP + 6],
            np.concatenate([pose.translation, pin.rpy.matrixToRpy(pose.rotation)]),
            atol=1e-12,
        )
        legs, _, _ = legs_and_jacobians(geometry, ship.actInv(world_target), np.zeros(6))
        np.testing.assert_allclose(
            row[SAMPLE_LEGS_DESIRED : SAMPLE_LEGS_DESIRED + 6], legs.lengths, atol=1e-12
        )
        np.testing.assert_array_equal(row[SAMPLE_PRESSURES : SAMPLE_PRESSURES + 12], hyd[:12])
        np.testing.assert_array_equal(
            row[SAMPLE_CURRENTS : SAMPLE_CURRENTS + 6], np.clip(u, -10.0, 10.0)
        )


@pytest.mark.parametrize("seed", [0, 1])
def test_measurement_arrays_read_the_state_layout(seed):
    geometry = PlatformParams.paper().geometry
    rng = np.random.default_rng(seed)
    pose = pin.SE3(_rotation(rng, 0.1), np.array([0.0, 0.0, -geometry.neutral_height]))
    hyd = rng.normal(size=24)
    lengths, pressures, currents = measurement_arrays(
        geometry.base_hinges_in_ship,
        geometry.platform_hinges_in_platform,
        pose.rotation,
        pose.translation,
        hyd,
    )
    legs, _, _ = legs_and_jacobians(geometry, pose, np.zeros(6))
    np.testing.assert_allclose(lengths, legs.lengths, rtol=1e-14)
    np.testing.assert_array_equal(pressures, np.stack([hyd[:6], hyd[6:12]], axis=1))
    np.testing.assert_array_equal(currents, hyd[12:18])
