"""Closed-chain dynamics against independent computations (issue 3).

Tolerances: the reduced equations and Pinocchio's constrained dynamics are both exact up to
rounding; with forces of 5e4 N and accelerations of order 1, 1e-9 relative leaves four orders
of magnitude above what double precision gives (1e-13 seen). Finite-difference checks use
central differences with the step and bound written beside them.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from numpy_reference import tree_map_numpy
from stewart_helpers import random_platform_state, random_pose, random_ship_state

from stewart_pin.dynamics import StewartDynamics, payload_parameters
from stewart_pin.errors import NonFiniteError
from stewart_pin.model import StewartModel, TreeBuffers
from stewart_pin.params import PayloadParams, PlatformParams
from stewart_pin.properties import (
    check_properties,
    stewart_joint_space_functions,
    stewart_task_space_functions,
)
from stewart_pin.states import PlatformState, ShipState, rotation_from_rpy

G = 9.81


@pytest.fixture(scope="module")
def dynamics(plant_model):
    return StewartDynamics(plant_model)


@pytest.fixture(scope="module")
def massless_model():
    params = PlatformParams.paper()
    params = params.replace(legs=params.legs.massless(), payload=PayloadParams.paper_plant())
    return StewartModel(params)


# ---------------------------------------------------------------------------- the map G
def test_compiled_tree_map_equals_numpy_reference(paper_model):
    rng = np.random.default_rng(10)
    for _ in range(10):
        state = random_platform_state(rng)
        fast = paper_model.tree_map(state.pose_platform_in_ship, state.twist)
        q, g_map, g_dot = tree_map_numpy(paper_model, state.pose_platform_in_ship, state.twist)
        np.testing.assert_allclose(fast.G, g_map, atol=1e-13)
        np.testing.assert_allclose(fast.G_dot, g_dot, atol=1e-13)
        # quaternions may differ in sign only; compare the configurations as placements
        np.testing.assert_allclose(fast.q[:25], q[:25], atol=1e-14)


def test_a_models_packed_tree_buffers_fill_as_bare_buffers_do(paper_model):
    """The model's buffers (packed with its constants: one compiled call on ten arrays) and
    bare ones (the twenty-nine-argument call) run the same arithmetic: equal bit for bit,
    refill after refill, the ship's rows included."""
    rng = np.random.default_rng(13)
    packed = paper_model.create_tree_buffers()
    names = ("q", "G", "G_dot", "v_rel", "drift", "v_full", "a_full", "a_ship_only", "vectors",
             "lengths", "units", "arms", "jacobian", "jacobian_dot")  # fmt: skip
    for _ in range(5):
        state, ship = random_platform_state(rng), random_ship_state(rng)
        bare = TreeBuffers(paper_model.model.nq, paper_model.model.nv)
        args = (
            state.pose_platform_in_ship.rotation, state.pose_platform_in_ship.translation,
            state.twist.vector, pin.SE3ToXYZQUAT(ship.pose_ship_in_world),
            ship.twist_ship_in_ship.vector, ship.acceleration_ship_in_ship.vector,
        )  # fmt: skip
        assert paper_model.fill_tree(packed, *args) is packed
        paper_model.fill_tree(bare, *args)
        assert packed.packed is not None and bare.packed is None
        for name in names:
            np.testing.assert_array_equal(getattr(packed, name), getattr(bare, name), name)


def test_g_dot_against_finite_differences(paper_model):
    rng = np.random.default_rng(11)
    from stewart_pin.kinematics import integrate_pose

    h = 1e-6
    for _ in range(5):
        state = random_platform_state(rng)
        pose, xi = state.pose_platform_in_ship, state.twist.vector
        plus = paper_model.tree_map(integrate_pose(pose, h * xi), xi).G
        minus = paper_model.tree_map(integrate_pose(pose, -h * xi), xi).G
        fd = (plus - minus) / (2 * h)
        # G is smooth with entries O(1): central-difference error ~ h^2 + eps / h ~ 1e-10
        np.testing.assert_allclose(paper_model.tree_map(pose, xi).G_dot, fd, atol=1e-8)


# ---------------------------------------------------------------------------- identities
def test_inverse_then_forward_dynamics(dynamics):
    rng = np.random.default_rng(12)
    for _ in range(10):
        state, ship = random_platform_state(rng), random_ship_state(rng)
        forces = dynamics.inverse_dynamics(state, ship)
        acc = dynamics.forward_dynamics(state.pose_platform_in_ship, state.twist, forces, ship)
        np.testing.assert_allclose(acc, state.acceleration.vector, atol=1e-9)


def test_reduced_and_constrained_forward_dynamics_agree(dynamics, plant_model):
    rng = np.random.default_rng(13)
    for _ in range(10):
        state, ship = random_platform_state(rng), random_ship_state(rng)
        forces = rng.uniform(2e4, 8e4, 6)
        reduced = dynamics.forward_dynamics(state.pose_platform_in_ship, state.twist, forces, ship)
        tree = plant_model.tree_state(state, ship)
        constrained = dynamics.constrained_forward_dynamics(tree.q, tree.v, forces, ship)
        scale = max(1.0, np.abs(reduced).max())
        assert np.abs(constrained.platform_acceleration - reduced).max() <= 1e-9 * scale
        # every tree joint's acceleration agrees too (the loops are closed at acceleration level)
        full = plant_model.tree_state(
            PlatformState(state.pose_platform_in_ship, state.twist, pin.Motion(reduced)), ship
        )
        assert np.abs(constrained.a - full.a).max() <= 1e-9 * max(1.0, np.abs(full.a).max())


def test_task_space_equation_reproduces_inverse_dynamics(dynamics):
    rng = np.random.default_rng(14)
    for _ in range(5):
        state, ship = random_platform_state(rng), random_ship_state(rng)
        forces = dynamics.inverse_dynamics(state, ship)
        task = dynamics.task_space_terms(state.pose_platform_in_ship, state.twist, ship)
        lhs = (
            task.mass @ state.acceleration.vector
            + task.coriolis @ state.twist.vector
            + task.gravity
            + task.coupling
        )
        np.testing.assert_allclose(lhs, task.jacobian.T @ forces, rtol=1e-10, atol=1e-6)
        joint = dynamics.joint_space_terms(state.pose_platform_in_ship, state.twist, ship)
        l_ddot = task.jacobian @ state.acceleration.vector + task.jacobian_dot @ state.twist.vector
        lhs_l = (
            joint.mass @ l_ddot + joint.coriolis @ joint.leg_rates + joint.gravity + joint.coupling
        )
        np.testing.assert_allclose(lhs_l, forces, rtol=1e-10, atol=1e-6)


# ---------------------------------------------------------------------------- Newton-Euler
def _payload_newton_euler(params, state: PlatformState, ship: ShipState) -> np.ndarray:
    """Leg forces that carry the payload alone, by hand (transport theorem + Euler's equations)."""
    payload = params.payload
    rotation_ship_to_world = ship.pose_ship_in_world.rotation
    rotation_platform_to_ship = state.pose_platform_in_ship.rotation
    t = state.pose_platform_in_ship.translation
    t_dot, omega = state.twist.linear, state.twist.angular
    t_ddot, omega_dot = state.acceleration.linear, state.acceleration.angular
    v_s, w_s = ship.twist_ship_in_ship.linear, ship.twist_ship_in_ship.angular
    dv_s, dw_s = ship.acceleration_ship_in_ship.linear, ship.acceleration_ship_in_ship.angular
    arm = rotation_platform_to_ship @ payload.com_in_platform  # O_p -> CoM, ship axes
    x = t + arm
    x_dot = t_dot + np.cross(omega, arm)
    x_ddot = t_ddot + np.cross(omega_dot, arm) + np.cross(omega, np.cross(omega, arm))
    origin_acc = dv_s + np.cross(w_s, v_s)  # ship origin, ship axes
    acc_com = (
        origin_acc
        + x_ddot
        + 2 * np.cross(w_s, x_dot)
        + np.cross(dw_s, x)
        + np.cross(w_s, np.cross(w_s, x))
    )  # ship axes
    omega_total = w_s + omega  # ship axes
    alpha_total = dw_s + omega_dot + np.cross(w_s, omega)
    gravity_ship = rotation_ship_to_world.T @ np.array([0.0, 0.0, G])
    force = payload.mass * (acc_com - gravity_ship)
    inertia_ship = (
        rotation_platform_to_ship @ payload.inertia_about_com @ rotation_platform_to_ship.T
    )
    moment_com = inertia_ship @ alpha_total + np.cross(omega_total, inertia_ship @ omega_total)
    moment_origin = moment_com + np.cross(arm, force)
    from stewart_pin.kinematics import leg_jacobian

    jac = leg_jacobian(params.geometry, state.pose_platform_in_ship)
    return np.linalg.solve(jac.T, np.concatenate([force, moment_origin]))


def test_massless_legs_match_newton_euler_of_the_payload(massless_model):
    dyn = StewartDynamics(massless_model)
    rng = np.random.default_rng(15)
    for _ in range(10):
        state, ship = random_platform_state(rng), random_ship_state(rng)
        ours = dyn.inverse_dynamics(state, ship)
        hand = _payload_newton_euler(massless_model.params, state, ship)
        np.testing.assert_allclose(ours, hand, rtol=1e-10, atol=1e-6)


def test_static_equilibrium_with_21_t(dynamics, plant_model):
    params = plant_model.params
    neutral = PlatformState(plant_model.neutral_pose())
    forces = dynamics.inverse_dynamics(neutral)
    # 120-degree symmetry: all legs carry the same force, about 47 kN (PARAMETERS.md)
    assert np.ptp(forces) < 1e-6 * forces.max()
    assert forces.mean() == pytest.approx(47e3, rel=0.03)
    # vertical balance: the legs' axial forces hold the payload and the part of the legs'
    # weight that the hinges at the top do not take
    jac = plant_model.tree_map(neutral.pose_platform_in_ship, np.zeros(6)).jacobian
    wrench = jac.T @ forces
    legs = params.legs
    leg_weight = 6 * (legs.barrel_mass + legs.rod_mass) * G
    payload_weight = params.payload.mass * G
    assert -wrench[2] == pytest.approx(payload_weight, rel=0.01)  # z down: pushing up is -z
    carried = -wrench[2] - payload_weight
    # the legs' weight the actuators carry through the platform lies between none and all
    assert 0.0 < abs(carried) < leg_weight
    # without leg mass the legs carry exactly the payload's weight
    massless = StewartDynamics(StewartModel(params.replace(legs=legs.massless()))).inverse_dynamics(
        neutral
    )
    np.testing.assert_allclose(-(jac.T @ massless)[2], payload_weight, rtol=1e-12)
    # the base reaction (constrained dynamics' ship-joint force) equals the total weight
    tree = plant_model.tree_state(neutral)
    result = dynamics.constrained_forward_dynamics(tree.q, tree.v, forces)
    np.testing.assert_allclose(np.abs(result.platform_acceleration).max(), 0.0, atol=1e-9)
    total_weight = payload_weight + leg_weight
    assert abs(result.ship_wrench[2]) == pytest.approx(total_weight, rel=1e-9)
    np.testing.assert_allclose(result.ship_wrench[:2], 0.0, atol=1e-6 * total_weight)
    # spherical joint forces: each carries a sixth of the platform side's load
    assert result.spherical_joint_forces.shape == (6, 3)
    norms = np.linalg.norm(result.spherical_joint_forces, axis=1)
    assert np.ptp(norms) < 1e-6 * norms.max()


# ---------------------------------------------------------------------------- energy
def _trajectory(time: float):
    """A smooth platform motion relative to a rolling, heaving, surging ship (exact rates)."""
    axis_p = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    theta = 0.08 * math.sin(1.3 * time)
    theta_d = 0.08 * 1.3 * math.cos(1.3 * time)
    theta_dd = -0.08 * 1.69 * math.sin(1.3 * time)
    rotation = pin.exp3(theta * axis_p)
    trans = np.array(
        [0.04 * math.sin(time), 0.03 * math.cos(0.7 * time), -1.203 + 0.05 * math.sin(2 * time)]
    )
    trans_d = np.array(
        [0.04 * math.cos(time), -0.021 * math.sin(0.7 * time), 0.1 * math.cos(2 * time)]
    )
    trans_dd = np.array(
        [-0.04 * math.sin(time), -0.0147 * math.cos(0.7 * time), -0.2 * math.sin(2 * time)]
    )
    platform = PlatformState(
        pin.SE3(rotation, trans),
        pin.Motion(trans_d, theta_d * axis_p),
        pin.Motion(trans_dd, theta_dd * axis_p),
    )
    axis_s = np.array([1.0, 0.2, 0.0]) / np.linalg.norm([1.0, 0.2, 0.0])
    phi = 0.14 * math.sin(0.6 * time)
    phi_d = 0.14 * 0.6 * math.cos(0.6 * time)
    phi_dd = -0.14 * 0.36 * math.sin(0.6 * time)
    rot_s = pin.exp3(phi * axis_s)
    pos = np.array([2.0 * time, 0.0, 0.5 * math.sin(0.8 * time)])
    pos_d = np.array([2.0, 0.0, 0.4 * math.cos(0.8 * time)])
    pos_dd = np.array([0.0, 0.0, -0.32 * math.sin(0.8 * time)])
    w_body = rot_s.T @ (phi_d * axis_s)
    v_body = rot_s.T @ pos_d
    ship = ShipState(
        pin.SE3(rot_s, pos),
        pin.Motion(v_body, w_body),
        pin.Motion(rot_s.T @ pos_dd - np.cross(w_body, v_body), rot_s.T @ (phi_dd * axis_s)),
    )
    return platform, ship


def test_power_balance_on_a_moving_ship(dynamics, plant_model):
    model, data = plant_model.model, plant_model.model.createData()

    def energy(time):
        platform, ship = _trajectory(time)
        tree = plant_model.tree_state(platform, ship)
        kinetic = pin.computeKineticEnergy(model, data, tree.q, tree.v)
        potential = pin.computePotentialEnergy(model, data, tree.q)
        return kinetic + potential

    h = 1e-4
    for time in (0.4, 1.7, 3.1):
        platform, ship = _trajectory(time)
        forces = dynamics.inverse_dynamics(platform, ship)
        tree = plant_model.tree_state(platform, ship)
        leg_rates = plant_model.tree_map(
            platform.pose_platform_in_ship, platform.twist
        ).jacobian @ (platform.twist.vector)
        actuator_power = forces @ leg_rates
        tau = pin.rnea(model, data, tree.q, tree.v, tree.a)
        ship_power = tau[plant_model.ship_v] @ tree.v[plant_model.ship_v]
        energy_rate = (energy(time + h) - energy(time - h)) / (2 * h)
        # E ~ 1e6 J (potential of 21 t moving 1 m); central difference O(h^2 E''') ~ 1e-2 W
        assert actuator_power + ship_power == pytest.approx(energy_rate, rel=1e-6, abs=0.5)
        assert abs(ship_power) > 1e3  # the test is not trivially balanced


# ---------------------------------------------------------------------------- coupling
def test_coupling_vanishes_with_ship_still_and_payload_at_rest(dynamics, plant_model):
    rng = np.random.default_rng(16)
    for _ in range(5):
        pose = random_pose(rng)
        task = dynamics.task_space_terms(pose, np.zeros(6), ShipState.at_rest())
        np.testing.assert_allclose(task.coupling, 0.0, atol=1e-9)
        # a still ship tilted: coupling is still zero, gravity changes direction
        tilted = ShipState(pin.SE3(rotation_from_rpy(0.1, 0.0, 0.0), np.zeros(3)))
        np.testing.assert_allclose(
            dynamics.task_space_terms(pose, np.zeros(6), tilted).coupling, 0.0, atol=1e-9
        )


def test_pure_roll_coupling_matches_finite_difference_inertial_acceleration(massless_model):
    """Platform locked to the rolling ship: the coupling is the payload's inertial wrench."""
    dyn = StewartDynamics(massless_model)
    payload = massless_model.params.payload
    pose = massless_model.neutral_pose()
    amplitude, omega = math.radians(8.0), 2 * math.pi * 0.1

    def ship_at(time):
        phi = amplitude * math.sin(omega * time)
        phi_d = amplitude * omega * math.cos(omega * time)
        phi_dd = -amplitude * omega**2 * math.sin(omega * time)
        rot = rotation_from_rpy(phi, 0.0, 0.0)
        return ShipState(
            pin.SE3(rot, np.zeros(3)),
            pin.Motion(np.zeros(3), np.array([phi_d, 0, 0])),
            pin.Motion(np.zeros(3), np.array([phi_dd, 0, 0])),
        )

    def com_in_world(time):
        ship = ship_at(time)
        return ship.pose_ship_in_world.act(pose.act(payload.com_in_platform))

    h = 1e-3
    for time in (0.7, 2.2, 4.0):
        ship = ship_at(time)
        task = dyn.task_space_terms(pose, np.zeros(6), ship)
        acc_world = (
            com_in_world(time + h) - 2 * com_in_world(time) + com_in_world(time - h)
        ) / h**2
        rotation = ship.pose_ship_in_world.rotation
        force_ship = payload.mass * (rotation.T @ acc_world)
        # the linear part of the coupling is m a_com in ship axes (O(h^2) error ~ 1e-6 relative)
        np.testing.assert_allclose(task.coupling[:3], force_ship, rtol=1e-5, atol=1e-2)
        assert np.linalg.norm(force_ship) > 100.0


# ---------------------------------------------------------------------------- payload
def test_payload_regressor_is_exact_for_another_payload(paper_model, plant_model):
    rng = np.random.default_rng(17)
    nominal = StewartDynamics(paper_model)
    plant = StewartDynamics(plant_model)
    theta_plant = payload_parameters(plant_model.params.payload)
    for _ in range(5):
        state, ship = random_platform_state(rng), random_ship_state(rng)
        regressor, rest = nominal.payload_regressor(state, ship)
        np.testing.assert_allclose(
            rest + regressor @ theta_plant,
            plant.inverse_dynamics(state, ship),
            rtol=1e-10,
            atol=1e-6,
        )
        # the nominal payload is reproduced as well
        theta_nominal = payload_parameters(paper_model.params.payload)
        np.testing.assert_allclose(
            rest + regressor @ theta_nominal, nominal.inverse_dynamics(state, ship), rtol=1e-10
        )


def test_dynamics_reject_non_finite_input(dynamics, plant_model):
    with pytest.raises(NonFiniteError):
        dynamics.forward_dynamics(plant_model.neutral_pose(), np.zeros(6), np.full(6, np.nan))
    with pytest.raises(NonFiniteError):
        dynamics.task_space_terms(plant_model.neutral_pose(), np.array([0, 0, np.inf, 0, 0, 0]))


# ---------------------------------------------------------------------------- properties
@pytest.mark.parametrize("space", ["task", "joint"])
def test_properties_1_and_2_on_the_closed_chain(dynamics, space):
    functions = (
        stewart_task_space_functions if space == "task" else stewart_joint_space_functions
    )(dynamics)
    rng = np.random.default_rng(18)
    for _ in range(6):
        pose, ship = random_pose(rng), random_ship_state(rng)
        velocity = rng.uniform(-0.3, 0.3, 6)
        report = check_properties(*functions, (pose, ship), velocity)
        assert report.property_1, report
        assert report.property_2, report
        assert report.min_eigenvalue > 0 and report.max_eigenvalue / report.min_eigenvalue < 1e6
        assert report.mdot_norm > 1.0  # dM/dt is not trivially zero
