"""The compiled (numba) projections of :class:`stewart_pin.dynamics.StewartDynamics`: the tree's
Pinocchio terms (CRBA, Coriolis matrix, RNEA) projected to the platform's task space and the
legs' space, and the task-space ``M_p^-1`` and bias the RK4 step integrates with.

:meth:`StewartDynamics.task_space_terms` and the controller's sample run
:func:`projection_kernel`, the simulator's step :func:`mass_bias_kernel`; the tests compare both
with the dense NumPy projections ``G^T M G`` of the same Pinocchio terms.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .small_linalg import inv6, matmul_into, symmetrise

__all__ = [
    "leg_projection_into",
    "mass_bias_kernel",
    "projection_kernel",
    "task_projection_into",
]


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

    The two halves are :func:`task_projection_into` and :func:`leg_projection_into`; compiled
    callers call those (a constant ``joint_space`` would compile a second copy of this).
    """
    task_projection_into(g_map, g_dot, mass_full, coriolis_full, gravity_full, with_ship,
                         v_rel, blocks, matrices, vectors)  # fmt: skip
    if not joint_space:
        _zero_leg_terms(matrices, vectors)
        return True
    return leg_projection_into(jac, jac_dot, matrices, vectors)


@njit(cache=True)
def task_projection_into(g_map, g_dot, mass_full, coriolis_full, gravity_full, with_ship, v_rel,
                         blocks, matrices, vectors):  # fmt: skip
    """The task-space half of :func:`projection_kernel`: ``matrices[0:2]`` = (M_p, C_p) and
    ``vectors[0:2]`` = (G_p, h_p)."""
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
    symmetrise(mass_p)


@njit(cache=True)
def _zero_leg_terms(matrices, vectors):
    """Zeros in the leg-space entries ``matrices[2:4]`` and ``vectors[2:4]``."""
    matrices[2, :, :] = 0.0
    matrices[3, :, :] = 0.0
    vectors[2, :] = 0.0
    vectors[3, :] = 0.0


@njit(cache=True)
def leg_projection_into(jac, jac_dot, matrices, vectors):
    """The leg-space half of :func:`projection_kernel` from its task-space half (in
    ``matrices[0:2]``, ``vectors[0:2]``): ``matrices[2:5]`` = (M_l, C_l, J^-1) and
    ``vectors[2:4]`` = (G_l, h_l); False (the leg entries zero) for a singular J."""
    mass_p = matrices[0]
    coriolis_p = matrices[1]
    gravity_p = vectors[0]
    coupling_p = vectors[1]
    mass_l = matrices[2]
    coriolis_l = matrices[3]
    gravity_l = vectors[2]
    coupling_l = vectors[3]
    _zero_leg_terms(matrices, vectors)
    jinv, ok = inv6(jac)
    if not ok:
        return False
    for a in range(6):
        for c in range(6):
            matrices[4, a, c] = jinv[a, c]
    # M_l = J^-T M_p J^-1, C_l = J^-T (C_p - M_p J^-1 J_dot) J^-1
    m_jinv = np.empty((6, 6))
    matmul_into(mass_p, jinv, m_jinv)
    inner = np.empty((6, 6))
    matmul_into(m_jinv, jac_dot, inner)
    for a in range(6):
        for c in range(6):
            inner[a, c] = coriolis_p[a, c] - inner[a, c]
    inner_jinv = np.empty((6, 6))
    matmul_into(inner, jinv, inner_jinv)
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
    symmetrise(mass_l)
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
    symmetrise(mass_p)
    inv, ok = inv6(mass_p)
    return inv, bias_p, ok
