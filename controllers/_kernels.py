"""Compiled (numba) kernels of the adaptive robust controller's arithmetic.

NumPy costs about a microsecond per call on 6-vectors and the control law has some eighty of
them; these kernels do the same arithmetic in well under that. Each kernel has a plain
counterpart it is tested against: :func:`controllers.adaptive_robust.payload_task_regressor`
(Pinocchio's ``bodyRegressor``) for the regressor, and the term-by-term tests, which recompute
the law from :class:`~stewart_pin.dynamics.StewartDynamics` and the design model.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "arc_mechanics",
    "arc_hydraulics",
    "arc_update",
    "friction_update",
    "body_regressor",
    "task_regressor",
    "sigma_in_bounds",
]


@njit(cache=True)
def _cross(a, b):
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@njit(cache=True)
def _skew(a):
    out = np.zeros((3, 3))
    out[0, 1], out[0, 2] = -a[2], a[1]
    out[1, 0], out[1, 2] = a[2], -a[0]
    out[2, 0], out[2, 1] = -a[1], a[0]
    return out


@njit(cache=True)
def _inertia_columns(x):
    """3x6 L(x) with I x = L(x) (Ixx, Ixy, Iyy, Ixz, Iyz, Izz)."""
    out = np.zeros((3, 6))
    out[0, 0] = x[0]
    out[0, 1], out[1, 1] = x[1], x[0]
    out[1, 2] = x[1]
    out[0, 3], out[2, 3] = x[2], x[0]
    out[1, 4], out[2, 4] = x[2], x[1]
    out[2, 5] = x[2]
    return out


@njit(cache=True)
def body_regressor(v, w, a, alpha):
    """6x10 Y with ``I (a, alpha) + (v, w) x* I (v, w) = Y theta`` (Pinocchio's bodyRegressor).

    ``theta = (m, h, Ixx, Ixy, Iyy, Ixz, Iyz, Izz)`` about the body origin; ``h = m c``.
    Linear rows: ``m (a + w x v) + ([alpha]x + [w]x^2) h``; angular rows:
    ``h x (a + w x v) + L(alpha) I + [w]x L(w) I``.
    """
    out = np.zeros((6, 10))
    acc = a + _cross(w, v)
    sw = _skew(w)
    lin_h = _skew(alpha) + sw @ sw
    ang_h = -_skew(acc)
    ang_i = _inertia_columns(alpha) + sw @ _inertia_columns(w)
    for i in range(3):
        out[i, 0] = acc[i]
        for j in range(3):
            out[i, 1 + j] = lin_h[i, j]
            out[3 + i, 1 + j] = ang_h[i, j]
        for j in range(6):
            out[3 + i, 4 + j] = ang_i[i, j]
    return out


@njit(cache=True)
def task_regressor(rot, trans, xi, xi_dot, ship_twist, ship_acc, rot_ws, gravity):
    """Task-space payload regressor W (6x10), ship axes, about the platform origin.

    Same as :func:`controllers.adaptive_robust.payload_task_regressor` (see there).
    """
    rt = rot.T
    t_dot, omega = xi[:3].copy(), xi[3:].copy()
    v_rel = rt @ t_dot
    w_rel = rt @ omega
    a_rel = rt @ (xi_dot[:3] - _cross(omega, t_dot))
    al_rel = rt @ xi_dot[3:]
    vs, ws = ship_twist[:3].copy(), ship_twist[3:].copy()
    as_, als = ship_acc[:3].copy(), ship_acc[3:].copy()
    # X_sp^-1 acting on a motion (v, w): (R^T (v - p x w), R^T w)
    v_p = rt @ (vs - _cross(trans, ws)) + v_rel
    w_p = rt @ ws + w_rel
    a_p = rt @ (as_ - _cross(trans, als)) + a_rel
    al_p = rt @ als + al_rel
    # + v_p x v_rel (spatial cross product of motions)
    a_p = a_p + _cross(w_p, v_rel) + _cross(v_p, w_rel)
    al_p = al_p + _cross(w_p, w_rel)
    rot_wp = rot_ws @ rot
    a_gf = a_p - rot_wp.T @ gravity
    body = body_regressor(v_p, w_p, a_gf, al_p)
    out = np.empty((6, 10))
    out[:3] = rot @ body[:3]
    out[3:] = rot @ body[3:]
    return out


@njit(cache=True)
def arc_mechanics(
    lengths, velocity, l_d, ld_dot, ld_ddot,
    rot, trans, xi, xi_dot, ship_twist, ship_acc, rot_ws, gravity,
    mass, coriolis, grav_l, coupling, jac,
    theta, theta0, integral, dt, gains, friction, inv_vs, viscous_reference,
):  # fmt: skip
    """Eq. (15)-(24), ours: returns (s, x3d, Y, f_model, f_robust, integral, V_s, Y_f, F_f).

    ``gains = (lambda1, lambda2, k1, k2, s_b, mass_weighting, mean_mass, integral_limit, A1)``;
    ``friction`` (6, 2): per leg the estimates (b_i, F_ci) (zeros: no compensation);
    ``inv_vs = 1 / v_s``. Friction regressor per leg ``Y_f = (l_r_dot, tanh(l_dot_d / v_s))``,
    compensation ``F_f = b l_r_dot + F_c tanh(l_dot_d / v_s)``, included in ``f_model``.
    """
    lam1, lam2, k1, k2, sb = gains[0], gains[1], gains[2], gains[3], gains[4]
    weighting, mean_mass, lim, a1 = gains[5], gains[6], gains[7], gains[8]
    jac_inv = np.linalg.inv(jac)
    e = lengths - l_d
    e_dot = velocity - ld_dot
    z = np.minimum(np.maximum(integral + dt * e, -lim), lim)
    s = e_dot + lam1 * e + lam2 * z
    lr_dot = ld_dot - lam1 * e - lam2 * z
    lr_ddot = ld_ddot - lam1 * e_dot - lam2 * e
    xi_r_dot = xi_dot + jac_inv @ (lr_ddot - ld_ddot)
    w = task_regressor(rot, trans, xi, xi_r_dot, ship_twist, ship_acc, rot_ws, gravity)
    y = jac_inv.T @ w
    f_model = mass @ lr_ddot + coriolis @ lr_dot + grav_l + coupling + y @ (theta - theta0)
    y_f = np.empty((6, 2))
    f_fric = np.empty(6)
    for i in range(6):
        y_f[i, 0] = lr_dot[i] if viscous_reference else ld_dot[i]
        y_f[i, 1] = math.tanh(ld_dot[i] * inv_vs)
        f_fric[i] = friction[i, 0] * y_f[i, 0] + friction[i, 1] * y_f[i, 1]
        f_model[i] += f_fric[i]
    f_robust = np.empty(6)
    for i in range(6):
        f_robust[i] = -k1 * s[i] - k2 * math.tanh(s[i] / sb)
    if weighting > 0.5:
        f_robust = (mass @ f_robust) / mean_mass
    x3d = (f_model + f_robust) / a1
    v_s = 0.5 * (s @ (mass @ s))
    return s, x3d, y, f_model, f_robust, z, v_s, y_f, f_fric


@njit(cache=True)
def arc_hydraulics(x3d, x3d_dot, velocity, x3, a_hat, params):
    """Eq. (26): returns (u, x3t, beta, known, f) (u unsaturated).

    ``params = (rho1, rho2, gamma, g, K0, C_lc, p_s, p_r, n, f_min, A1)``.
    """
    rho1, rho2, gamma, g, k0 = params[0], params[1], params[2], params[3], params[4]
    clc, ps, pr, n, fmin, a1 = params[5], params[6], params[7], params[8], params[9], params[10]
    x3t = x3 - x3d
    beta = np.empty(6)
    known = np.empty(6)
    f = np.empty(6)
    u = np.empty(6)
    for i in range(6):
        xt = x3t[i]
        ph = gamma * xt + math.copysign(math.sqrt(abs(xt)), xt)
        beta[i] = rho2 * ph
        known[i] = a1 * velocity[i] + clc * x3[i] + x3d_dot[i] / g
        q = known[i] - rho1 * ph - (a_hat[i] + beta[i])
        pl = x3[i] / ps
        if q >= 0.0:
            fi = math.sqrt(max(1.0 - pl - n * pr / ps, 0.0))
        else:
            fi = math.sqrt(max(n + pl - pr / ps, 0.0))
        f[i] = max(fi, fmin)
        u[i] = q / (k0 * f[i])
    return u, x3t, beta, known, f


@njit(cache=True)
def arc_update(u, f, known, beta, x3t, a_hat, s, y, theta, rates, dt, k0, g, rho2, gamma,
               delta, a_lim):  # fmt: skip
    """I&I update (exact over the sample) and the unprojected adaptation step.

    Returns (A_hat, theta - dt Gamma Y^T s).
    """
    out = np.empty(6)
    for i in range(6):
        c = k0 * f[i] * u[i] - known[i] + beta[i]
        rate = g * rho2 * (gamma + 0.5 / math.sqrt(abs(x3t[i]) + delta))
        value = -c + (a_hat[i] + c) * math.exp(-rate * dt)
        out[i] = min(max(value, -a_lim), a_lim)
    return out, theta - dt * rates * (y.T @ s)


@njit(cache=True)
def friction_update(friction, y_f, s, rates, upper, dt, individual):
    """theta_f - dt Gamma_f Y_f^T s, projected onto [0, upper] (new (6, 2) array).

    Per coefficient j (0: viscous, 1: Coulomb) the gain couples the legs,
    ``Gamma_f = rates[j] (1 1^T + individual I)``, so the step of leg i is
    ``rates[j] (sum_k Y_f[k, j] s_k + individual Y_f[i, j] s_i)``;
    ``upper = (b_max, F_c_max)``.
    """
    out = np.empty((6, 2))
    for j in range(2):
        common = 0.0
        for i in range(6):
            common += y_f[i, j] * s[i]
        for i in range(6):
            step = dt * rates[j] * (common + individual * y_f[i, j] * s[i])
            out[i, j] = min(max(friction[i, j] - step, 0.0), upper[j])
    return out


@njit(cache=True)
def sigma_in_bounds(theta, mass_min, mass_max, com_min, com_max, lo, hi):
    """True when theta is inside the projection's set (mass, CoM box, Sigma eigenvalues)."""
    m = theta[0]
    if m < mass_min or m > mass_max:
        return False
    hx, hy, hz = theta[1], theta[2], theta[3]
    if (
        hx / m < com_min[0] or hx / m > com_max[0] or hy / m < com_min[1]
        or hy / m > com_max[1] or hz / m < com_min[2] or hz / m > com_max[2]
    ):  # fmt: skip
        return False
    k = 1.0 / m
    sxx = theta[4] - k * (hy * hy + hz * hz)
    syy = theta[6] - k * (hx * hx + hz * hz)
    szz = theta[9] - k * (hx * hx + hy * hy)
    sxy, sxz, syz = theta[5] + k * hx * hy, theta[7] + k * hx * hz, theta[8] + k * hy * hz
    ht = 0.5 * (sxx + syy + szz)
    a00, a11, a22 = ht - sxx, ht - syy, ht - szz
    a01, a02, a12 = -sxy, -sxz, -syz
    # a tolerance, so that a projected value (an eigenvalue exactly at a bound) is inside
    lo = lo * (1.0 - 1e-9)
    hi = hi * (1.0 + 1e-9)
    return _pd(a00 - lo, a11 - lo, a22 - lo, a01, a02, a12) and _pd(
        hi - a00, hi - a11, hi - a22, -a01, -a02, -a12
    )


@njit(cache=True)
def _pd(b00, b11, b22, b01, b02, b12):
    """Sylvester's criterion for the symmetric 3x3 with these entries."""
    m2 = b00 * b11 - b01 * b01
    det = (
        b00 * (b11 * b22 - b12 * b12)
        - b01 * (b01 * b22 - b12 * b02)
        + b02 * (b01 * b12 - b11 * b02)
    )
    return b00 > 0.0 and m2 > 0.0 and det > 0.0
