"""Compiled twin of the motion reference unit's sample (:meth:`MotionSensor._advance
<stewart_pin.ship.sensor.MotionSensor>`, numba): a run of the unit's samples in order, its
drifts, heave filter and last rate carried from one to the next. The noise comes in drawn
(the same keyed draws, ``default_rng([seed, k, 1])``, made in Python); the arithmetic is the
NumPy code's in plain loops (the rotation of the angles in closed form, where the NumPy code
asks Pinocchio), so the outputs agree to rounding (the tests state the bound)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = ["UnitConstants", "UnitOutputs", "UnitState", "TrueSamples", "unit_block"]

_G = 9.81  # gravity [m/s^2] along world z (down), as the sensor's _GRAVITY_IN_WORLD


class UnitConstants(NamedTuple):
    """The unit's fixed figures (:class:`~stewart_pin.ship.sensor.MotionSensorParams`)."""

    biases: np.ndarray  # (6, 3): position, angle, velocity, rate, acceleration, ang. accel.
    noises: np.ndarray  # (6,): the white noises' standard deviations, in that order
    resolutions: np.ndarray  # (4,): angle, rate, acceleration, position quanta (0: none)
    sigmas: np.ndarray  # (3,): angle, rate, acceleration bias instabilities
    decay: float  # exp(-dt / bias_correlation_time)
    dt: float  # the sample period [s]
    filtered: bool  # the heave from the accelerometers through the unit's high-pass
    differenced: bool  # the angular acceleration differenced from the rates
    phi: np.ndarray  # (3, 3) the heave filter's transition (zeros: none)
    g0: np.ndarray  # (3,) its input columns (linear input between samples)
    g1: np.ndarray  # (3,)
    wc: float  # its corner [rad/s] (0: none)


class UnitState(NamedTuple):
    """The unit's state, written in place (:meth:`MotionSensor.get_state`'s arrays)."""

    heave: np.ndarray  # (3, 3): [y; h; h'] per world axis
    drift: np.ndarray  # (3, 3): angle, rate, acceleration drifts
    last_rate: np.ndarray  # (3,)
    last_input: np.ndarray  # (3,)


class TrueSamples(NamedTuple):
    """The true motion at the run's sample instants (less the latency), C-ordered."""

    rotations: np.ndarray  # (r, 3, 3)
    rpy: np.ndarray  # (r, 3)
    positions: np.ndarray  # (r, 3)
    twists: np.ndarray  # (r, 6)
    accelerations: np.ndarray  # (r, 6)


class UnitOutputs(NamedTuple):
    """The unit's outputs of the run (what the kernel writes)."""

    rotations: np.ndarray  # (r, 3, 3)
    positions: np.ndarray  # (r, 3)
    twists: np.ndarray  # (r, 6)
    accelerations: np.ndarray  # (r, 6)


@njit(cache=True)
def _quantise(value, quantum):
    return value if quantum <= 0.0 else np.rint(value / quantum) * quantum


@njit(cache=True)
def _rotation(r, p, y, out):
    """``out`` (3, 3): ``Rz(y) Ry(p) Rx(r)``."""
    sr, cr, sp, cp, sy, cy = math.sin(r), math.cos(r), math.sin(p), math.cos(p), \
        math.sin(y), math.cos(y)  # fmt: skip
    out[0, 0], out[0, 1], out[0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    out[1, 0], out[1, 1], out[1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    out[2, 0], out[2, 1], out[2, 2] = -sp, cp * sr, cp * cr


@njit(cache=True)
def unit_block(constants, state, true, draws, first, out):
    """The unit's samples ``0..r-1`` of a run (``first``: the index of its power-up sample
    in the run, -1: none), from the true samples ``true`` and the draws ``draws`` (r, 27)
    (white noise 0-17, the drifts' innovations 18-26), into ``out``; ``state`` in place."""
    c = constants
    b, nz, res = c.biases, c.noises, c.resolutions
    root = math.sqrt(1.0 - c.decay * c.decay)
    rpy, w, a, u, v, position = np.empty(3), np.empty(3), np.empty(3), np.empty(3), \
        np.empty(3), np.empty(3)  # fmt: skip
    error, force, cross, p_ddot = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    measured, slow = np.empty((3, 3)), np.empty((3, 3))
    heave = state.heave
    for i in range(draws.shape[0]):
        noise = draws[i]
        is_first = i == first
        for axis in range(3):
            for row in range(3):
                fresh = noise[18 + 3 * axis + row]
                if is_first:
                    state.drift[axis, row] = c.sigmas[axis] * fresh
                else:
                    state.drift[axis, row] = (
                        c.decay * state.drift[axis, row] + root * c.sigmas[axis] * fresh
                    )
        rotation = true.rotations[i]
        vt, wt, at = true.twists[i, :3], true.twists[i, 3:], true.accelerations[i, :3]
        for j in range(3):
            rpy[j] = _quantise(
                true.rpy[i, j] + b[1, j] + state.drift[0, j] + nz[1] * noise[3 + j], res[0]
            )
            w[j] = _quantise(
                wt[j] + b[3, j] + state.drift[1, j] + nz[3] * noise[9 + j], res[1]
            )
            error[j] = b[4, j] + state.drift[2, j] + nz[4] * noise[12 + j]
        _rotation(rpy[0], rpy[1], rpy[2], measured)
        cross[0] = wt[1] * vt[2] - wt[2] * vt[1]
        cross[1] = wt[2] * vt[0] - wt[0] * vt[2]
        cross[2] = wt[0] * vt[1] - wt[1] * vt[0]
        for j in range(3):
            p_ddot[j] = (rotation[j, 0] * (at[0] + cross[0]) + rotation[j, 1] * (at[1] + cross[1])
                         + rotation[j, 2] * (at[2] + cross[2]))  # fmt: skip
        for j in range(3):  # the specific force (body axes), the unit's error on it
            force[j] = (rotation[0, j] * p_ddot[0] + rotation[1, j] * p_ddot[1]
                        + rotation[2, j] * (p_ddot[2] - _G)) + error[j]  # fmt: skip
        for j in range(3):
            u[j] = (measured[j, 0] * force[0] + measured[j, 1] * force[1]
                    + measured[j, 2] * force[2]) + (_G if j == 2 else 0.0)  # fmt: skip
            leak = force[j] + measured[2, j] * _G - (at[j] + cross[j] + error[j])
            a[j] = _quantise(at[j] + error[j] + leak, res[2])
        if c.filtered:
            if is_first:  # settled on the slow part of its input error
                _rotation(true.rpy[i, 0] + b[1, 0] + state.drift[0, 0],
                          true.rpy[i, 1] + b[1, 1] + state.drift[0, 1],
                          true.rpy[i, 2] + b[1, 2] + state.drift[0, 2], slow)  # fmt: skip
                for j in range(3):
                    slow_error = b[4, j] + state.drift[2, j]
                    force[j] = (rotation[0, j] * p_ddot[0] + rotation[1, j] * p_ddot[1]
                                + rotation[2, j] * (p_ddot[2] - _G)) + slow_error  # fmt: skip
                for j in range(3):
                    u_slow = (slow[j, 0] * force[0] + slow[j, 1] * force[1]
                              + slow[j, 2] * force[2])  # fmt: skip
                    heave[0, j] = (u_slow + (_G if j == 2 else 0.0) - p_ddot[j]) / c.wc**3
                    heave[1, j] = true.positions[i, j]
                    heave[2, j] = (rotation[j, 0] * vt[0] + rotation[j, 1] * vt[1]
                                   + rotation[j, 2] * vt[2])  # fmt: skip
            else:
                for col in range(3):
                    y0, y1, y2 = heave[0, col], heave[1, col], heave[2, col]
                    before, change = state.last_input[col], u[col] - state.last_input[col]
                    for row in range(3):
                        heave[row, col] = (c.phi[row, 0] * y0 + c.phi[row, 1] * y1
                                           + c.phi[row, 2] * y2) + c.g0[row] * before \
                            + c.g1[row] * change  # fmt: skip
            for j in range(3):
                state.last_input[j] = u[j]
            for j in range(3):
                position[j] = heave[1, j] + b[0, j] + nz[0] * noise[j]
            for j in range(3):
                along = (measured[0, j] * heave[2, 0] + measured[1, j] * heave[2, 1]
                         + measured[2, j] * heave[2, 2])  # fmt: skip
                v[j] = along + b[2, j] + nz[2] * noise[6 + j]
        else:
            for j in range(3):
                position[j] = true.positions[i, j] + b[0, j] + nz[0] * noise[j]
                v[j] = vt[j] + b[2, j] + nz[2] * noise[6 + j]
        for j in range(3):
            out.positions[i, j] = _quantise(position[j], res[3])
            if c.differenced:
                wd = 0.0 if is_first else (w[j] - state.last_rate[j]) / c.dt
            else:
                wd = true.accelerations[i, 3 + j] + b[5, j] + nz[5] * noise[15 + j]
            out.twists[i, j], out.twists[i, 3 + j] = v[j], w[j]
            out.accelerations[i, j], out.accelerations[i, 3 + j] = a[j], wd
            for k in range(3):
                out.rotations[i, j, k] = measured[j, k]
        for j in range(3):
            state.last_rate[j] = w[j]
