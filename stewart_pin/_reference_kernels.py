"""The compiled (numba) reference of :class:`stewart_pin.reference.ReferenceGenerator`: the
world-fixed platform's desired state relative to the ship and its legs (Eq. 14), for one ship
state or a block of them (see :mod:`stewart_pin.reference` for the formulas; the tests compare
the kernels with the generator's Pinocchio form).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kinematics_kernels import legs_into
from .small_linalg import cross

__all__ = [
    "reference_block_kernel",
    "reference_kernel",
]


@njit(cache=True)
def reference_kernel(base, top, rotation_wp, position_wp, rotation_ws, position_ws, twist_s, acc_s):
    """The world-fixed platform's desired state relative to the ship, and its legs (Eq. 14).

    Returns (rotation_sp, t, xi, xi_dot, lengths, rates, accelerations); see
    :mod:`stewart_pin.reference` for the formulas.
    """
    rotation, t, xi, xi_dot = np.empty((3, 3)), np.empty(3), np.empty(6), np.empty(6)
    lengths, rates, accelerations = np.empty(6), np.empty(6), np.empty(6)
    reference_into(  # (one layout for the callee: Pinocchio's rotations are F-ordered)
        base, top, rotation_wp, position_wp, np.ascontiguousarray(rotation_ws), position_ws,
        twist_s, acc_s, rotation, t, xi, xi_dot, lengths, rates, accelerations, np.empty((6, 3)),
        np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 6)), np.empty((6, 6)),
    )  # fmt: skip
    return rotation, t, xi, xi_dot, lengths, rates, accelerations


@njit(cache=True)
def reference_into(base, top, rotation_wp, position_wp, rotation_ws, position_ws, twist_s, acc_s,
                   rotation, t, xi, xi_dot, lengths, rates, accelerations, vectors, units, arms,
                   jac, jac_dot):  # fmt: skip
    """:func:`reference_kernel` into preallocated arrays (C-ordered): its outputs
    ``rotation`` (3, 3) ... ``accelerations`` (6,), then the legs' scratch ``vectors``,
    ``units``, ``arms`` (6, 3), ``jac``, ``jac_dot`` (6, 6) (:func:`legs_into`'s)."""
    for i in range(3):
        for j in range(3):
            rotation[i, j] = (
                rotation_ws[0, i] * rotation_wp[0, j]
                + rotation_ws[1, i] * rotation_wp[1, j]
                + rotation_ws[2, i] * rotation_wp[2, j]
            )
    d0 = position_wp[0] - position_ws[0]
    d1 = position_wp[1] - position_ws[1]
    d2 = position_wp[2] - position_ws[2]
    for i in range(3):
        t[i] = rotation_ws[0, i] * d0 + rotation_ws[1, i] * d1 + rotation_ws[2, i] * d2
    v0, v1, v2 = twist_s[0], twist_s[1], twist_s[2]
    w0, w1, w2 = twist_s[3], twist_s[4], twist_s[5]
    a0, a1, a2 = acc_s[0], acc_s[1], acc_s[2]
    b0, b1, b2 = acc_s[3], acc_s[4], acc_s[5]
    c = cross(w0, w1, w2, t[0], t[1], t[2])
    xi[0], xi[1], xi[2] = -v0 - c[0], -v1 - c[1], -v2 - c[2]
    xi[3], xi[4], xi[5] = -w0, -w1, -w2
    c1 = cross(b0, b1, b2, t[0], t[1], t[2])
    c2 = cross(w0, w1, w2, xi[0], xi[1], xi[2])
    xi_dot[0] = -a0 - c1[0] - c2[0]
    xi_dot[1] = -a1 - c1[1] - c2[1]
    xi_dot[2] = -a2 - c1[2] - c2[2]
    xi_dot[3], xi_dot[4], xi_dot[5] = -b0, -b1, -b2
    legs_into(base, top, rotation, t, xi, vectors, lengths, units, arms, jac, jac_dot)
    for i in range(6):
        rates[i] = 0.0
        accelerations[i] = 0.0
        for j in range(6):
            rates[i] += jac[i, j] * xi[j]
            accelerations[i] += jac[i, j] * xi_dot[j] + jac_dot[i, j] * xi[j]


@njit(cache=True)
def reference_block_kernel(base, top, rotation_wp, position_wp, rotations_ws, positions_ws,
                           twists_s, accelerations_s):  # fmt: skip
    """:func:`reference_kernel` over n ship states at once: returns (rotations_sp (n, 3, 3),
    t (n, 3), xi (n, 6), xi_dot (n, 6), lengths (n, 6), rates (n, 6), accelerations (n, 6)).
    Each state is written into its rows (:func:`reference_into`), with one set of the legs'
    scratch arrays for the block (a state's own allocations cost most of its time)."""
    n = rotations_ws.shape[0]
    rotations = np.empty((n, 3, 3))
    ts = np.empty((n, 3))
    xis = np.empty((n, 6))
    xi_dots = np.empty((n, 6))
    lengths = np.empty((n, 6))
    rates = np.empty((n, 6))
    accelerations = np.empty((n, 6))
    vectors, units, arms = np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 3))
    jac, jac_dot = np.empty((6, 6)), np.empty((6, 6))
    for k in range(n):
        reference_into(
            base, top, rotation_wp, position_wp, rotations_ws[k], positions_ws[k], twists_s[k],
            accelerations_s[k], rotations[k], ts[k], xis[k], xi_dots[k], lengths[k], rates[k],
            accelerations[k], vectors, units, arms, jac, jac_dot,
        )  # fmt: skip
    return rotations, ts, xis, xi_dots, lengths, rates, accelerations
