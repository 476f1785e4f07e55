"""The compiled (numba) tree map of :meth:`stewart_pin.model.StewartModel.tree_map`: the tree
configuration of a platform pose, the map ``G`` from the platform twist to the tree velocity
and its rate, in one pass (the method's docstring gives the formulas; the tests compare the
map with finite differences of Pinocchio's kinematics).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ._kinematics_kernels import legs_into
from .packed import (
    FloatArray1,
    FloatArray2,
    FloatArray3,
    IntArray2,
    Packed,
    ReadOnlyFloatArray2,
    unpack,
)
from .small_linalg import cross, inv3, matmul_into, quaternion_xyzw

__all__ = [
    "TreeMapBundle",
    "tree_map_into",
    "tree_map_packed",
]


@njit(cache=True)
def tree_map_into(
    base,
    top,
    rotations_leg_base_to_ship,
    neutral_lengths,
    rotation,
    translation,
    xi,
    q_ship,
    leg_q,
    leg_v,
    pq,
    pv,
    q,
    g_map,
    g_dot,
    vectors,
    lengths,
    units,
    arms,
    jac,
    jac_dot,
    v_rel,
    drift,
    v_ship,
    a_ship,
    ship_v0,
    v_full,
    a_full,
    a_ship_only,
):
    """Tree configuration ``q``, the map ``G`` (nv x 6) from the platform twist to the tree
    velocity, its rate ``G_dot`` and the legs (lengths, unit vectors, J, dJ/dt), in one pass
    into preallocated arrays (see :meth:`stewart_pin.model.StewartModel.tree_map` for the
    formulas); also ``v_rel = G xi``, ``drift = G_dot xi`` (ship rows zero); ``v_full``,
    ``a_full`` and ``a_ship_only`` are ``v_rel``, ``drift`` and zeros with the ship's rows
    (from ``ship_v0``, six of them) set to the ship's body twist ``v_ship`` and acceleration
    ``a_ship``.

    Rows of ``g_map`` and ``g_dot`` that neither a leg nor the platform owns (the ship's) are
    left as they are: zero them once. Returns a status: 0 fine, 1 a non-finite pose or twist,
    2 a universal joint out of range or a singular leg, 3 a non-finite ship configuration.
    """
    finite = True
    for i in range(3):
        finite = finite and math.isfinite(translation[i])
        for j in range(3):
            finite = finite and math.isfinite(rotation[i, j])
    for i in range(6):
        finite = finite and math.isfinite(xi[i])
    rotation = np.ascontiguousarray(rotation)  # one layout for the callees (Pinocchio's is F)
    legs_into(base, top, rotation, translation, xi, vectors, lengths, units, arms, jac, jac_dot)
    w0, w1, w2 = xi[3], xi[4], xi[5]
    status = 0
    jl = np.empty((3, 3))
    jl_dot = np.empty((3, 3))
    h = np.zeros((3, 6))
    h[0, 0] = 1.0
    h[1, 1] = 1.0
    h[2, 2] = 1.0
    h_dot = np.zeros((3, 6))
    a_mat = np.empty((3, 3))
    g_k = np.empty((3, 6))
    tmp36 = np.empty((3, 6))
    tmp36b = np.empty((3, 6))
    g_k_dot = np.empty((3, 6))
    for k in range(6):
        rk = rotations_leg_base_to_ship[k]
        lv = vectors[k]
        r0, r1, r2 = arms[k, 0], arms[k, 1], arms[k, 2]
        rd0, rd1, rd2 = cross(w0, w1, w2, r0, r1, r2)
        ld0, ld1, ld2 = xi[0] + rd0, xi[1] + rd1, xi[2] + rd2
        p0 = rk[0, 0] * lv[0] + rk[1, 0] * lv[1] + rk[2, 0] * lv[2]
        p1 = rk[0, 1] * lv[0] + rk[1, 1] * lv[1] + rk[2, 1] * lv[2]
        p2 = rk[0, 2] * lv[0] + rk[1, 2] * lv[1] + rk[2, 2] * lv[2]
        pd0 = rk[0, 0] * ld0 + rk[1, 0] * ld1 + rk[2, 0] * ld2
        pd1 = rk[0, 1] * ld0 + rk[1, 1] * ld1 + rk[2, 1] * ld2
        pd2 = rk[0, 2] * ld0 + rk[1, 2] * ld1 + rk[2, 2] * ld2
        ax = math.atan2(-p1, p2)
        ay = math.atan2(p0, math.sqrt(p1 * p1 + p2 * p2))
        if p2 <= 0.0 or abs(ay) > 1.2:
            status = 2
        q[leg_q[k, 0]] = ax
        q[leg_q[k, 1]] = ay
        q[leg_q[k, 2]] = lengths[k] - neutral_lengths[k]
        cx, sx = math.cos(ax), math.sin(ax)
        length = lengths[k]
        n0, n1, n2 = p0 / length, p1 / length, p2 / length
        # J_leg columns: e_x x p, u2 x p, n   (u2 = (0, cos ax, sin ax))
        c = cross(1.0, 0.0, 0.0, p0, p1, p2)
        jl[0, 0], jl[1, 0], jl[2, 0] = c[0], c[1], c[2]
        c = cross(0.0, cx, sx, p0, p1, p2)
        jl[0, 1], jl[1, 1], jl[2, 1] = c[0], c[1], c[2]
        jl[0, 2], jl[1, 2], jl[2, 2] = n0, n1, n2
        jl_inv, det = inv3(jl)
        if abs(det) < 1e-9:
            status = 2
        for i in range(3):
            for j in range(3):
                a_mat[i, j] = (
                    jl_inv[i, 0] * rk[j, 0] + jl_inv[i, 1] * rk[j, 1] + jl_inv[i, 2] * rk[j, 2]
                )
        # H = [I, -[r]x]
        h[0, 4], h[0, 5] = r2, -r1
        h[1, 3], h[1, 5] = -r2, r0
        h[2, 3], h[2, 4] = r1, -r0
        matmul_into(a_mat, h, g_k)
        qd0 = 0.0
        for j in range(6):
            qd0 += g_k[0, j] * xi[j]
        ud1, ud2 = -sx * qd0, cx * qd0
        along = n0 * pd0 + n1 * pd1 + n2 * pd2
        c = cross(1.0, 0.0, 0.0, pd0, pd1, pd2)
        jl_dot[0, 0], jl_dot[1, 0], jl_dot[2, 0] = c[0], c[1], c[2]
        c1 = cross(0.0, ud1, ud2, p0, p1, p2)
        c2 = cross(0.0, cx, sx, pd0, pd1, pd2)
        jl_dot[0, 1], jl_dot[1, 1], jl_dot[2, 1] = c1[0] + c2[0], c1[1] + c2[1], c1[2] + c2[2]
        jl_dot[0, 2] = (pd0 - n0 * along) / length
        jl_dot[1, 2] = (pd1 - n1 * along) / length
        jl_dot[2, 2] = (pd2 - n2 * along) / length
        h_dot[0, 4], h_dot[0, 5] = rd2, -rd1
        h_dot[1, 3], h_dot[1, 5] = -rd2, rd0
        h_dot[2, 3], h_dot[2, 4] = rd1, -rd0
        # G_k_dot = A H_dot - J_leg^-1 J_leg_dot G_k
        matmul_into(a_mat, h_dot, g_k_dot)
        matmul_into(jl_dot, g_k, tmp36)
        matmul_into(jl_inv, tmp36, tmp36b)
        for i in range(3):
            row = leg_v[k, i]
            for j in range(6):
                g_map[row, j] = g_k[i, j]
                g_dot[row, j] = g_k_dot[i, j] - tmp36b[i, j]
    # platform free flyer: diag(R^T, R^T), rate -R^T [w]x on both blocks
    for i in range(3):
        for j in range(3):
            g_map[pv + i, j] = rotation[j, i]
            g_map[pv + 3 + i, 3 + j] = rotation[j, i]
    for i in range(3):
        s0 = rotation[1, i] * w2 - rotation[2, i] * w1  # (R^T [w]x)_i0, column (0, w2, -w1)
        s1 = -rotation[0, i] * w2 + rotation[2, i] * w0  # column (-w2, 0, w0)
        s2 = rotation[0, i] * w1 - rotation[1, i] * w0  # column (w1, -w0, 0)
        g_dot[pv + i, 0], g_dot[pv + i, 1], g_dot[pv + i, 2] = -s0, -s1, -s2
        g_dot[pv + 3 + i, 3], g_dot[pv + 3 + i, 4], g_dot[pv + 3 + i, 5] = -s0, -s1, -s2
    for i in range(7):
        q[i] = q_ship[i]
    for i in range(3):
        q[pq + i] = translation[i]
    quaternion_xyzw(rotation, q, pq + 3)
    for i in range(g_map.shape[0]):
        vi = 0.0
        di = 0.0
        for j in range(6):
            vi += g_map[i, j] * xi[j]
            di += g_dot[i, j] * xi[j]
        v_rel[i] = vi
        drift[i] = di
        v_full[i] = vi
        a_full[i] = di
        a_ship_only[i] = 0.0
    for i in range(6):
        v_full[ship_v0 + i] = v_ship[i]
        a_full[ship_v0 + i] = a_ship[i]
        a_ship_only[ship_v0 + i] = a_ship[i]
    if not finite:
        status = 1
    elif status == 0:
        for i in range(7):
            if not math.isfinite(q_ship[i]):
                status = 3
    return status


class TreeMapBundle(NamedTuple):
    """What :func:`tree_map_packed` reads (the model's constants) and writes (the buffers of
    :class:`stewart_pin.model.TreeBuffers`), packed in one :class:`~stewart_pin.packed.Packed`:
    the fields of :func:`tree_map_into` but its per-call inputs."""

    # (read-only in the kernel, as the plant's PlantConstants: one compiled legs_into)
    base: ReadOnlyFloatArray2  # (6, 3) base hinges in the ship [m]
    top: ReadOnlyFloatArray2  # (6, 3) platform hinges in the platform [m]
    rotations_leg_base_to_ship: FloatArray3  # (6, 3, 3)
    neutral_lengths: FloatArray1  # (6,) [m]
    leg_q: IntArray2  # (6, 3) the legs' rows of q
    leg_v: IntArray2  # (6, 3) the legs' rows of v
    pq: int  # the platform's first row of q
    pv: int  # ... of v
    ship_v0: int  # the ship's first row of v
    q: FloatArray1
    g_map: FloatArray2
    g_dot: FloatArray2
    vectors: FloatArray2
    lengths: FloatArray1
    units: FloatArray2
    arms: FloatArray2
    jac: FloatArray2
    jac_dot: FloatArray2
    v_rel: FloatArray1
    drift: FloatArray1
    v_full: FloatArray1
    a_full: FloatArray1
    a_ship_only: FloatArray1


@njit(cache=True)
def tree_map_packed(packed: Packed, rotation, translation, xi, q_ship, v_ship, a_ship):
    """:func:`tree_map_into` on a packed :class:`TreeMapBundle`: the same arithmetic, called
    with ten arrays instead of twenty-nine (each argument costs its unboxing; the hot paths
    call this once per mechanism interval and controller knot). Returns its status."""
    b = unpack(TreeMapBundle, packed)
    return tree_map_into(
        b.base, b.top, b.rotations_leg_base_to_ship, b.neutral_lengths, rotation, translation,
        xi, q_ship, b.leg_q, b.leg_v, b.pq, b.pv, b.q, b.g_map, b.g_dot, b.vectors, b.lengths,
        b.units, b.arms, b.jac, b.jac_dot, b.v_rel, b.drift, v_ship, a_ship, b.ship_v0,
        b.v_full, b.a_full, b.a_ship_only,
    )  # fmt: skip
