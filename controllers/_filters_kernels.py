"""Compiled (numba) update of :class:`controllers.filters.SecondOrderTracker` (an alpha-beta
tracker with a known input), tested through the tracker (tests/controllers/test_filters.py:
its error poles, an exact estimate with the known acceleration, a ramp without steady error).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "tracker_update_into",
    "tracker_update",
    "tracker_update_mean_input",
]


@njit(cache=True)
def tracker_update_mean_input(position, rate, measurement, dt, input_a, input_b, alpha,
                              beta_over_dt):  # fmt: skip
    """:func:`tracker_update` with the known input ``(input_a + input_b) / 2`` (the mean of
    the input at the sample's two ends), without forming it."""
    n = position.shape[0]
    x = np.empty(n)
    v = np.empty(n)
    half = 0.5 * dt * dt
    for i in range(n):
        a = 0.5 * (input_a[i] + input_b[i])
        xp = position[i] + dt * rate[i] + half * a
        r = measurement[i] - xp
        x[i] = xp + alpha * r
        v[i] = rate[i] + dt * a + beta_over_dt * r
    return x, v


@njit(cache=True)
def tracker_update(position, rate, measurement, dt, acceleration, alpha, beta_over_dt):
    """One sample of :class:`controllers.filters.SecondOrderTracker` (new arrays).

    ``acceleration`` is the known input (zeros when there is none).
    """
    n = position.shape[0]
    x = np.empty(n)
    v = np.empty(n)
    half = 0.5 * dt * dt
    for i in range(n):
        a = acceleration[i]
        xp = position[i] + dt * rate[i] + half * a
        r = measurement[i] - xp
        x[i] = xp + alpha * r
        v[i] = rate[i] + dt * a + beta_over_dt * r
    return x, v


@njit(cache=True)
def tracker_update_into(position, rate, measurement, dt, input_a, input_b, mean_input, alpha,
                        beta_over_dt):  # fmt: skip
    """:func:`tracker_update_mean_input` (``mean_input``) or :func:`tracker_update` with the
    known input ``input_b``, in place (the compiled loop's observer; the same arithmetic)."""
    half = 0.5 * dt * dt
    for i in range(position.shape[0]):
        a = 0.5 * (input_a[i] + input_b[i]) if mean_input else input_b[i]
        xp = position[i] + dt * rate[i] + half * a
        r = measurement[i] - xp
        position[i] = xp + alpha * r
        rate[i] = rate[i] + dt * a + beta_over_dt * r
