"""The property checker validated on open-chain robots first (issue 3).

example-robot-data: the PyPI package ``example-robot-data`` 6.x ships only the robot files; its
Python loader is ``example-robot-data-loaders`` (which pins the data at 5.0.0). We depend on the
loader package, because ``example_robot_data.load(name)`` is what users and Pinocchio's own
examples call, and the 5.0.0 robots (UR5, Panda) are all these checks need.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.properties import check_properties, pinocchio_functions

example_robot_data = pytest.importorskip("example_robot_data")


def _random_q(model: pin.Model, rng: np.random.Generator) -> np.ndarray:
    """A configuration within the limits (some limits are [0, 0] or infinite: clip to +-pi)."""
    lower = np.maximum(model.lowerPositionLimit, -np.pi)
    upper = np.minimum(model.upperPositionLimit, np.pi)
    upper = np.where(upper > lower, upper, lower + 1.0)
    return pin.normalize(model, rng.uniform(lower, upper))


@pytest.fixture(scope="module", params=["ur5", "panda"])
def robot_model(request):
    return example_robot_data.load(request.param).model


def test_checker_passes_on_open_chains(robot_model):
    rng = np.random.default_rng(20)
    functions = pinocchio_functions(robot_model)
    for _ in range(5):
        q = _random_q(robot_model, rng)
        v = rng.uniform(-1.0, 1.0, robot_model.nv)
        report = check_properties(*functions, q, v)
        assert report.property_1 and report.property_2, report


def test_checker_fails_on_a_wrong_coriolis_matrix_with_the_right_product(robot_model):
    """C' = C + a b^T with b orthogonal to v gives C' v = C v, but breaks skew-symmetry."""
    rng = np.random.default_rng(21)
    mass, coriolis, integrate = pinocchio_functions(robot_model)
    q = _random_q(robot_model, rng)
    v = rng.uniform(-1.0, 1.0, robot_model.nv)
    a = rng.normal(size=robot_model.nv)
    b = rng.normal(size=robot_model.nv)
    b -= v * (b @ v) / (v @ v)
    scale = np.linalg.norm(coriolis(q, v))

    def wrong(q_, v_):
        return coriolis(q_, v_) + scale * np.outer(a, b) / np.linalg.norm(np.outer(a, b))

    np.testing.assert_allclose(wrong(q, v) @ v, coriolis(q, v) @ v, atol=1e-10 * scale)
    report = check_properties(mass, wrong, integrate, q, v)
    assert report.property_1
    assert not report.property_2
    assert report.skew_residual > 1e-2


def test_checker_fails_on_a_non_symmetric_or_indefinite_mass(robot_model):
    rng = np.random.default_rng(22)
    mass, coriolis, integrate = pinocchio_functions(robot_model)
    q = _random_q(robot_model, rng)
    v = rng.uniform(-1.0, 1.0, robot_model.nv)

    def skewed(q_):
        m = mass(q_)
        m[0, -1] += 0.1 * np.abs(m).max()
        return m

    def indefinite(q_):
        m = mass(q_)
        return m - 2.0 * np.linalg.eigvalsh(m).max() * np.eye(m.shape[0])

    assert not check_properties(skewed, coriolis, integrate, q, v).property_1
    assert not check_properties(indefinite, coriolis, integrate, q, v).property_1
