"""Plain-NumPy reference implementations that the compiled kernels are checked against."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from stewart_pin.errors import NonFiniteError
from stewart_pin.kinematics import inverse_kinematics


def tree_map_numpy(stewart, pose_platform_in_ship, twist, pose_ship_in_world=None):
    """(q, G, G_dot) computed leg by leg with NumPy (the formulas of StewartModel.tree_map)."""
    xi = twist.vector if isinstance(twist, pin.Motion) else np.asarray(twist, dtype=float)
    if not np.all(np.isfinite(xi)):
        raise NonFiniteError(f"platform twist holds a non-finite value: {xi.tolist()}")
    legs = inverse_kinematics(stewart.params.geometry, pose_platform_in_ship)
    q = _configuration(stewart, legs, pose_platform_in_ship, pose_ship_in_world)
    t_dot, omega = xi[:3], xi[3:]
    arms = legs.arms
    rot = stewart.rotations_leg_base_to_ship
    rot_t = np.transpose(rot, (0, 2, 1))  # ship -> leg base
    p = np.einsum("kij,kj->ki", rot_t, legs.vectors)
    angle_x = q[stewart.leg_q_indices[:, 0]]
    cos_x, sin_x = np.cos(angle_x), np.sin(angle_x)
    ex = np.zeros_like(p)
    ex[:, 0] = 1.0
    u2 = np.zeros_like(p)
    u2[:, 1] = cos_x
    u2[:, 2] = sin_x
    n = p / legs.lengths[:, None]
    jac_leg = np.stack([_cross(ex, p), _cross(u2, p), n], axis=2)  # (6, 3, 3)
    jac_leg_inv = np.linalg.inv(jac_leg)
    a_mat = jac_leg_inv @ rot_t  # (6, 3, 3)
    h_mat = np.zeros((6, 3, 6))
    h_mat[:, 0, 0] = h_mat[:, 1, 1] = h_mat[:, 2, 2] = 1.0
    h_mat[:, :, 3:] = -_skew(arms)
    g_legs = a_mat @ h_mat  # (6, 3, 6)
    qd_leg = g_legs @ xi  # (6, 3)
    # rates
    w_rows = np.broadcast_to(omega, arms.shape)
    arms_dot = _cross(w_rows, arms)
    p_dot = np.einsum("kij,kj->ki", rot_t, t_dot + arms_dot)
    a_dot = qd_leg[:, 0]
    u2_dot = np.zeros_like(p)
    u2_dot[:, 1] = -sin_x * a_dot
    u2_dot[:, 2] = cos_x * a_dot
    n_dot = (p_dot - n * np.einsum("ij,ij->i", n, p_dot)[:, None]) / legs.lengths[:, None]
    jac_leg_dot = np.stack(
        [_cross(ex, p_dot), _cross(u2_dot, p) + _cross(u2, p_dot), n_dot], axis=2
    )
    h_dot = np.zeros((6, 3, 6))
    h_dot[:, :, 3:] = -_skew(arms_dot)
    g_legs_dot = -jac_leg_inv @ (jac_leg_dot @ g_legs) + a_mat @ h_dot
    nv = stewart.model.nv
    g_full = np.zeros((nv, 6))
    g_dot = np.zeros((nv, 6))
    g_full[stewart.leg_v_indices] = g_legs
    g_dot[stewart.leg_v_indices] = g_legs_dot
    rotation_ship_to_platform = pose_platform_in_ship.rotation.T
    pv = stewart.platform_v.start
    g_full[pv : pv + 3, :3] = rotation_ship_to_platform
    g_full[pv + 3 : pv + 6, 3:] = rotation_ship_to_platform
    r_t_skew_w = -rotation_ship_to_platform @ _skew(omega[None, :])[0]
    g_dot[pv : pv + 3, :3] = r_t_skew_w
    g_dot[pv + 3 : pv + 6, 3:] = r_t_skew_w
    return q, g_full, g_dot


def _skew(vectors: np.ndarray) -> np.ndarray:
    """(N, 3, 3) skew matrices [v]x of (N, 3) vectors."""
    out = np.zeros((vectors.shape[0], 3, 3))
    out[:, 0, 1] = -vectors[:, 2]
    out[:, 0, 2] = vectors[:, 1]
    out[:, 1, 0] = vectors[:, 2]
    out[:, 1, 2] = -vectors[:, 0]
    out[:, 2, 0] = -vectors[:, 1]
    out[:, 2, 1] = vectors[:, 0]
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def legs_numpy(geometry, rotation_platform_to_ship, translation):
    """Eq. (2) with NumPy: (vectors, lengths, units, arms)."""
    base, top = geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform
    arms = top @ rotation_platform_to_ship.T
    vectors = arms + translation - base
    lengths = np.sqrt(np.einsum("ij,ij->i", vectors, vectors))
    return vectors, lengths, vectors / lengths[:, None], arms


def _configuration(stewart, legs, pose_platform_in_ship, pose_ship_in_world):
    """Tree q from the leg vectors, with NumPy (the formulas of the compiled kernel)."""
    d = np.einsum("kji,kj->ki", stewart.rotations_leg_base_to_ship, legs.vectors)
    angle_x = np.arctan2(-d[:, 1], d[:, 2])
    angle_y = np.arctan2(d[:, 0], np.hypot(d[:, 1], d[:, 2]))
    q = np.empty(stewart.model.nq)
    q[stewart.ship_q] = pin.SE3ToXYZQUAT(pose_ship_in_world or pin.SE3.Identity())
    q[stewart.leg_q_indices[:, 0]] = angle_x
    q[stewart.leg_q_indices[:, 1]] = angle_y
    q[stewart.leg_q_indices[:, 2]] = legs.lengths - stewart.neutral_leg_lengths
    q[stewart.platform_q] = pin.SE3ToXYZQUAT(pose_platform_in_ship)
    return q
