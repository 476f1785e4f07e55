"""The compiled plant step against the library's own physics, computed the other way.

Over a very short step, RK4's increments are the state derivative: the platform acceleration
must be :meth:`StewartDynamics.forward_dynamics` (checked against Pinocchio's constrained
dynamics in ``tests/test_dynamics.py``) under the cylinders' forces, and the hydraulic rates
the plant's vectorised :meth:`HydraulicPlant.derivative_reference`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from stewart_helpers import random_pose, random_ship_state

from stewart_pin.dynamics import StewartDynamics
from stewart_pin.hydraulics import HydraulicParams, HydraulicPlant
from stewart_pin.kinematics import legs_and_jacobians
from stewart_pin.model import StewartModel
from stewart_pin.params import PlatformParams
from stewart_pin.simulation._step import (
    MECH_BIAS,
    MECH_BIAS_RATE,
    MECH_MASS_INV,
    MECH_MASS_INV_RATE,
    MECH_SIZE,
    MECH_VALID,
    StepStatus,
    plant_step,
)


def test_one_short_step_follows_forward_dynamics_and_the_hydraulics():
    params = PlatformParams.paper()
    geometry = params.geometry
    dynamics = StewartDynamics(StewartModel(params))
    plant = HydraulicPlant(HydraulicParams())
    rng = np.random.default_rng(12)
    # h: over a step the increments are the rates plus h/2 of their own rates; the chamber
    # pressures move at up to ~1e11 Pa/s here, so the force at ~1e9 N/s: h = 1e-9 s keeps that
    # term near 1e-6 of the accelerations, and rounding ((1e-16 x state) / h) below 1e-7
    h = 1e-9
    for _ in range(5):
        pose, ship = random_pose(rng), random_ship_state(rng)
        xi = rng.uniform(-0.05, 0.05, 6)
        legs, jac, _ = legs_and_jacobians(geometry, pose, xi)
        x = legs.lengths - params.legs.length_min
        v = jac @ xi
        hyd = plant.initial_state(
            rng.uniform(8e6, 16e6, 6), rng.uniform(1e6, 4e6, 6), rng.uniform(-3, 3, 6)
        )
        u = rng.uniform(-8.0, 8.0, 6)
        q_ship = pin.SE3ToXYZQUAT(ship.pose_ship_in_world)
        v_ship = ship.twist_ship_in_ship.vector
        a_ship = ship.acceleration_ship_in_ship.vector
        mass, bias = dynamics.tree_mass_and_bias(
            pose.rotation, pose.translation, xi, q_ship, v_ship, a_ship
        )
        outs = (np.empty((3, 3)), np.empty(3), np.empty(6), np.empty(24), np.empty(6),
                np.empty(6), np.empty(6))  # fmt: skip
        code = plant_step(
            geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform, pose.rotation,
            pose.translation, xi, hyd, u, dynamics.tree.G, mass, bias, dynamics.blocks, h,
            params.legs.length_min, plant.compiled_constants(), True, 0.0, 2e-3,
            np.zeros(MECH_SIZE), pose.translation.copy(), 20.0, 1.0, *outs,
        )  # fmt: skip
        assert code == StepStatus.SOUND
        rotation, translation, new_xi, new_hyd, lengths, rates, force = outs
        dhyd, expected_force = plant.derivative_reference(hyd, x, v, u)
        np.testing.assert_allclose(force, expected_force, rtol=1e-12)
        np.testing.assert_allclose(lengths, legs.lengths, rtol=1e-14)
        np.testing.assert_allclose(rates, v, rtol=1e-12, atol=1e-15)
        acceleration = dynamics.forward_dynamics(pose, xi, expected_force, ship)
        # rtol 1e-5: the step's O(h) term and rounding, both about 1e-6 (see h)
        np.testing.assert_allclose((new_xi - xi) / h, acceleration, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(
            (new_hyd - hyd) / h, dhyd, rtol=1e-5, atol=1e-6 * np.abs(dhyd).max()
        )
        # the pose moved along the twist
        np.testing.assert_allclose((translation - pose.translation) / h, xi[:3], atol=1e-6)
        omega = pin.log3(rotation @ pose.rotation.T) / h
        np.testing.assert_allclose(omega, xi[3:], atol=1e-6)


def test_between_evaluations_the_terms_are_extrapolated_from_the_last_one():
    """With ``evaluate`` False the step uses ``M_p^-1 + elapsed R_M`` and ``b_p + elapsed r_b``
    from the buffer: the acceleration over a very short step says so."""
    params = PlatformParams.paper()
    geometry = params.geometry
    dynamics = StewartDynamics(StewartModel(params))
    plant = HydraulicPlant(HydraulicParams())
    rng = np.random.default_rng(5)
    pose, ship = random_pose(rng), random_ship_state(rng)
    xi = rng.uniform(-0.05, 0.05, 6)
    hyd = plant.initial_state(np.full(6, 12e6), np.full(6, 2e6))
    u = np.zeros(6)
    q_ship = pin.SE3ToXYZQUAT(ship.pose_ship_in_world)
    mass_inv, bias = dynamics.mass_and_bias_raw(
        pose.rotation, pose.translation, xi, q_ship, ship.twist_ship_in_ship.vector,
        ship.acceleration_ship_in_ship.vector,
    )  # fmt: skip
    rate_mass = 0.3 * mass_inv  # [1/s]: arbitrary, large enough to see
    rate_bias = rng.uniform(-5e4, 5e4, 6)  # [N/s]
    mechanism = np.zeros(MECH_SIZE)
    mechanism[MECH_MASS_INV:MECH_BIAS] = mass_inv.ravel()
    mechanism[MECH_BIAS:MECH_MASS_INV_RATE] = bias
    mechanism[MECH_MASS_INV_RATE:MECH_BIAS_RATE] = rate_mass.ravel()
    mechanism[MECH_BIAS_RATE:MECH_VALID] = rate_bias
    mechanism[MECH_VALID] = 1.0
    elapsed, h = 1.5e-3, 1e-9
    nv = dynamics.model.nv
    outs = (np.empty((3, 3)), np.empty(3), np.empty(6), np.empty(24), np.empty(6), np.empty(6),
            np.empty(6))  # fmt: skip
    code = plant_step(
        geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform, pose.rotation,
        pose.translation, xi, hyd, u, dynamics.tree.G, np.zeros((nv, nv)), np.zeros(nv),
        dynamics.blocks, h, params.legs.length_min, plant.compiled_constants(), False, elapsed,
        2e-3, mechanism, pose.translation.copy(), 20.0, 1.0, *outs,
    )  # fmt: skip
    assert code == StepStatus.SOUND
    new_xi, force = outs[2], outs[6]
    _, jac, _ = legs_and_jacobians(geometry, pose, xi)
    expected = (mass_inv + elapsed * rate_mass) @ (jac.T @ force - (bias + elapsed * rate_bias))
    # rtol 1e-5 as in the test above (the step's O(h) term and rounding)
    np.testing.assert_allclose((new_xi - xi) / h, expected, rtol=1e-5, atol=1e-6)
    # ... and not the last evaluation held (the check can fail)
    held = mass_inv @ (jac.T @ force - bias)
    assert np.abs(expected - held).max() > 1e-3 * np.abs(held).max()  # (100x the tolerance)
