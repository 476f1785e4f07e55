"""The compiled kernels against their plain counterparts."""

from __future__ import annotations

import numpy as np
from numpy_reference import legs_numpy
from stewart_helpers import random_pose

from stewart_pin.hydraulics import HydraulicParams, HydraulicPlant
from stewart_pin.kinematics import inverse_kinematics, leg_jacobian_derivative, legs_kernel


def test_legs_kernel_matches_numpy(paper_params):
    geometry = paper_params.geometry
    rng = np.random.default_rng(30)
    for _ in range(10):
        pose = random_pose(rng)
        xi = rng.uniform(-0.5, 0.5, 6)
        vectors, lengths, units, arms, jac, jac_dot = legs_kernel(
            geometry.base_hinges_in_ship,
            geometry.platform_hinges_in_platform,
            pose.rotation,
            pose.translation,
            xi,
        )
        ref_vectors, ref_lengths, ref_units, ref_arms = legs_numpy(
            geometry, pose.rotation, pose.translation
        )
        np.testing.assert_allclose(vectors, ref_vectors, atol=1e-15)
        np.testing.assert_allclose(lengths, ref_lengths, atol=1e-15)
        np.testing.assert_allclose(units, ref_units, atol=1e-15)
        np.testing.assert_allclose(arms, ref_arms, atol=1e-15)
        legs = inverse_kinematics(geometry, pose)
        np.testing.assert_allclose(jac, legs.jacobian(), atol=1e-15)
        # dJ/dt: the NumPy form is checked against finite differences in test_kinematics
        np.testing.assert_allclose(jac_dot, leg_jacobian_derivative(legs, xi), atol=1e-14)


def test_compiled_hydraulics_match_the_vectorised_reference():
    """The compiled equations (what the plant and the simulator run) against the plant's
    vectorised NumPy form of the same model."""
    rng = np.random.default_rng(31)
    for params in (HydraulicParams(), HydraulicParams().replace(spool_dynamics=False)):
        plant = HydraulicPlant(params)
        for _ in range(50):
            state = np.concatenate(
                [rng.uniform(-1e6, 30e6, 12), rng.uniform(-12, 12, 6), rng.uniform(-500, 500, 6)]
            )
            x = rng.uniform(-0.02, 0.62, 6)
            v = rng.uniform(-1.0, 1.0, 6)
            u = rng.uniform(-15.0, 15.0, 6)
            expected, expected_force = plant.derivative_reference(state, x, v, u)
            got, force = plant.derivative(state, x, v, u)
            np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-9)
            np.testing.assert_allclose(force, expected_force, rtol=1e-13, atol=1e-9)


def test_the_state_check_names_each_problem_of_a_state():
    """Each bound broken alone gives its status (twist bound 20, offset bound 1 m)."""
    from stewart_pin.simulation._step import StepStatus, state_check

    xi, hyd, neutral = np.zeros(6), np.full(24, 1e7), np.array([0.0, 0.0, 2.0])

    def check(xi=xi, hyd=hyd, translation=neutral):
        return StepStatus(state_check(xi, hyd, translation, neutral, 20.0, 1.0))

    assert check() is StepStatus.SOUND
    assert check(hyd=np.where(np.arange(24) == 5, np.nan, hyd)) is StepStatus.NON_FINITE
    assert check(xi=np.array([0.0, 0.0, 0.0, 0.0, 20.5, 0.0])) is StepStatus.TWIST_ABOVE_BOUND
    assert check(translation=neutral + [0.0, 1.01, 0.0]) is StepStatus.FAR_FROM_NEUTRAL
    assert [int(s) for s in StepStatus] == [0, 1, 2, 3, 4]  # the codes of the series' notes
