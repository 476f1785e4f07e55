"""Compiled kernels (numba) for the small-array geometry that runs in the hot loop.

NumPy costs microseconds per call on 3-vectors; these loops over six legs cost well under a
microsecond each once compiled. Each kernel has a plain-NumPy counterpart elsewhere in the
library or in the tests that it is checked against. Compilation is cached on disk (first import
in a fresh environment takes a few seconds).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "finite_state",
    "leg_lengths_into",
    "legs_into",
    "legs_kernel",
    "mass_bias_kernel",
    "projection_kernel",
    "quaternions_xyzw",
    "reference_block_kernel",
    "reference_kernel",
    "rpy_into",
    "tree_map_into",
]


@njit(cache=True, fastmath=False)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def finite_state(rotation, translation, twist, acceleration):
    """True when every entry of a rigid-body state (3x3, 3, 6, 6) is finite (one pass)."""
    for i in range(3):
        if not math.isfinite(translation[i]):
            return False
        for j in range(3):
            if not math.isfinite(rotation[i, j]):
                return False
    for i in range(6):
        if not (math.isfinite(twist[i]) and math.isfinite(acceleration[i])):
            return False
    return True


@njit(cache=True)
def rpy_into(r, out, offset):
    """``out[offset:offset + 3] = (roll, pitch, yaw)`` of ``r = Rz(yaw) Ry(pitch) Rx(roll)``,
    pitch in [-pi/2, pi/2] (what ``pin.rpy.matrixToRpy`` returns away from pitch = +-pi/2)."""
    out[offset] = math.atan2(r[2, 1], r[2, 2])
    out[offset + 1] = math.atan2(-r[2, 0], math.sqrt(r[0, 0] * r[0, 0] + r[1, 0] * r[1, 0]))
    out[offset + 2] = math.atan2(r[1, 0], r[0, 0])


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
    legs_into(base, top, rotation, translation, xi, vectors, lengths, units, arms, jac, jac_dot)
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
        c0, c1, c2 = _cross(r0, r1, r2, n0, n1, n2)
        jac[k, 0], jac[k, 1], jac[k, 2] = n0, n1, n2
        jac[k, 3], jac[k, 4], jac[k, 5] = c0, c1, c2
        rd0, rd1, rd2 = _cross(w0, w1, w2, r0, r1, r2)
        ld0, ld1, ld2 = xi[0] + rd0, xi[1] + rd1, xi[2] + rd2
        along = n0 * ld0 + n1 * ld1 + n2 * ld2
        nd0 = (ld0 - n0 * along) / length
        nd1 = (ld1 - n1 * along) / length
        nd2 = (ld2 - n2 * along) / length
        a0, a1, a2 = _cross(rd0, rd1, rd2, n0, n1, n2)
        b0, b1, b2 = _cross(r0, r1, r2, nd0, nd1, nd2)
        jac_dot[k, 0], jac_dot[k, 1], jac_dot[k, 2] = nd0, nd1, nd2
        jac_dot[k, 3], jac_dot[k, 4], jac_dot[k, 5] = a0 + b0, a1 + b1, a2 + b2


@njit(cache=True)
def _matmul_into(a, b, out):
    """out = a @ b with explicit loops (BLAS calls cost more than the work on 3x6 blocks)."""
    n, m = a.shape
    p = b.shape[1]
    for i in range(n):
        for j in range(p):
            acc = 0.0
            for k in range(m):
                acc += a[i, k] * b[k, j]
            out[i, j] = acc


@njit(cache=True)
def _quaternion_xyzw(r, out, offset):
    """Unit quaternion (x, y, z, w) of a rotation matrix (Shepperd's method), w >= 0."""
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        w, x, y, z = (
            0.25 * s,
            (r[2, 1] - r[1, 2]) / s,
            (r[0, 2] - r[2, 0]) / s,
            (r[1, 0] - r[0, 1]) / s,
        )
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        w, x, y, z = (
            (r[2, 1] - r[1, 2]) / s,
            0.25 * s,
            (r[0, 1] + r[1, 0]) / s,
            (r[0, 2] + r[2, 0]) / s,
        )
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        w, x, y, z = (
            (r[0, 2] - r[2, 0]) / s,
            (r[0, 1] + r[1, 0]) / s,
            0.25 * s,
            (r[1, 2] + r[2, 1]) / s,
        )
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        w, x, y, z = (
            (r[1, 0] - r[0, 1]) / s,
            (r[0, 2] + r[2, 0]) / s,
            (r[1, 2] + r[2, 1]) / s,
            0.25 * s,
        )
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    out[offset] = x / norm
    out[offset + 1] = y / norm
    out[offset + 2] = z / norm
    out[offset + 3] = w / norm


@njit(cache=True)
def _inv3(m):
    a, b, c = m[0, 0], m[0, 1], m[0, 2]
    d, e, f = m[1, 0], m[1, 1], m[1, 2]
    g, h, i = m[2, 0], m[2, 1], m[2, 2]
    co00 = e * i - f * h
    co01 = f * g - d * i
    co02 = d * h - e * g
    det = a * co00 + b * co01 + c * co02
    out = np.empty((3, 3))
    out[0, 0] = co00 / det
    out[1, 0] = co01 / det
    out[2, 0] = co02 / det
    out[0, 1] = (c * h - b * i) / det
    out[1, 1] = (a * i - c * g) / det
    out[2, 1] = (b * g - a * h) / det
    out[0, 2] = (b * f - c * e) / det
    out[1, 2] = (c * d - a * f) / det
    out[2, 2] = (a * e - b * d) / det
    return out, det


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
        rd0, rd1, rd2 = _cross(w0, w1, w2, r0, r1, r2)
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
        c = _cross(1.0, 0.0, 0.0, p0, p1, p2)
        jl[0, 0], jl[1, 0], jl[2, 0] = c[0], c[1], c[2]
        c = _cross(0.0, cx, sx, p0, p1, p2)
        jl[0, 1], jl[1, 1], jl[2, 1] = c[0], c[1], c[2]
        jl[0, 2], jl[1, 2], jl[2, 2] = n0, n1, n2
        jl_inv, det = _inv3(jl)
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
        _matmul_into(a_mat, h, g_k)
        qd0 = 0.0
        for j in range(6):
            qd0 += g_k[0, j] * xi[j]
        ud1, ud2 = -sx * qd0, cx * qd0
        along = n0 * pd0 + n1 * pd1 + n2 * pd2
        c = _cross(1.0, 0.0, 0.0, pd0, pd1, pd2)
        jl_dot[0, 0], jl_dot[1, 0], jl_dot[2, 0] = c[0], c[1], c[2]
        c1 = _cross(0.0, ud1, ud2, p0, p1, p2)
        c2 = _cross(0.0, cx, sx, pd0, pd1, pd2)
        jl_dot[0, 1], jl_dot[1, 1], jl_dot[2, 1] = c1[0] + c2[0], c1[1] + c2[1], c1[2] + c2[2]
        jl_dot[0, 2] = (pd0 - n0 * along) / length
        jl_dot[1, 2] = (pd1 - n1 * along) / length
        jl_dot[2, 2] = (pd2 - n2 * along) / length
        h_dot[0, 4], h_dot[0, 5] = rd2, -rd1
        h_dot[1, 3], h_dot[1, 5] = -rd2, rd0
        h_dot[2, 3], h_dot[2, 4] = rd1, -rd0
        # G_k_dot = A H_dot - J_leg^-1 J_leg_dot G_k
        _matmul_into(a_mat, h_dot, g_k_dot)
        _matmul_into(jl_dot, g_k, tmp36)
        _matmul_into(jl_inv, tmp36, tmp36b)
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
    _quaternion_xyzw(rotation, q, pq + 3)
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


@njit(cache=True)
def _inv6(a):
    """Inverse of a 6x6 matrix by Gauss-Jordan elimination with partial pivoting."""
    n = 6
    m = a.copy()
    inv = np.eye(n)
    for col in range(n):
        pivot = col
        best = abs(m[col, col])
        for row in range(col + 1, n):
            if abs(m[row, col]) > best:
                best = abs(m[row, col])
                pivot = row
        if best == 0.0:
            return inv, False
        if pivot != col:
            for j in range(n):
                m[col, j], m[pivot, j] = m[pivot, j], m[col, j]
                inv[col, j], inv[pivot, j] = inv[pivot, j], inv[col, j]
        d = 1.0 / m[col, col]
        for j in range(n):
            m[col, j] *= d
            inv[col, j] *= d
        for row in range(n):
            if row != col:
                f = m[row, col]
                if f != 0.0:
                    for j in range(n):
                        m[row, j] -= f * m[col, j]
                        inv[row, j] -= f * inv[col, j]
    return inv, True


@njit(cache=True)
def _mirror_upper(upper):
    """The symmetric matrix whose upper triangle (diagonal included) is ``upper``'s."""
    n = upper.shape[0]
    out = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            out[i, j] = upper[i, j]
            out[j, i] = upper[i, j]
    return out


@njit(cache=True)
def _symmetrise(matrix):
    """In place: ``(A + A^T) / 2`` (removes the rounding asymmetry of ``G^T M G``)."""
    n = matrix.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            value = 0.5 * (matrix[i, j] + matrix[j, i])
            matrix[i, j] = value
            matrix[j, i] = value


@njit(cache=True)
def projection_kernel(
    g_map,
    g_dot,
    mass_full,
    coriolis_full,
    gravity_full,
    with_ship,
    v_rel,
    jac,
    jac_dot,
    joint_space,
    blocks,
    matrices,
    vectors,
):
    """Task-space terms (and, if ``joint_space``, leg-space terms) from the tree quantities.

    The tree arrays are whole (nv rows). ``blocks`` (n, 2) lists the diagonal blocks
    ``(start, size)`` of the relative joints (each leg's three joints, the platform's six):
    the legs and the platform are separate branches from the ship, so the relative block of
    the mass and Coriolis matrices is block diagonal (Pinocchio leaves the other entries exactly
    zero; :class:`~stewart_pin.dynamics.StewartDynamics` checks it once). ``mass_full`` is
    Pinocchio's CRBA output, of which only the upper triangle is valid; ``coriolis_full`` the
    Coriolis matrix of ``v_rel`` (ship rows of ``v_rel`` zero) and ``with_ship``
    ``rnea(q, v, (a_ship, 0))``. The motion without the ship is ``rnea_r(q, v_rel, 0) =
    C_rr v_rel + g_r``.

    Writes ``matrices`` (5, 6, 6) = (M_p, C_p, M_l, C_l, J^-1) and ``vectors`` (4, 6) = (G_p,
    h_p, G_l, h_l); the leg-space entries are zeros when ``joint_space`` is False. Returns False
    for a singular J.
    """
    mass_p = matrices[0]
    coriolis_p = matrices[1]
    gravity_p = vectors[0]
    coupling_p = vectors[1]
    mass_p[:, :] = 0.0
    coriolis_p[:, :] = 0.0
    gravity_p[:] = 0.0
    coupling_p[:] = 0.0
    mg = np.empty((6, 6))
    rate = np.empty((6, 6))
    for b in range(blocks.shape[0]):
        start, size = blocks[b, 0], blocks[b, 1]
        for i in range(size):
            r = start + i
            # M G and M G_dot + C G on the block's rows (upper triangle of M mirrored)
            for c in range(6):
                acc_m = 0.0
                acc_r = 0.0
                for k in range(size):
                    rk = start + k
                    m_ik = mass_full[r, rk] if k >= i else mass_full[rk, r]
                    acc_m += m_ik * g_map[rk, c]
                    acc_r += m_ik * g_dot[rk, c] + coriolis_full[r, rk] * g_map[rk, c]
                mg[i, c] = acc_m
                rate[i, c] = acc_r
            shipward = with_ship[r] - gravity_full[r]
            for k in range(size):
                shipward -= coriolis_full[r, start + k] * v_rel[start + k]
            for a in range(6):
                gravity_p[a] += g_map[r, a] * gravity_full[r]
                coupling_p[a] += g_map[r, a] * shipward
        for a in range(6):
            for c in range(6):
                acc_m = 0.0
                acc_r = 0.0
                for i in range(size):
                    g_ia = g_map[start + i, a]
                    acc_m += g_ia * mg[i, c]
                    acc_r += g_ia * rate[i, c]
                mass_p[a, c] += acc_m
                coriolis_p[a, c] += acc_r
    _symmetrise(mass_p)
    mass_l = matrices[2]
    coriolis_l = matrices[3]
    gravity_l = vectors[2]
    coupling_l = vectors[3]
    mass_l[:, :] = 0.0
    coriolis_l[:, :] = 0.0
    gravity_l[:] = 0.0
    coupling_l[:] = 0.0
    if not joint_space:
        return True
    jinv, ok = _inv6(jac)
    if not ok:
        return False
    matrices[4, :, :] = jinv
    # M_l = J^-T M_p J^-1, C_l = J^-T (C_p - M_p J^-1 J_dot) J^-1
    m_jinv = np.empty((6, 6))
    _matmul_into(mass_p, jinv, m_jinv)
    inner = np.empty((6, 6))
    _matmul_into(m_jinv, jac_dot, inner)
    for a in range(6):
        for c in range(6):
            inner[a, c] = coriolis_p[a, c] - inner[a, c]
    inner_jinv = np.empty((6, 6))
    _matmul_into(inner, jinv, inner_jinv)
    for a in range(6):
        for c in range(6):
            acc_m = 0.0
            acc_c = 0.0
            for k in range(6):
                acc_m += jinv[k, a] * m_jinv[k, c]
                acc_c += jinv[k, a] * inner_jinv[k, c]
            mass_l[a, c] = acc_m
            coriolis_l[a, c] = acc_c
        acc_g = 0.0
        acc_h = 0.0
        for k in range(6):
            acc_g += jinv[k, a] * gravity_p[k]
            acc_h += jinv[k, a] * coupling_p[k]
        gravity_l[a] = acc_g
        coupling_l[a] = acc_h
    _symmetrise(mass_l)
    return True


@njit(cache=True)
def mass_bias_kernel(g_map, mass_full, bias_full, blocks):
    """``(M_p^-1, b_p, ok)`` with ``M_p = G_r^T M_rr G_r`` (upper triangle of ``mass_full``
    valid, block diagonal as in :func:`projection_kernel`) and ``b_p = G_r^T bias_r``."""
    mass_p = np.zeros((6, 6))
    bias_p = np.zeros(6)
    mg = np.empty((6, 6))
    for b in range(blocks.shape[0]):
        start, size = blocks[b, 0], blocks[b, 1]
        for i in range(size):
            r = start + i
            for c in range(6):
                acc = 0.0
                for k in range(size):
                    rk = start + k
                    m_ik = mass_full[r, rk] if k >= i else mass_full[rk, r]
                    acc += m_ik * g_map[rk, c]
                mg[i, c] = acc
            for a in range(6):
                bias_p[a] += g_map[r, a] * bias_full[r]
        for a in range(6):
            for c in range(6):
                acc = 0.0
                for i in range(size):
                    acc += g_map[start + i, a] * mg[i, c]
                mass_p[a, c] += acc
    _symmetrise(mass_p)
    inv, ok = _inv6(mass_p)
    return inv, bias_p, ok


@njit(cache=True)
def reference_kernel(base, top, rotation_wp, position_wp, rotation_ws, position_ws, twist_s, acc_s):
    """The world-fixed platform's desired state relative to the ship, and its legs (Eq. 14).

    Returns (rotation_sp, t, xi, xi_dot, lengths, rates, accelerations); see
    :mod:`stewart_pin.reference` for the formulas.
    """
    rotation = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            rotation[i, j] = (
                rotation_ws[0, i] * rotation_wp[0, j]
                + rotation_ws[1, i] * rotation_wp[1, j]
                + rotation_ws[2, i] * rotation_wp[2, j]
            )
    t = np.empty(3)
    d0 = position_wp[0] - position_ws[0]
    d1 = position_wp[1] - position_ws[1]
    d2 = position_wp[2] - position_ws[2]
    for i in range(3):
        t[i] = rotation_ws[0, i] * d0 + rotation_ws[1, i] * d1 + rotation_ws[2, i] * d2
    v0, v1, v2 = twist_s[0], twist_s[1], twist_s[2]
    w0, w1, w2 = twist_s[3], twist_s[4], twist_s[5]
    a0, a1, a2 = acc_s[0], acc_s[1], acc_s[2]
    b0, b1, b2 = acc_s[3], acc_s[4], acc_s[5]
    c = _cross(w0, w1, w2, t[0], t[1], t[2])
    xi = np.empty(6)
    xi[0], xi[1], xi[2] = -v0 - c[0], -v1 - c[1], -v2 - c[2]
    xi[3], xi[4], xi[5] = -w0, -w1, -w2
    c1 = _cross(b0, b1, b2, t[0], t[1], t[2])
    c2 = _cross(w0, w1, w2, xi[0], xi[1], xi[2])
    xi_dot = np.empty(6)
    xi_dot[0] = -a0 - c1[0] - c2[0]
    xi_dot[1] = -a1 - c1[1] - c2[1]
    xi_dot[2] = -a2 - c1[2] - c2[2]
    xi_dot[3], xi_dot[4], xi_dot[5] = -b0, -b1, -b2
    _, lengths, _, _, jac, jac_dot = legs_kernel(base, top, rotation, t, xi)
    rates = np.zeros(6)
    accelerations = np.zeros(6)
    for i in range(6):
        for j in range(6):
            rates[i] += jac[i, j] * xi[j]
            accelerations[i] += jac[i, j] * xi_dot[j] + jac_dot[i, j] * xi[j]
    return rotation, t, xi, xi_dot, lengths, rates, accelerations


@njit(cache=True)
def reference_block_kernel(base, top, rotation_wp, position_wp, rotations_ws, positions_ws,
                           twists_s, accelerations_s):  # fmt: skip
    """:func:`reference_kernel` over n ship states at once: returns (rotations_sp (n, 3, 3),
    t (n, 3), xi (n, 6), xi_dot (n, 6), lengths (n, 6), rates (n, 6), accelerations (n, 6))."""
    n = rotations_ws.shape[0]
    rotations = np.empty((n, 3, 3))
    ts = np.empty((n, 3))
    xis = np.empty((n, 6))
    xi_dots = np.empty((n, 6))
    lengths = np.empty((n, 6))
    rates = np.empty((n, 6))
    accelerations = np.empty((n, 6))
    for k in range(n):
        r, t, xi, xi_dot, ln, rt, ac = reference_kernel(
            base, top, rotation_wp, position_wp, rotations_ws[k], positions_ws[k], twists_s[k],
            accelerations_s[k],
        )  # fmt: skip
        rotations[k] = r
        ts[k] = t
        xis[k] = xi
        xi_dots[k] = xi_dot
        lengths[k] = ln
        rates[k] = rt
        accelerations[k] = ac
    return rotations, ts, xis, xi_dots, lengths, rates, accelerations


@njit(cache=True)
def quaternions_xyzw(rotations):
    """(n, 4) unit quaternions (x, y, z, w), w >= 0, of (n, 3, 3) rotation matrices.

    (``pin.Quaternion(matrix)`` leaks about 75 bytes a call through its Python binding in
    pin 4.1.0, which a long run notices.)
    """
    n = rotations.shape[0]
    out = np.empty(n * 4)
    for i in range(n):
        _quaternion_xyzw(rotations[i], out, 4 * i)
    return out.reshape(n, 4)
