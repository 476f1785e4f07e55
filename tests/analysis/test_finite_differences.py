"""The finite-difference Jacobian against functions whose Jacobian is known in closed form,
and its error estimate against the error it really makes."""

from __future__ import annotations

import numpy as np

from stewart_pin.analysis.finite_differences import jacobian

K = 1e8  # the cubic's curvature: a column whose sweep is dominated by truncation


def _f(x: np.ndarray) -> np.ndarray:
    """Column 0: d/dx0 = 1 + 3 K x0^2 (= 1 at 0, but K h^2 at a step h: the sweep's largest
    step sees 1e6 there); column 1: smooth (sin and exp, scale 1)."""
    return np.array([x[0] + K * x[0] ** 3 + np.sin(x[1]), 2.0 * x[0] + np.exp(x[1])])


def _true(x: np.ndarray) -> np.ndarray:
    return np.array([[1.0 + 3 * K * x[0] ** 2, np.cos(x[1])], [2.0, np.exp(x[1])]])


def test_the_error_estimate_bounds_the_real_error_of_each_column():
    x0 = np.array([0.0, 0.3])

    def fun(j, h):
        x = x0.copy()
        x[j] += h
        return _f(x)

    fd = jacobian(fun, np.ones(2))
    exact = _true(x0)
    real = np.linalg.norm(fd.matrix - exact, axis=0) / np.linalg.norm(exact, axis=0)
    # column 0: the central difference of x + K x^3 at h is (1 + K h^2, 2): at the sweep's
    # smallest step, 1e-5, it errs by K h^2 = 1e-2 relative (x K h^2 / |(1, 2)|); the change
    # from the step before (3e-5) is K (9e-10 - 1e-10) = 8e-2: the estimate bounds the error
    # (the ratio of 9 between squared steps) and is not divided by the 1e6 of the 0.1 step
    assert real[0] > 1e-3  # (the case where the estimate matters)
    assert real[0] <= fd.error[0] <= 20.0 * real[0]
    # column 1 (smooth): the plateau between truncation and rounding, an error near 1e-10
    assert real[1] < 1e-8 and fd.error[1] < 1e-7
    assert real[1] <= 10.0 * fd.error[1]


def test_a_linear_map_is_recovered_to_rounding_with_a_rounding_sized_estimate():
    """No truncation: what is left is rounding, eps |f| / h ~ 1e-16 * 1e4 / 0.03 = 3e-11 in
    every column, so ~1e-8 relative in the column of size 1e-3 (measured 2e-9 to 5e-8 over
    seeds; the estimate, rounding itself, follows it within a factor of a few)."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(4, 3)) * np.array([1e-3, 1.0, 1e4])  # columns of very different size
    x0 = rng.normal(size=3)

    def fun(j, h):
        x = x0.copy()
        x[j] += h
        return a @ x

    fd = jacobian(fun, np.ones(3))
    np.testing.assert_allclose(fd.matrix, a, rtol=1e-6)
    assert fd.error.max() < 1e-6
