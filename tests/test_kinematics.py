"""Kinematics against geometry and finite differences (issue 2)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from stewart_helpers import random_platform_state, random_pose, random_ship_state

from stewart_pin.errors import (
    ForwardKinematicsError,
    NonFiniteError,
    SingularityError,
    StewartPinError,
    StrokeLimitError,
    UnreachablePoseError,
)
from stewart_pin.kinematics import (
    check_conditioning,
    check_stroke,
    difference_pose,
    forward_kinematics,
    integrate_pose,
    inverse_kinematics,
    leg_jacobian,
    leg_jacobian_derivative,
)
from stewart_pin.params import GeometryParams, circular_hinges
from stewart_pin.states import PlatformState, rotation_from_rpy


def test_neutral_leg_lengths_are_table_1(paper_params):
    # Table 1 gives l0 = 1.65 m; the exact value for the layout is 1.6502 m (PARAMETERS.md).
    lengths = paper_params.geometry.neutral_leg_lengths()
    np.testing.assert_allclose(lengths, 1.6502, atol=5e-5)
    assert np.ptp(lengths) < 1e-12


def test_layout_has_120_degree_symmetry(paper_params):
    geometry = paper_params.geometry
    rz = rotation_from_rpy(0.0, 0.0, math.radians(120.0))
    for points in (geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform):
        rotated = points @ rz.T
        # rotating by 120 deg maps hinge pair k onto pair k+1 (legs 2k, 2k+1 -> 2k+2, 2k+3)
        np.testing.assert_allclose(rotated, np.roll(points, -2, axis=0), atol=1e-12)
    # and the hinge chords are Table 1's d_A, d_B
    base, top = geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform
    assert np.linalg.norm(base[1] - base[0]) == pytest.approx(0.2, abs=1e-12)
    assert np.linalg.norm(top[1] - top[2]) == pytest.approx(0.15, abs=1e-12)


def test_leg_numbering_matches_parameters_md(paper_params):
    base = paper_params.geometry.base_hinges_in_ship
    angles = np.degrees(np.arctan2(base[:, 1], base[:, 0])) % 360.0
    expected = np.array([-4.01, 4.01, 115.99, 124.01, 235.99, 244.01]) % 360.0
    np.testing.assert_allclose(angles, expected, atol=0.01)


def test_ik_then_fk_returns_the_pose(paper_params):
    geometry = paper_params.geometry
    rng = np.random.default_rng(1)
    for _ in range(50):
        pose = random_pose(rng)
        lengths = inverse_kinematics(geometry, pose).lengths
        result = forward_kinematics(geometry, lengths)  # from the neutral guess
        assert result.converged
        assert result.residual <= 1e-12
        # 1e-10 in the pose: translation [m] and rotation angle [rad]
        assert np.abs(difference_pose(pose, result.pose_platform_in_ship)).max() < 1e-10


def test_fk_from_far_guess_is_valid_or_raises(paper_params):
    geometry = paper_params.geometry
    rng = np.random.default_rng(2)
    for _ in range(30):
        pose = random_pose(rng)
        lengths = inverse_kinematics(geometry, pose).lengths
        guess = pin.SE3(rotation_from_rpy(*rng.uniform(-1.5, 1.5, 3)), rng.uniform(-1.5, 1.5, 3))
        try:
            result = forward_kinematics(geometry, lengths, guess)
        except ForwardKinematicsError:
            continue
        # whatever was returned is an assembly with exactly these leg lengths
        got = inverse_kinematics(geometry, result.pose_platform_in_ship).lengths
        np.testing.assert_allclose(got, lengths, atol=1e-11)


def test_fk_reports_non_convergence(paper_params):
    # legs 10 m long: no assembly exists
    with pytest.raises(ForwardKinematicsError, match="did not converge"):
        forward_kinematics(paper_params.geometry, np.full(6, 10.0), max_iterations=20)
    result = forward_kinematics(
        paper_params.geometry, np.full(6, 10.0), max_iterations=20, raise_on_failure=False
    )
    assert not result.converged and result.residual > 1e-6


def test_jacobian_against_finite_differences_of_ik_on_se3(paper_params):
    geometry = paper_params.geometry
    rng = np.random.default_rng(3)
    step = 1e-6
    for _ in range(10):
        pose = random_pose(rng)
        jac = leg_jacobian(geometry, pose)
        fd = np.empty((6, 6))
        for j in range(6):
            delta = np.zeros(6)
            delta[j] = step
            plus = inverse_kinematics(geometry, integrate_pose(pose, delta)).lengths
            minus = inverse_kinematics(geometry, integrate_pose(pose, -delta)).lengths
            fd[:, j] = (plus - minus) / (2 * step)
        # central differences: truncation ~ step^2 * |l'''| ~ 1e-12, rounding ~ 1e-16/1e-6
        np.testing.assert_allclose(jac, fd, atol=1e-8)


def test_pose_integration_matches_pinocchio_se3(paper_params):
    # our twist convention (ship axes) against pin.integrate on SE3 of the LOCAL twist
    rng = np.random.default_rng(4)
    pose = random_pose(rng)
    delta = rng.normal(size=6) * 1e-3
    ours = integrate_pose(pose, delta)
    # a world-aligned rotation increment about the origin = local increment R^T w
    local = np.concatenate([pose.rotation.T @ delta[:3], pose.rotation.T @ delta[3:]])
    theirs = pose * pin.exp6(pin.Motion(local))
    np.testing.assert_allclose(ours.rotation, theirs.rotation, atol=1e-15)
    # translations agree to second order (exp6 couples translation and rotation)
    assert np.linalg.norm(ours.translation - theirs.translation) < 1e-5


def _pose_along(t: float) -> tuple[pin.SE3, np.ndarray]:
    """A smooth trajectory and its exact twist (t_dot, omega) in ship axes."""
    rpy = np.array([0.1 * math.sin(t), 0.05 * math.sin(2 * t), 0.03 * math.cos(t)])
    translation = np.array(
        [0.05 * math.sin(t), -0.04 * math.cos(3 * t), -1.203 + 0.1 * math.sin(t)]
    )
    return pin.SE3(rotation_from_rpy(*rpy), translation), rpy


def test_jacobian_derivative_against_finite_differences(paper_params):
    geometry = paper_params.geometry
    h = 1e-6
    for t in (0.3, 1.1, 2.5):
        pose, _ = _pose_along(t)
        before, _ = _pose_along(t - h)
        after, _ = _pose_along(t + h)
        # exact twist from the trajectory by central differences on SE3 (O(h^2))
        twist = difference_pose(before, after) / (2 * h)
        legs = inverse_kinematics(geometry, pose)
        jac_dot = leg_jacobian_derivative(legs, twist)
        fd = (leg_jacobian(geometry, after) - leg_jacobian(geometry, before)) / (2 * h)
        np.testing.assert_allclose(jac_dot, fd, atol=1e-7)
        # and J itself maps the twist to the leg rates
        rates = (
            inverse_kinematics(geometry, after).lengths
            - inverse_kinematics(geometry, before).lengths
        ) / (2 * h)
        np.testing.assert_allclose(legs.jacobian() @ twist, rates, atol=1e-8)


def test_tree_configuration_closes_every_loop(paper_model):
    data = paper_model.create_data()
    rng = np.random.default_rng(5)
    for _ in range(20):
        state = random_platform_state(rng)
        ship = random_ship_state(rng)
        tree = paper_model.tree_state(state, ship)
        position, velocity, acceleration = paper_model.loop_residuals(data, tree.q, tree.v, tree.a)
        assert np.abs(position).max() < 1e-12  # the bound: 1e-12 m
        assert np.abs(velocity).max() < 1e-12
        assert np.abs(acceleration).max() < 1e-10
        # the prismatic coordinates are the IK leg lengths
        lengths = inverse_kinematics(paper_model.geometry, state.pose_platform_in_ship).lengths
        np.testing.assert_allclose(paper_model.leg_lengths_from_q(tree.q), lengths, atol=1e-14)
        # and reading the platform back gives the same state
        back = paper_model.platform_state(tree.q, tree.v, tree.a)
        np.testing.assert_allclose(back.twist.vector, state.twist.vector, atol=1e-13)
        np.testing.assert_allclose(back.acceleration.vector, state.acceleration.vector, atol=1e-12)


def test_residual_checks_can_fail(paper_model):
    # a perturbed leg rate must show up in Pinocchio's constraint velocity
    data = paper_model.create_data()
    rng = np.random.default_rng(6)
    tree = paper_model.tree_state(random_platform_state(rng), random_ship_state(rng))
    v = tree.v.copy()
    v[paper_model.prismatic_v_indices[0]] += 1e-3
    _, velocity, _ = paper_model.loop_residuals(data, tree.q, v, tree.a)
    assert np.abs(velocity[0]).max() > 1e-4


def test_stroke_limits_raise(paper_params):
    geometry, legs = paper_params.geometry, paper_params.legs
    high = pin.SE3(np.eye(3), np.array([0.0, 0.0, -1.6]))  # legs ~2.0 m > 1.95 m
    lengths = inverse_kinematics(geometry, high).lengths
    with pytest.raises(StrokeLimitError, match="outside the stroke") as info:
        check_stroke(legs, lengths)
    assert set(info.value.legs) == set(range(6))
    assert isinstance(info.value, UnreachablePoseError)
    check_stroke(legs, geometry.neutral_leg_lengths())


def test_singular_pose_raises():
    # a platform with the same hinge circle as the base, turned 90 deg, at zero height: singular
    geometry = GeometryParams.paper()
    pose = pin.SE3(rotation_from_rpy(0.0, 0.0, 0.0), np.array([0.0, 0.0, -1e-4]))
    jac = leg_jacobian(geometry, pose)  # legs almost horizontal: no vertical stiffness
    with pytest.raises(SingularityError, match="cond"):
        check_conditioning(jac)
    assert (
        check_conditioning(leg_jacobian(geometry, pin.SE3(np.eye(3), np.array([0, 0, -1.203]))))
        < 10
    )


def test_nan_pose_raises(paper_params, paper_model):
    pose = pin.SE3(np.eye(3), np.array([0.0, np.nan, -1.2]))
    with pytest.raises(NonFiniteError):
        inverse_kinematics(paper_params.geometry, pose)
    with pytest.raises(NonFiniteError):
        paper_model.configuration(pose)
    with pytest.raises(NonFiniteError):
        forward_kinematics(paper_params.geometry, np.array([1.65] * 5 + [np.nan]))
    with pytest.raises(NonFiniteError):
        paper_model.tree_state(
            PlatformState(paper_model.neutral_pose(), pin.Motion(np.full(6, np.inf)))
        )


def test_every_error_is_a_library_error():
    for error in (StrokeLimitError, SingularityError, ForwardKinematicsError, NonFiniteError):
        assert issubclass(error, StewartPinError)


def test_circular_layout_rejects_bad_chords():
    from stewart_pin.errors import ParameterError

    with pytest.raises(ParameterError):
        circular_hinges(1.0, 2.5, 1.4, 0.2)
    with pytest.raises(ParameterError, match="radius_base"):
        circular_hinges(1.0, 0.1, -1.4, 0.2)
