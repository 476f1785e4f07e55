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
    "ship_state_kernel",
]

# entries of the row :func:`ship_state_kernel` returns
SHIP_ROTATION, SHIP_POSITION, SHIP_TWIST, SHIP_ACCELERATION, SHIP_SIZE = 0, 9, 12, 18, 24


@njit(cache=True)
def ship_state_kernel(q, qd, qdd, centre):
    """``(row, finite)``: the rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (row-major), the origin's
    position [m], the body twist and the body acceleration (linear, angular; ship axes) of the
    ship frame whose motion centre ``centre`` (ship axes) follows the coordinates ``q, q',
    q''`` (x, y, z, roll, pitch, yaw and their rates), laid out as ``SHIP_*``; ``finite``:
    every entry finite. The formulas of
    :func:`~stewart_pin.ship.motion.state_from_coordinates_reference`."""
    out = np.empty(SHIP_SIZE)
    r, p, yw = q[3], q[4], q[5]
    dr, dp, dy = qd[3], qd[4], qd[5]
    ddr, ddp, ddy = qdd[3], qdd[4], qdd[5]
    cx, cy, cz = centre[0], centre[1], centre[2]
    sr, cr, sp, cp = math.sin(r), math.cos(r), math.sin(p), math.cos(p)
    sy, cyw = math.sin(yw), math.cos(yw)
    rot = np.empty((3, 3))
    rot[0, 0] = cyw * cp
    rot[0, 1] = cyw * sp * sr - sy * cr
    rot[0, 2] = cyw * sp * cr + sy * sr
    rot[1, 0] = sy * cp
    rot[1, 1] = sy * sp * sr + cyw * cr
    rot[1, 2] = sy * sp * cr - cyw * sr
    rot[2, 0] = -sp
    rot[2, 1] = cp * sr
    rot[2, 2] = cp * cr
    wx, wy, wz = dr - sp * dy, cr * dp + sr * cp * dy, -sr * dp + cr * cp * dy
    ax_ = ddr - sp * ddy - cp * dp * dy
    ay_ = cr * ddp - sr * dr * dp + sr * cp * ddy + cr * cp * dr * dy - sr * sp * dp * dy
    az_ = -sr * ddp - cr * dr * dp + cr * cp * ddy - sr * cp * dr * dy - cr * sp * dp * dy
    # v_C = R^T p', R^T p''
    vx = rot[0, 0] * qd[0] + rot[1, 0] * qd[1] + rot[2, 0] * qd[2]
    vy = rot[0, 1] * qd[0] + rot[1, 1] * qd[1] + rot[2, 1] * qd[2]
    vz = rot[0, 2] * qd[0] + rot[1, 2] * qd[1] + rot[2, 2] * qd[2]
    lx = rot[0, 0] * qdd[0] + rot[1, 0] * qdd[1] + rot[2, 0] * qdd[2]
    ly = rot[0, 1] * qdd[0] + rot[1, 1] * qdd[1] + rot[2, 1] * qdd[2]
    lz = rot[0, 2] * qdd[0] + rot[1, 2] * qdd[1] + rot[2, 2] * qdd[2]
    # a_C = R^T p'' - w x v_C ;  ship frame: v = v_C - w x c, a = a_C - w' x c
    acx = lx - (wy * vz - wz * vy)
    acy = ly - (wz * vx - wx * vz)
    acz = lz - (wx * vy - wy * vx)
    for i in range(3):
        for j in range(3):
            out[SHIP_ROTATION + 3 * i + j] = rot[i, j]
        out[SHIP_POSITION + i] = (
            q[i] + centre[i] - (rot[i, 0] * cx + rot[i, 1] * cy + rot[i, 2] * cz)
        )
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
    return out, math.isfinite(total)
