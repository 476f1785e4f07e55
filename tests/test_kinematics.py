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
    # legs 10 m long: the assembly 9.9 m below is 45 iterations of at most 0.2 m away
    with pytest.raises(ForwardKinematicsError, match="did not converge"):
        forward_kinematics(paper_params.geometry, np.full(6, 10.0), max_iterations=20)
    result = forward_kinematics(
        paper_params.geometry, np.full(6, 10.0), max_iterations=20, raise_on_failure=False
    )
    assert not result.converged and result.residual > 1e-6
    assert forward_kinematics(paper_params.geometry, np.full(6, 10.0), max_iterations=100).converged


def test_fk_says_why_it_stopped(paper_params):
    """The step limit on an iteration still converging (10 m legs, 20 of the 45 iterations it
    needs; the paper's neutral lengths, 1 of the 3) says to raise it; one that stalls (0.1 m
    legs, far shorter than the hinges' spread: no assembly) says the guess or the lengths; a
    converged pose rejected by a rule says which rule (tested below, the general 6-6)."""
    geometry = paper_params.geometry
    for lengths, limit in ((np.full(6, 10.0), 20), (np.full(6, 1.65), 1)):
        with pytest.raises(ForwardKinematicsError, match="step limit.*still fell.*max_iterations"):
            forward_kinematics(geometry, lengths, max_iterations=limit)
    with pytest.raises(ForwardKinematicsError, match="stalled") as info:
        forward_kinematics(geometry, np.full(6, 0.1), max_iterations=20)
    assert "max_iterations" not in str(info.value)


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


# ---------------------------------------------------------------- the compiled leg kernels
# The simulator and the controllers call the compiled kernels of stewart_pin.kinematics and
# stewart_pin.reference directly (legs_into and leg_lengths_into in the step, legs_kernel
# through legs_and_jacobians, the reference kernels in the reference generator). Each is
# checked here against an independent twin: Pinocchio's SE3 action on the hinge points, the
# NumPy dJ/dt of this module, and finite differences. Same formulas in another order:
# rounding is a few ulp of lengths ~1.7 m and of
# Jacobian entries ~1 (1e-14); finite differences as argued at each one.


def _pinocchio_legs(geometry, pose: pin.SE3):
    """Leg vectors, lengths, units, arms and J from Pinocchio's SE3 action and pin.skew."""
    base, top = geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform
    upper = np.array([pose.act(point) for point in top])  # t + R A_i
    vectors = upper - base
    lengths = np.linalg.norm(vectors, axis=1)
    units = vectors / lengths[:, None]
    arms = upper - pose.translation
    jac = np.array([np.concatenate([n, pin.skew(r) @ n]) for r, n in zip(arms, units, strict=True)])
    return vectors, lengths, units, arms, jac


def _kernel_args(geometry, pose):
    base, top = geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform
    return base, top, np.ascontiguousarray(pose.rotation), np.ascontiguousarray(pose.translation)


def test_compiled_leg_kernels_match_pinocchio_and_numpy(paper_params):
    from stewart_pin.kinematics import LegKinematics, leg_lengths_into, legs_into, legs_kernel

    geometry = paper_params.geometry
    rng = np.random.default_rng(40)
    for _ in range(20):
        pose = random_pose(rng, scale=2.0)
        xi = rng.uniform(-0.5, 0.5, 6)
        vectors, lengths, units, arms, jac, jac_dot = legs_kernel(*_kernel_args(geometry, pose), xi)
        ref_vectors, ref_lengths, ref_units, ref_arms, ref_jac = _pinocchio_legs(geometry, pose)
        np.testing.assert_allclose(vectors, ref_vectors, rtol=0, atol=1e-14)
        np.testing.assert_allclose(lengths, ref_lengths, rtol=0, atol=1e-14)
        np.testing.assert_allclose(units, ref_units, rtol=0, atol=1e-14)
        np.testing.assert_allclose(arms, ref_arms, rtol=0, atol=1e-14)
        np.testing.assert_allclose(jac, ref_jac, rtol=0, atol=1e-14)
        # dJ/dt against the NumPy form (itself checked by finite differences above), built from
        # the Pinocchio legs so that nothing of the kernel enters the twin
        upper = ref_arms + pose.translation
        twin = LegKinematics(ref_lengths, ref_units, ref_vectors, ref_arms, upper)
        np.testing.assert_allclose(jac_dot, leg_jacobian_derivative(twin, xi), rtol=0, atol=1e-14)
        # legs_into fills caller-owned arrays with exactly legs_kernel's numbers
        shapes = ((6, 3), (6,), (6, 3), (6, 3), (6, 6), (6, 6))
        out = [np.full(shape, np.nan) for shape in shapes]
        legs_into(*_kernel_args(geometry, pose), xi, *out)
        for got, want in zip(out, (vectors, lengths, units, arms, jac, jac_dot), strict=True):
            np.testing.assert_array_equal(got, want)
        only = np.full(6, np.nan)
        leg_lengths_into(*_kernel_args(geometry, pose), only)
        np.testing.assert_array_equal(only, lengths)


def test_compiled_leg_jacobian_and_its_rate_against_finite_differences(paper_params):
    from stewart_pin.kinematics import leg_lengths_into, legs_kernel

    geometry = paper_params.geometry

    def lengths_at(pose):
        out = np.empty(6)
        leg_lengths_into(*_kernel_args(geometry, pose), out)
        return out

    rng = np.random.default_rng(41)
    step = 1e-6
    for _ in range(10):
        pose = random_pose(rng, scale=2.0)
        _, _, _, _, jac, _ = legs_kernel(*_kernel_args(geometry, pose), np.zeros(6))
        fd = np.empty((6, 6))
        for j in range(6):
            delta = np.zeros(6)
            delta[j] = step
            fd[:, j] = (lengths_at(integrate_pose(pose, delta))
                        - lengths_at(integrate_pose(pose, -delta))) / (2 * step)  # fmt: skip
        # central differences: truncation step^2 |l'''| / 6 ~ 1e-12 (|l'''| ~ 1 /m^2 on legs of
        # 1.7 m with arms of 0.5 m), rounding 1e-16 * 1.7 m / 1e-6 m ~ 2e-10
        np.testing.assert_allclose(jac, fd, rtol=0, atol=2e-9)
    h = 1e-6
    for t in (0.3, 1.1, 2.5):
        pose, _ = _pose_along(t)
        before, _ = _pose_along(t - h)
        after, _ = _pose_along(t + h)
        twist = difference_pose(before, after) / (2 * h)  # the trajectory's twist, O(h^2)
        _, _, _, _, jac, jac_dot = legs_kernel(*_kernel_args(geometry, pose), twist)
        jac_before = legs_kernel(*_kernel_args(geometry, before), np.zeros(6))[4]
        jac_after = legs_kernel(*_kernel_args(geometry, after), np.zeros(6))[4]
        # dJ/dt ~ |xi| / l ~ 0.1 /s; central difference: rounding 1e-16 / 1e-6 ~ 1e-10
        np.testing.assert_allclose(jac_dot, (jac_after - jac_before) / (2 * h), atol=1e-8)
        rates = (lengths_at(after) - lengths_at(before)) / (2 * h)
        np.testing.assert_allclose(jac @ twist, rates, rtol=0, atol=1e-8)


def test_compiled_reference_kernels_match_the_generators_numpy_form(paper_params):
    """reference_kernel (what ReferenceGenerator calls) against platform_state (Pinocchio's
    actInv and NumPy) followed by the Pinocchio legs; the block kernel row by row; the leg
    rates and accelerations against finite differences along a ship trajectory."""
    from stewart_pin.reference import ReferenceGenerator, reference_block_kernel, reference_kernel
    from stewart_pin.states import ShipState

    geometry = paper_params.geometry
    generator = ReferenceGenerator(paper_params, check_stroke=False)
    wp = generator.pose_platform_in_world
    base, top = geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform

    def ship_at(t):
        rpy = np.array([0.08 * math.sin(0.7 * t), 0.04 * math.sin(1.3 * t), 0.02 * math.cos(t)])
        position = np.array([0.3 * math.sin(0.5 * t), 0.2 * math.cos(0.8 * t), 0.4 * math.sin(t)])
        return pin.SE3(rotation_from_rpy(*rpy), position)

    h = 1e-4
    rotations, positions, twists, accelerations = [], [], [], []
    for t in (0.2, 1.4, 3.1):
        pose = ship_at(t)
        twist = pin.log6(ship_at(t - h).actInv(ship_at(t + h))).vector / (2 * h)  # body twist
        twist_minus = pin.log6(ship_at(t - 2 * h).actInv(ship_at(t))).vector / (2 * h)
        twist_plus = pin.log6(ship_at(t).actInv(ship_at(t + 2 * h))).vector / (2 * h)
        acceleration = (twist_plus - twist_minus) / (2 * h)
        ship = ShipState(pose, pin.Motion(twist), pin.Motion(acceleration))
        rotation, t_sp, xi, xi_dot, lengths, rates, leg_acc = reference_kernel(
            base, top, wp.rotation, wp.translation, pose.rotation, pose.translation, twist,
            acceleration,
        )  # fmt: skip
        state = generator.platform_state(ship)
        np.testing.assert_allclose(rotation, state.pose_platform_in_ship.rotation, atol=1e-15)
        np.testing.assert_allclose(t_sp, state.pose_platform_in_ship.translation, atol=1e-14)
        np.testing.assert_allclose(xi, state.twist.vector, atol=1e-14)
        np.testing.assert_allclose(xi_dot, state.acceleration.vector, atol=1e-13)
        _, ref_lengths, _, _, ref_jac = _pinocchio_legs(geometry, state.pose_platform_in_ship)
        np.testing.assert_allclose(lengths, ref_lengths, rtol=0, atol=1e-14)
        np.testing.assert_allclose(rates, ref_jac @ xi, rtol=0, atol=1e-14)

        # along the trajectory: l(t) = IK(X_ws(t)^-1 X_wp); second-order central differences
        # with h = 1e-4 s: truncation h^2 |l''''| / 12 ~ 1e-9, rounding 1e-16 * 1.7 / h^2 ~ 2e-8
        def legs_of(s):
            _, out, _, _, _ = _pinocchio_legs(geometry, ship_at(s).actInv(wp))
            return out

        np.testing.assert_allclose(rates, (legs_of(t + h) - legs_of(t - h)) / (2 * h), atol=1e-7)
        second = (legs_of(t + h) - 2 * legs_of(t) + legs_of(t - h)) / h**2
        np.testing.assert_allclose(leg_acc, second, atol=1e-5)
        rotations.append(pose.rotation)
        positions.append(pose.translation)
        twists.append(twist)
        accelerations.append(acceleration)
    block = reference_block_kernel(base, top, wp.rotation, wp.translation, np.array(rotations),
                                   np.array(positions), np.array(twists),
                                   np.array(accelerations))  # fmt: skip
    for k in range(3):
        row = reference_kernel(base, top, wp.rotation, wp.translation, rotations[k],
                               positions[k], twists[k], accelerations[k])  # fmt: skip
        for got, want in zip(block, row, strict=True):
            np.testing.assert_array_equal(got[k], want)


def test_compiled_quaternions_and_finite_check_match_pinocchio(paper_params):
    from stewart_pin.small_linalg import quaternions_xyzw
    from stewart_pin.states import finite_state

    rng = np.random.default_rng(42)
    rotations = np.array([pin.exp3(rng.normal(size=3) * s) for s in (0.1, 1.0, 3.0, 3.14)])
    got = quaternions_xyzw(rotations)
    for k, rotation in enumerate(rotations):
        want = pin.Quaternion(rotation).coeffs()  # (x, y, z, w)
        want = want if want[3] >= 0.0 else -want
        np.testing.assert_allclose(got[k], want, atol=1e-15)
        np.testing.assert_allclose(pin.Quaternion(got[k]).toRotationMatrix(), rotation, atol=1e-15)
    values = (np.eye(3), np.zeros(3), np.zeros(6), np.zeros(6))
    assert finite_state(*values)
    for which in range(4):
        for index in range(values[which].size):
            bad = [v.copy() for v in values]
            bad[which].flat[index] = np.nan
            assert not finite_state(*bad), (which, index)


# ---------------------------------------------------------------- FK of a general 6-6 platform
# Both hinge sets planar but irregular (no symmetry): a general 6-6 platform. Its assembly modes
# for the leg lengths of REFERENCE_POSE were found by a dense multi-start Newton (1500 random
# poses, any orientation, |x|, |y| <= 1.5 m, |z| <= 2.5 m; the slow test below repeats it) and
# polished: four with the platform's origin above the base plane, listed here, and their mirror
# images through the base plane (for planar hinge sets, (t, R) -> (S t, S R S) with
# S = diag(1, 1, -1) keeps every leg length), eight in all. Only the first has every upper
# hinge above the base plane (the default assembly rule); three more have legs crossing it.
_ANGLES_BASE = np.radians([-7.0, 11.0, 105.0, 131.0, 229.0, 256.0])
_RADII_BASE = np.array([1.40, 1.55, 1.32, 1.47, 1.60, 1.38])
_ANGLES_TOP = np.radians([-38.0, 47.0, 70.0, 172.0, 197.0, 293.0])
_RADII_TOP = np.array([0.95, 1.10, 0.88, 1.02, 0.97, 1.12])
GENERAL_66 = GeometryParams(
    base_hinges_in_ship=np.column_stack(
        [_RADII_BASE * np.cos(_ANGLES_BASE), _RADII_BASE * np.sin(_ANGLES_BASE), np.zeros(6)]
    ),
    platform_hinges_in_platform=np.column_stack(
        [_RADII_TOP * np.cos(_ANGLES_TOP), _RADII_TOP * np.sin(_ANGLES_TOP), np.zeros(6)]
    ),
)
REFERENCE_POSE = pin.SE3(rotation_from_rpy(0.1, -0.05, 0.2), np.array([0.05, -0.03, -1.1]))
ABOVE_MODES = [  # (translation [m], roll-pitch-yaw [rad]) in the ship frame, z down
    ((0.05, -0.03, -1.1), (0.1, -0.05, 0.2)),
    ((-0.3394720043719095, -0.30923023103526415, -0.6173072847211201),
     (1.0862801319608313, -0.35682285645148953, 0.01661268131302347)),
    ((0.10839430626093323, 0.47980589994149203, -0.44629852477288706),
     (-1.2395858573083958, -0.6411998600266006, 0.7155597954677982)),
    ((0.5165000142557113, -0.16125545105429495, -0.4628616492762288),
     (0.02629449060300579, 1.045951454774917, 0.2982151621183674)),
]  # fmt: skip
_MIRROR = np.diag([1.0, 1.0, -1.0])


def _general_lengths() -> np.ndarray:
    return inverse_kinematics(GENERAL_66, REFERENCE_POSE).lengths


def _general_modes() -> list[pin.SE3]:
    """The eight modes, each polished by Newton from its listed (or mirrored) pose."""
    poses = [pin.SE3(rotation_from_rpy(*rpy), np.array(t)) for t, rpy in ABOVE_MODES]
    poses += [pin.SE3(_MIRROR @ p.rotation @ _MIRROR, _MIRROR @ p.translation) for p in poses]
    target = _general_lengths()
    out = []
    for pose in poses:
        result = forward_kinematics(GENERAL_66, target, pose, assembly="any")
        assert np.linalg.norm(difference_pose(pose, result.pose_platform_in_ship)) < 1e-9
        out.append(result.pose_platform_in_ship)
    return out


def test_a_general_6_6_platform_has_eight_distinct_assembly_modes_closing_to_1e_12_m():
    target = _general_lengths()
    modes = _general_modes()
    for pose in modes:
        # IK of each mode gives the six leg lengths to 1e-12 m (Newton stops at that tolerance)
        assert np.abs(inverse_kinematics(GENERAL_66, pose).lengths - target).max() <= 1e-12
    for i, a in enumerate(modes):
        for b in modes[i + 1 :]:
            assert np.linalg.norm(difference_pose(a, b)) > 0.1  # far apart: distinct modes
    heights = [inverse_kinematics(GENERAL_66, p).upper_hinges_in_ship[:, 2] for p in modes]
    for h, mirrored in zip(heights[:4], heights[4:], strict=True):
        np.testing.assert_allclose(mirrored, -h, atol=1e-12)  # the mirror pairs
    assert heights[0].max() < 0.0 and heights[4].min() > 0.0
    assert all(h.min() < 0.0 < h.max() for h in heights[1:4])  # legs crossing the plane


def _all_above(pose: pin.SE3) -> bool:
    return inverse_kinematics(GENERAL_66, pose).upper_hinges_in_ship[:, 2].max() < 0.0


def test_fk_finds_each_assembly_mode_from_a_guess_3_mm_and_0_3_deg_away():
    target = _general_lengths()
    rng = np.random.default_rng(43)
    for index, mode in enumerate(_general_modes()):
        for _ in range(4):
            direction = rng.normal(size=(2, 3))
            direction /= np.linalg.norm(direction, axis=1, keepdims=True)
            delta = np.concatenate([3e-3 * direction[0], math.radians(0.3) * direction[1]])
            guess = integrate_pose(mode, delta)
            rules = ("any", "above") if _all_above(mode) else ("any",)
            for assembly in rules:
                found = forward_kinematics(GENERAL_66, target, guess, assembly=assembly)
                assert found.converged and found.residual <= 1e-12
                # the same mode: Newton converges quadratically, the pose to rounding
                error = np.linalg.norm(difference_pose(mode, found.pose_platform_in_ship))
                assert error < 1e-9, (index, assembly, error)


def test_fk_names_the_base_plane_rule_when_it_rejects_a_converged_mode():
    # the probe: converged to 2e-16 m, then reported "did not converge"
    target = _general_lengths()
    rejected = [mode for mode in _general_modes() if not _all_above(mode)]
    assert len(rejected) == 7
    for mode in rejected:
        guess = integrate_pose(mode, np.array([3e-3, 0.0, 0.0, 0.0, math.radians(0.3), 0.0]))
        with pytest.raises(ForwardKinematicsError, match="converged") as info:
            forward_kinematics(GENERAL_66, target, guess)
        message = str(info.value)
        assert "not above the base plane" in message and "assembly='any'" in message
        assert "closer guess" not in message
        result = forward_kinematics(GENERAL_66, target, guess, raise_on_failure=False)
        assert not result.converged and result.residual <= 1e-12
        assert "not above the base plane" in result.rejected


def test_fk_refuses_an_unknown_assembly_rule(paper_params):
    with pytest.raises(ForwardKinematicsError, match="assembly 'below'"):
        forward_kinematics(paper_params.geometry, np.full(6, 1.65), assembly="below")


@pytest.mark.slow
def test_a_dense_multi_start_finds_exactly_the_listed_modes():
    """1500 random starts (about 12 s): every converged start lands on one of the eight."""
    target = _general_lengths()
    modes = _general_modes()
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(1500):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        rotation = pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()
        guess = pin.SE3(rotation, rng.uniform([-1.5, -1.5, -2.5], [1.5, 1.5, 2.5]))
        result = forward_kinematics(
            GENERAL_66, target, guess, raise_on_failure=False, assembly="any", max_iterations=200
        )
        if not result.converged:
            continue
        distances = [
            np.linalg.norm(difference_pose(m, result.pose_platform_in_ship)) for m in modes
        ]
        assert min(distances) < 1e-6, "a mode not in the list"
        seen.add(int(np.argmin(distances)))
    assert seen == set(range(8))
