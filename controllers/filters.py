"""Sensor-side filters of the controllers: the leg-velocity observer and the command filter.

Both are one discrete second-order tracker (an alpha-beta filter with an optional known
acceleration input), exactly discretised so that its error poles are those of the continuous

    s^2 + 2 zeta w s + w^2,      w = 2 pi f_b,

at any sample period ``dt``. One sample, with measurement ``y`` and known acceleration ``a``
(zero when there is none)::

    predict:  x- = x + dt v + dt^2 a / 2          v- = v + dt a
    correct:  r = y - x-      x = x- + alpha r     v = v- + (beta / dt) r

The error matrix ``(I - K H) F`` has the characteristic polynomial
``z^2 - (2 - alpha - beta) z + (1 - alpha)``; matching it to the poles ``exp(s dt)`` gives

    alpha = 1 - exp(-2 zeta w dt)
    beta  = 1 + exp(-2 zeta w dt) - 2 exp(-zeta w dt) c,
    c = cos(w sqrt(1 - zeta^2) dt) (zeta < 1), 1 (zeta = 1), cosh(w sqrt(zeta^2 - 1) dt) (zeta > 1)

so that ``alpha -> 2 zeta w dt`` and ``beta / dt^2 -> w^2`` as ``dt -> 0`` (the continuous
observer ``x' = v + 2 zeta w (y - x)``, ``v' = a + w^2 (y - x)``).

**Leg-velocity observer.** A real controller measures leg lengths, not rates. The observer runs
on the measured lengths with the *reference* leg acceleration ``l_ddot_d`` (known from the motion
sensor through Eq. 14) as its input ``a`` (trapezoid of the previous and the current sample). The
estimate is then exact for the reference motion and only the tracking error's rate is filtered:
``v_hat = l_dot_d + H(s) e_dot`` with ``H(s) = (2 zeta w s + w^2) / (s^2 + 2 zeta w s + w^2)``, a
low-pass of bandwidth ``f_b`` on ``e_dot``. Without the feedforward the whole leg rate goes
through ``H`` (a lag of about ``2 zeta / w`` on the reference rate too). Default 50 Hz, zeta 0.8.

**Command filter.** The same tracker, without input, on the virtual control ``x_3d``; its rate
state is the ``dx_3d/dt`` that Eq. (26) needs (a second-order tracking differentiator: it tracks
a ramp with no steady error and lags a general signal by about ``2 zeta / w``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stewart_pin.params.base import Params, option, quantity

from ._filters_kernels import tracker_update, tracker_update_mean_input

__all__ = ["SecondOrderTracker", "VelocityObserverParams", "CommandFilterParams", "tracker_gains"]


def tracker_gains(bandwidth: float, damping: float, dt: float) -> tuple[float, float]:
    """(alpha, beta) of the exactly discretised tracker (see the module docstring).

    Args:
        bandwidth: f_b [Hz] (natural frequency of the error poles).
        damping: zeta [1].
        dt: sample period [s].
    """
    w = 2.0 * math.pi * bandwidth
    decay = math.exp(-damping * w * dt)
    if damping < 1.0:
        c = math.cos(w * math.sqrt(1.0 - damping * damping) * dt)
    elif damping == 1.0:
        c = 1.0
    else:
        c = math.cosh(w * math.sqrt(damping * damping - 1.0) * dt)
    alpha = 1.0 - decay * decay
    beta = 1.0 + decay * decay - 2.0 * decay * c
    return alpha, beta


class SecondOrderTracker:
    """A vector of independent second-order trackers (state: position ``x`` and rate ``v``).

    Args:
        bandwidth: f_b [Hz].
        damping: zeta [1].
        size: number of channels.
    """

    def __init__(self, bandwidth: float, damping: float, size: int = 6) -> None:
        self.bandwidth = float(bandwidth)
        self.damping = float(damping)
        self.size = int(size)
        self._dt = float("nan")
        self._alpha = self._beta_over_dt = 0.0
        self.position = np.zeros(self.size)
        self.rate = np.zeros(self.size)
        self.initialized = False
        self._no_input = np.zeros(self.size)

    def reset(self, position: np.ndarray | None = None, rate: np.ndarray | None = None) -> None:
        """Start over; with ``position`` the tracker starts there (rate default zero)."""
        if position is None:
            self.position = np.zeros(self.size)
            self.rate = np.zeros(self.size)
            self.initialized = False
            return
        self.position = np.array(position, dtype=float)
        self.rate = np.zeros(self.size) if rate is None else np.array(rate, dtype=float)
        self.initialized = True

    def _gains(self, dt: float) -> tuple[float, float]:
        if dt != self._dt:
            alpha, beta = tracker_gains(self.bandwidth, self.damping, dt)
            self._dt, self._alpha, self._beta_over_dt = dt, alpha, beta / dt
        return self._alpha, self._beta_over_dt

    def update_mean_input(
        self, measurement: np.ndarray, dt: float, input_a: np.ndarray, input_b: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`update` with the known input ``(input_a + input_b) / 2`` (float arrays)."""
        alpha, beta_over_dt = self._gains(dt)
        self.position, self.rate = tracker_update_mean_input(
            self.position, self.rate, measurement, dt, input_a, input_b, alpha, beta_over_dt
        )
        return self.position, self.rate

    def update(
        self, measurement: np.ndarray, dt: float, acceleration: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One sample; returns (position estimate, rate estimate) (new arrays)."""
        alpha, beta_over_dt = self._gains(dt)
        if acceleration is None:
            acceleration = self._no_input
        self.position, self.rate = tracker_update(
            self.position,
            self.rate,
            np.asarray(measurement, dtype=float),
            dt,
            np.asarray(acceleration, dtype=float),
            alpha,
            beta_over_dt,
        )
        return self.position, self.rate


@dataclass(frozen=True, eq=False)
class VelocityObserverParams(Params):
    """The leg-velocity observer on the measured leg lengths (see :mod:`controllers.filters`)."""

    bandwidth: float = quantity(
        50.0,
        unit="Hz",
        doc="natural frequency of the observer's error poles",
        min=0.0,
        min_exclusive=True,
    )
    damping: float = quantity(
        0.8,
        unit="1",
        doc="damping ratio of the observer's error poles",
        min=0.0,
        min_exclusive=True,
    )
    reference_feedforward: bool = option(
        True,
        doc="drive the observer with the reference leg acceleration (Eq. 14)",
        choices=(True, False),
    )


@dataclass(frozen=True, eq=False)
class CommandFilterParams(Params):
    """The tracking differentiator that gives dx_3d/dt (see :mod:`controllers.filters`)."""

    bandwidth: float = quantity(
        50.0,
        unit="Hz",
        doc="natural frequency of the command filter",
        min=0.0,
        min_exclusive=True,
    )
    damping: float = quantity(
        1.0, unit="1", doc="damping ratio of the command filter", min=0.0, min_exclusive=True
    )
