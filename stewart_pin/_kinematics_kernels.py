"""The compiled (numba) leg kinematics of :mod:`.kinematics`: inverse kinematics (Eq. 2), the
leg Jacobian (Eq. 4) and its rate, for six legs in one pass.

:func:`~stewart_pin.kinematics.legs_and_jacobians` runs :func:`legs_kernel`; the RK4 step, the
tree map and the reference call :func:`legs_into` and :func:`leg_lengths_into` on preallocated
arrays. The tests compare them with Pinocchio's frames and the NumPy formulas.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .small_linalg import cross

__all__ = [
    "leg_lengths_into",
    "legs_into",
    "legs_kernel",
]


@njit(cache=True)
def legs_kernel(base, top, rotation, translation, xi):
    """IK (Eq. 2), J (Eq. 4) and dJ/dt for a pose and a twist, all in ship axes.

    Returns (vectors, lengths, units, arms, jac, jac_dot).
    """
    vectors = np.empty((6, 3))
    lengths = np.empty(6)
    units = np.empty((6, 3))
    arms = np.empty((6, 3))
    jac = np.empty((6, 6))
    jac_dot = np.empty((6, 6))
    rotation_c = np.ascontiguousarray(rotation)  # one layout for legs_into (Pinocchio's is F)
    legs_into(base, top, rotation_c, translation, xi, vectors, lengths, units, arms, jac, jac_dot)
    return vectors, lengths, units, arms, jac, jac_dot


@njit(cache=True)
def leg_lengths_into(base, top, rotation, translation, lengths):
    """Only the leg lengths of :func:`legs_into` at a pose [m], into ``lengths``."""
    scratch = np.empty((6, 3))
    jac = np.empty((6, 6))
    legs_into(base, top, rotation, translation, np.zeros(6), scratch, lengths, np.empty((6, 3)),
              np.empty((6, 3)), jac, np.empty((6, 6)))  # fmt: skip


@njit(cache=True)
def legs_into(base, top, rotation, translation, xi, vectors, lengths, units, arms, jac, jac_dot):
    """:func:`legs_kernel` writing into preallocated arrays."""
    w0, w1, w2 = xi[3], xi[4], xi[5]
    for k in range(6):
        r0 = rotation[0, 0] * top[k, 0] + rotation[0, 1] * top[k, 1] + rotation[0, 2] * top[k, 2]
        r1 = rotation[1, 0] * top[k, 0] + rotation[1, 1] * top[k, 1] + rotation[1, 2] * top[k, 2]
        r2 = rotation[2, 0] * top[k, 0] + rotation[2, 1] * top[k, 1] + rotation[2, 2] * top[k, 2]
        arms[k, 0], arms[k, 1], arms[k, 2] = r0, r1, r2
        l0 = r0 + translation[0] - base[k, 0]
        l1 = r1 + translation[1] - base[k, 1]
        l2 = r2 + translation[2] - base[k, 2]
        vectors[k, 0], vectors[k, 1], vectors[k, 2] = l0, l1, l2
        length = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
        lengths[k] = length
        n0, n1, n2 = l0 / length, l1 / length, l2 / length
        units[k, 0], units[k, 1], units[k, 2] = n0, n1, n2
        c0, c1, c2 = cross(r0, r1, r2, n0, n1, n2)
        jac[k, 0], jac[k, 1], jac[k, 2] = n0, n1, n2
        jac[k, 3], jac[k, 4], jac[k, 5] = c0, c1, c2
        rd0, rd1, rd2 = cross(w0, w1, w2, r0, r1, r2)
        ld0, ld1, ld2 = xi[0] + rd0, xi[1] + rd1, xi[2] + rd2
        along = n0 * ld0 + n1 * ld1 + n2 * ld2
        nd0 = (ld0 - n0 * along) / length
        nd1 = (ld1 - n1 * along) / length
        nd2 = (ld2 - n2 * along) / length
        a0, a1, a2 = cross(rd0, rd1, rd2, n0, n1, n2)
        b0, b1, b2 = cross(r0, r1, r2, nd0, nd1, nd2)
        jac_dot[k, 0], jac_dot[k, 1], jac_dot[k, 2] = nd0, nd1, nd2
        jac_dot[k, 3], jac_dot[k, 4], jac_dot[k, 5] = a0 + b0, a1 + b1, a2 + b2
