"""The second-order tracker (leg-velocity observer and command filter)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.filters import SecondOrderTracker, tracker_gains


@pytest.mark.parametrize("damping", [0.5, 0.8, 1.0, 1.5])
def test_error_poles_are_the_continuous_poles_sampled(damping):
    bandwidth, dt = 50.0, 1e-3
    alpha, beta = tracker_gains(bandwidth, damping, dt)
    error_matrix = np.array([[1 - alpha, (1 - alpha) * dt], [-beta / dt, 1 - beta]])
    w = 2 * math.pi * bandwidth
    poles_s = np.roots([1.0, 2 * damping * w, w * w])
    z = np.exp(poles_s * dt)
    # same characteristic polynomial (trace and determinant; robust for the double pole)
    assert np.trace(error_matrix) == pytest.approx(float(np.real(z.sum())), abs=1e-12)
    assert np.linalg.det(error_matrix) == pytest.approx(float(np.real(z.prod())), abs=1e-12)


def test_gains_tend_to_the_continuous_observer():
    bandwidth, damping, dt = 20.0, 0.8, 1e-6
    alpha, beta = tracker_gains(bandwidth, damping, dt)
    w = 2 * math.pi * bandwidth
    assert alpha / dt == pytest.approx(2 * damping * w, rel=1e-3)
    assert beta / dt**2 == pytest.approx(w * w, rel=1e-3)


def test_known_acceleration_makes_the_estimate_exact():
    """A constant-acceleration motion with the acceleration fed forward: no error at all."""
    dt, a = 1e-3, np.linspace(-2.0, 2.0, 6)
    x0, v0 = np.ones(6), np.linspace(0.1, -0.1, 6)
    tracker = SecondOrderTracker(50.0, 0.8)
    tracker.reset(x0, v0)
    for k in range(1, 200):
        t = k * dt
        x, v = tracker.update(x0 + v0 * t + 0.5 * a * t * t, dt, a)
    np.testing.assert_allclose(v, v0 + a * t, atol=1e-10)
    np.testing.assert_allclose(x, x0 + v0 * t + 0.5 * a * t * t, atol=1e-12)


def test_ramp_is_differentiated_without_steady_error():
    dt = 1e-3
    tracker = SecondOrderTracker(50.0, 1.0)
    tracker.reset(np.zeros(6), np.zeros(6))
    slope = np.arange(6.0)
    for k in range(1, 400):
        _, v = tracker.update(slope * k * dt, dt)
    np.testing.assert_allclose(v, slope, atol=1e-6)
