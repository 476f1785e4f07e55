"""Compiled twin of :func:`stewart_pin.ship.motion.state_from_coordinates_reference` (numba):
one instant's ship pose, body twist and body acceleration from the source's coordinates."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "SHIP_ROTATION",
    "SHIP_POSITION",
    "SHIP_TWIST",
    "SHIP_ACCELERATION",
    "SHIP_SIZE",
    "ship_state_into",
    "ship_state_kernel",
]

# entries of the row :func:`ship_state_kernel` returns
SHIP_ROTATION, SHIP_POSITION, SHIP_TWIST, SHIP_ACCELERATION, SHIP_SIZE = 0, 9, 12, 18, 24


@njit(cache=True)
def ship_state_into(q, qd, qdd, centre, out):
    """:func:`ship_state_kernel` into the row ``out`` (``SHIP_SIZE``,) given (no allocation:
    the estimator's block writes one per controller sample); returns ``finite``."""
    r, p, yw = q[3], q[4], q[5]
    dr, dp, dy = qd[3], qd[4], qd[5]
    ddr, ddp, ddy = qdd[3], qdd[4], qdd[5]
    cx, cy, cz = centre[0], centre[1], centre[2]
    sr, cr, sp, cp = math.sin(r), math.cos(r), math.sin(p), math.cos(p)
    sy, cyw = math.sin(yw), math.cos(yw)
    r00 = cyw * cp
    r01 = cyw * sp * sr - sy * cr
    r02 = cyw * sp * cr + sy * sr
    r10 = sy * cp
    r11 = sy * sp * sr + cyw * cr
    r12 = sy * sp * cr - cyw * sr
    r20 = -sp
    r21 = cp * sr
    r22 = cp * cr
    wx, wy, wz = dr - sp * dy, cr * dp + sr * cp * dy, -sr * dp + cr * cp * dy
    ax_ = ddr - sp * ddy - cp * dp * dy
    ay_ = cr * ddp - sr * dr * dp + sr * cp * ddy + cr * cp * dr * dy - sr * sp * dp * dy
    az_ = -sr * ddp - cr * dr * dp + cr * cp * ddy - sr * cp * dr * dy - cr * sp * dp * dy
    # v_C = R^T p', R^T p''
    vx = r00 * qd[0] + r10 * qd[1] + r20 * qd[2]
    vy = r01 * qd[0] + r11 * qd[1] + r21 * qd[2]
    vz = r02 * qd[0] + r12 * qd[1] + r22 * qd[2]
    lx = r00 * qdd[0] + r10 * qdd[1] + r20 * qdd[2]
    ly = r01 * qdd[0] + r11 * qdd[1] + r21 * qdd[2]
    lz = r02 * qdd[0] + r12 * qdd[1] + r22 * qdd[2]
    # a_C = R^T p'' - w x v_C ;  ship frame: v = v_C - w x c, a = a_C - w' x c
    acx = lx - (wy * vz - wz * vy)
    acy = ly - (wz * vx - wx * vz)
    acz = lz - (wx * vy - wy * vx)
    out[SHIP_ROTATION], out[SHIP_ROTATION + 1], out[SHIP_ROTATION + 2] = r00, r01, r02
    out[SHIP_ROTATION + 3], out[SHIP_ROTATION + 4], out[SHIP_ROTATION + 5] = r10, r11, r12
    out[SHIP_ROTATION + 6], out[SHIP_ROTATION + 7], out[SHIP_ROTATION + 8] = r20, r21, r22
    out[SHIP_POSITION] = q[0] + centre[0] - (r00 * cx + r01 * cy + r02 * cz)
    out[SHIP_POSITION + 1] = q[1] + centre[1] - (r10 * cx + r11 * cy + r12 * cz)
    out[SHIP_POSITION + 2] = q[2] + centre[2] - (r20 * cx + r21 * cy + r22 * cz)
    out[SHIP_TWIST] = vx - (wy * cz - wz * cy)
    out[SHIP_TWIST + 1] = vy - (wz * cx - wx * cz)
    out[SHIP_TWIST + 2] = vz - (wx * cy - wy * cx)
    out[SHIP_TWIST + 3], out[SHIP_TWIST + 4], out[SHIP_TWIST + 5] = wx, wy, wz
    out[SHIP_ACCELERATION] = acx - (ay_ * cz - az_ * cy)
    out[SHIP_ACCELERATION + 1] = acy - (az_ * cx - ax_ * cz)
    out[SHIP_ACCELERATION + 2] = acz - (ax_ * cy - ay_ * cx)
    out[SHIP_ACCELERATION + 3] = ax_
    out[SHIP_ACCELERATION + 4] = ay_
    out[SHIP_ACCELERATION + 5] = az_
    total = 0.0
    for k in range(SHIP_SIZE):
        total += out[k]
    return math.isfinite(total)


@njit(cache=True)
def ship_state_kernel(q, qd, qdd, centre):
    """``(row, finite)``: the rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (row-major), the origin's
    position [m], the body twist and the body acceleration (linear, angular; ship axes) of the
    ship frame whose motion centre ``centre`` (ship axes) follows the coordinates ``q, q',
    q''`` (x, y, z, roll, pitch, yaw and their rates), laid out as ``SHIP_*``; ``finite``:
    every entry finite. The formulas of
    :func:`~stewart_pin.ship.motion.state_from_coordinates_reference`
    (:func:`ship_state_into` on a new row)."""
    out = np.empty(SHIP_SIZE)
    finite = ship_state_into(q, qd, qdd, centre, out)
    return out, finite
