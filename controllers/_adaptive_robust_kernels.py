"""Compiled (numba) kernels of the adaptive robust controller's arithmetic
(:mod:`controllers.adaptive_robust`).

NumPy costs about a microsecond per call on 6-vectors and the control law has some eighty of
them; these kernels do the same arithmetic in well under that. Each kernel has a plain
counterpart it is tested against: :func:`controllers.adaptive_robust.payload_task_regressor`
(Pinocchio's ``bodyRegressor``) for the regressor, and the term-by-term tests, which recompute
the law from :class:`~stewart_pin.dynamics.StewartDynamics` and the design model.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from stewart_pin._dynamics_kernels import leg_projection_into, task_projection_into
from stewart_pin.packed import (
    BoolArray1,
    FloatArray1,
    FloatArray2,
    FloatArray3,
    FloatArray4,
    IntArray1,
    layout_rows,
    unpack,
)
from stewart_pin.simulation._loop_sample import sample_command, sample_inputs
from stewart_pin.simulation._step import (
    LAW_BLOCK_ROW,
    LAW_CALL_ROW,
    interval_plant_step,
    loop_views,
    mapped_mechanism_due,
    mechanism_due,
)
from stewart_pin.small_linalg import cross, matmul, transpose_times

from ._base_kernels import all_finite, load_pressures
from ._filters_kernels import tracker_update_into

__all__ = [
    "arc_interval",
    "arc_step",
    "arc_step_projected",
    "body_regressor",
    "project_payload",
    "model_terms_extrapolated",
    "model_terms_knot",
    "ship_acceleration_coupling",
    "task_regressor",
]


@njit(cache=True)
def body_regressor(v, w, a, alpha):
    """6x10 Y with ``I (a, alpha) + (v, w) x* I (v, w) = Y theta`` (Pinocchio's bodyRegressor).

    ``theta = (m, h, Ixx, Ixy, Iyy, Ixz, Iyz, Izz)`` about the body origin; ``h = m c``.
    Linear rows: ``m (a + w x v) + ([alpha]x + [w]x^2) h``; angular rows:
    ``h x (a + w x v) + L(alpha) I + [w]x L(w) I``.
    """
    out = np.zeros((6, 10))
    _body_regressor_into(v[0], v[1], v[2], w[0], w[1], w[2], a[0], a[1], a[2], alpha[0],
                         alpha[1], alpha[2], out)  # fmt: skip
    return out


@njit(cache=True)
def _body_regressor_into(v0, v1, v2, w0, w1, w2, a0, a1, a2, b0, b1, b2, out):
    """:func:`body_regressor` from scalars into ``out`` (6x10, zeros where it is zero)."""
    c0, c1, c2 = cross(w0, w1, w2, v0, v1, v2)
    acc0, acc1, acc2 = a0 + c0, a1 + c1, a2 + c2
    out[0, 0], out[1, 0], out[2, 0] = acc0, acc1, acc2
    # [alpha]x + [w]x^2 = [alpha]x + w w^T - |w|^2 1 (rows: force, columns: h)
    ww = w0 * w0 + w1 * w1 + w2 * w2
    out[0, 1], out[0, 2], out[0, 3] = w0 * w0 - ww, -b2 + w0 * w1, b1 + w0 * w2
    out[1, 1], out[1, 2], out[1, 3] = b2 + w1 * w0, w1 * w1 - ww, -b0 + w1 * w2
    out[2, 1], out[2, 2], out[2, 3] = -b1 + w2 * w0, b0 + w2 * w1, w2 * w2 - ww
    # h x acc = -[acc]x h
    out[3, 2], out[3, 3] = acc2, -acc1
    out[4, 1], out[4, 3] = -acc2, acc0
    out[5, 1], out[5, 2] = acc1, -acc0
    # L(alpha) + [w]x L(w), columns (Ixx, Ixy, Iyy, Ixz, Iyz, Izz); L(x) I = I x
    for k in range(6):
        # column k of L(x): the derivative of I x with respect to the k-th inertia entry
        if k == 0:
            l0, l1, l2, m0, m1, m2 = b0, 0.0, 0.0, w0, 0.0, 0.0
        elif k == 1:
            l0, l1, l2, m0, m1, m2 = b1, b0, 0.0, w1, w0, 0.0
        elif k == 2:
            l0, l1, l2, m0, m1, m2 = 0.0, b1, 0.0, 0.0, w1, 0.0
        elif k == 3:
            l0, l1, l2, m0, m1, m2 = b2, 0.0, b0, w2, 0.0, w0
        elif k == 4:
            l0, l1, l2, m0, m1, m2 = 0.0, b2, b1, 0.0, w2, w1
        else:
            l0, l1, l2, m0, m1, m2 = 0.0, 0.0, b2, 0.0, 0.0, w2
        d0, d1, d2 = cross(w0, w1, w2, m0, m1, m2)
        out[3, 4 + k] = l0 + d0
        out[4, 4 + k] = l1 + d1
        out[5, 4 + k] = l2 + d2


@njit(cache=True)
def task_regressor(rot, trans, xi, xi_dot, ship_twist, ship_acc, rot_ws, gravity):
    """Task-space payload regressor W (6x10), ship axes, about the platform origin.

    Same as :func:`controllers.adaptive_robust.payload_task_regressor` (see there), on scalars.
    """
    td0, td1, td2, om0, om1, om2 = xi[0], xi[1], xi[2], xi[3], xi[4], xi[5]
    v_rel = transpose_times(rot, td0, td1, td2)
    w_rel = transpose_times(rot, om0, om1, om2)
    c = cross(om0, om1, om2, td0, td1, td2)
    a_rel = transpose_times(rot, xi_dot[0] - c[0], xi_dot[1] - c[1], xi_dot[2] - c[2])
    al_rel = transpose_times(rot, xi_dot[3], xi_dot[4], xi_dot[5])
    # X_sp^-1 acting on a motion (v, w): (R^T (v - p x w), R^T w)
    p0, p1, p2 = trans[0], trans[1], trans[2]
    ws0, ws1, ws2 = ship_twist[3], ship_twist[4], ship_twist[5]
    c = cross(p0, p1, p2, ws0, ws1, ws2)
    v_s = transpose_times(rot, ship_twist[0] - c[0], ship_twist[1] - c[1], ship_twist[2] - c[2])
    w_s = transpose_times(rot, ws0, ws1, ws2)
    als0, als1, als2 = ship_acc[3], ship_acc[4], ship_acc[5]
    c = cross(p0, p1, p2, als0, als1, als2)
    a_s = transpose_times(rot, ship_acc[0] - c[0], ship_acc[1] - c[1], ship_acc[2] - c[2])
    al_s = transpose_times(rot, als0, als1, als2)
    vp0, vp1, vp2 = v_s[0] + v_rel[0], v_s[1] + v_rel[1], v_s[2] + v_rel[2]
    wp0, wp1, wp2 = w_s[0] + w_rel[0], w_s[1] + w_rel[1], w_s[2] + w_rel[2]
    # + v_p x v_rel (spatial cross product of motions)
    c1 = cross(wp0, wp1, wp2, v_rel[0], v_rel[1], v_rel[2])
    c2 = cross(vp0, vp1, vp2, w_rel[0], w_rel[1], w_rel[2])
    c3 = cross(wp0, wp1, wp2, w_rel[0], w_rel[1], w_rel[2])
    # gravity in platform axes: (R_ws R)^T g = R^T (R_ws^T g)
    gs = transpose_times(rot_ws, gravity[0], gravity[1], gravity[2])
    gp = transpose_times(rot, gs[0], gs[1], gs[2])
    ap0 = a_s[0] + a_rel[0] + c1[0] + c2[0] - gp[0]
    ap1 = a_s[1] + a_rel[1] + c1[1] + c2[1] - gp[1]
    ap2 = a_s[2] + a_rel[2] + c1[2] + c2[2] - gp[2]
    alp0 = al_s[0] + al_rel[0] + c3[0]
    alp1 = al_s[1] + al_rel[1] + c3[1]
    alp2 = al_s[2] + al_rel[2] + c3[2]
    body = np.zeros((6, 10))
    _body_regressor_into(vp0, vp1, vp2, wp0, wp1, wp2, ap0, ap1, ap2, alp0, alp1, alp2, body)
    out = np.empty((6, 10))
    for i in range(3):
        for j in range(10):
            out[i, j] = rot[i, 0] * body[0, j] + rot[i, 1] * body[1, j] + rot[i, 2] * body[2, j]
            out[3 + i, j] = rot[i, 0] * body[3, j] + rot[i, 1] * body[4, j] + rot[i, 2] * body[5, j]
    return out


# rows of the work buffer of :func:`arc_law` (6 legs each)
ROW_S, ROW_X3D, ROW_F_MODEL, ROW_F_ROBUST, ROW_F_FRICTION = 0, 1, 2, 3, 4
ROW_YF_VISCOUS, ROW_YF_COULOMB, ROW_X3D_DOT, ROW_U, ROW_X3T = 5, 6, 7, 8, 9
ROW_BETA, ROW_KNOWN, ROW_FLOW_FACTOR, ROW_E, ROW_E_DOT = 10, 11, 12, 13, 14
WORK_ROWS = 15

# entries of the gains vector of :func:`arc_law`
(G_LAMBDA1, G_LAMBDA2, G_K1, G_K2, G_SB, G_WEIGHTING, G_MEAN_MASS, G_INTEGRAL_LIMIT, G_A1,
 G_INV_VS, G_VISCOUS_REFERENCE, G_RHO1, G_RHO2, G_GAMMA, G_G, G_K0, G_CLC, G_PS, G_PR, G_N,
 G_FMIN) = range(21)  # fmt: skip
LAW_GAINS = 21

# entries of the settings vector of :func:`arc_update`
(U_K0, U_G, U_RHO2, U_GAMMA, U_DELTA, U_A_LIM, U_ADAPT_PAYLOAD, U_MASS_MIN, U_MASS_MAX, U_LO,
 U_HI, U_ADAPT_FRICTION, U_INDIVIDUAL, U_B_MAX, U_C_MAX) = range(15)  # fmt: skip
UPDATE_SETTINGS = 15


@njit(cache=True)
def arc_law(
    lengths, velocity, x3, l_d, ld_dot, ld_ddot,
    rot, trans, xi, xi_dot, ship_twist, ship_acc, rot_ws, gravity,
    mass, coriolis, grav_l, coupling, jac_inv,
    theta, theta0, friction, integral, a_hat, filt, filt_gains, dt, gains, work, y,
):  # fmt: skip
    """One sample of the control law, Eq. (15)-(26) (ours), friction (8f) and the command
    filter; returns V_s.

    Writes the rows ``ROW_*`` of ``work`` (15, 6) and the leg-space payload regressor ``y``
    (6, 10); updates ``integral`` (the clamped ``int(e) dt``), the command filter's state
    ``filt`` (2, 6: x3d estimate, dx3d/dt) and ``filt_gains = (alpha, beta / dt, started)`` in
    place. ``gains``: the ``G_*`` entries. ``friction`` (6, 2): estimates (b_i, F_ci).
    """
    lam1, lam2, k1, k2, sb = (
        gains[G_LAMBDA1], gains[G_LAMBDA2], gains[G_K1], gains[G_K2], gains[G_SB]
    )  # fmt: skip
    lim, a1, inv_vs = gains[G_INTEGRAL_LIMIT], gains[G_A1], gains[G_INV_VS]
    viscous_reference = gains[G_VISCOUS_REFERENCE] > 0.5
    # (loops, not array expressions: numba compiles a subroutine for each array expression)
    e = np.empty(6)
    e_dot = np.empty(6)
    for i in range(6):
        e[i] = lengths[i] - l_d[i]
        e_dot[i] = velocity[i] - ld_dot[i]
        integral[i] = min(max(integral[i] + dt * e[i], -lim), lim)
    s = np.empty(6)
    lr_dot = np.empty(6)
    lr_ddot = np.empty(6)
    lr_ddot_offset = np.empty(6)
    for i in range(6):
        s[i] = e_dot[i] + lam1 * e[i] + lam2 * integral[i]
        lr_dot[i] = ld_dot[i] - lam1 * e[i] - lam2 * integral[i]
        lr_ddot[i] = ld_ddot[i] - lam1 * e_dot[i] - lam2 * e[i]
        lr_ddot_offset[i] = lr_ddot[i] - ld_ddot[i]
    # -- step 1: model terms (desired compensation), payload regressor, friction, feedback
    xi_r_dot = matmul(jac_inv, lr_ddot_offset)
    for i in range(6):
        xi_r_dot[i] = xi_dot[i] + xi_r_dot[i]
    w = task_regressor(rot, trans, xi, xi_r_dot, ship_twist, ship_acc, rot_ws, gravity)
    for i in range(6):  # y = J^-T w (a loop: J^-T is a Fortran-ordered view)
        for j in range(10):
            acc = 0.0
            for k in range(6):
                acc += jac_inv[k, i] * w[k, j]
            y[i, j] = acc
    theta_offset = np.empty(10)
    for i in range(10):
        theta_offset[i] = theta[i] - theta0[i]
    f_model = matmul(mass, lr_ddot)
    f_coriolis = matmul(coriolis, lr_dot)
    f_payload = matmul(y, theta_offset)
    for i in range(6):
        f_model[i] = f_model[i] + f_coriolis[i] + grav_l[i] + coupling[i]
        f_model[i] += f_payload[i]
    f_robust = np.empty(6)
    for i in range(6):
        yv = lr_dot[i] if viscous_reference else ld_dot[i]
        yc = math.tanh(ld_dot[i] * inv_vs)
        ff = friction[i, 0] * yv + friction[i, 1] * yc
        f_model[i] += ff
        work[ROW_YF_VISCOUS, i] = yv
        work[ROW_YF_COULOMB, i] = yc
        work[ROW_F_FRICTION, i] = ff
        f_robust[i] = -k1 * s[i] - k2 * math.tanh(s[i] / sb)
    if gains[G_WEIGHTING] > 0.5:
        f_robust = matmul(mass, f_robust)
        for i in range(6):
            f_robust[i] = f_robust[i] / gains[G_MEAN_MASS]
    # -- the command filter on x3d (its rate is dx3d/dt)
    started = filt_gains[2] > 0.5
    alpha, beta_over_dt = filt_gains[0], filt_gains[1]
    # -- step 2: hydraulic subsystem, Eq. (26)
    rho1, rho2, gamma, g, k0 = (
        gains[G_RHO1], gains[G_RHO2], gains[G_GAMMA], gains[G_G], gains[G_K0]
    )  # fmt: skip
    clc, ps, pr, n, fmin = gains[G_CLC], gains[G_PS], gains[G_PR], gains[G_N], gains[G_FMIN]
    for i in range(6):
        x3d = (f_model[i] + f_robust[i]) / a1
        if started:
            pred = filt[0, i] + dt * filt[1, i]
            r = x3d - pred
            filt[0, i] = pred + alpha * r
            filt[1, i] = filt[1, i] + beta_over_dt * r
        else:
            filt[0, i] = x3d
            filt[1, i] = 0.0
        x3d_dot = filt[1, i]
        xt = x3[i] - x3d
        ph = gamma * xt + math.copysign(math.sqrt(abs(xt)), xt)
        beta = rho2 * ph
        known = a1 * velocity[i] + clc * x3[i] + x3d_dot / g
        q = known - rho1 * ph - (a_hat[i] + beta)
        pl = x3[i] / ps
        if q >= 0.0:
            fi = math.sqrt(max(1.0 - pl - n * pr / ps, 0.0))
        else:
            fi = math.sqrt(max(n + pl - pr / ps, 0.0))
        fi = max(fi, fmin)
        work[ROW_S, i] = s[i]
        work[ROW_X3D, i] = x3d
        work[ROW_F_MODEL, i] = f_model[i]
        work[ROW_F_ROBUST, i] = f_robust[i]
        work[ROW_X3D_DOT, i] = x3d_dot
        work[ROW_U, i] = q / (k0 * fi)
        work[ROW_X3T, i] = xt
        work[ROW_BETA, i] = beta
        work[ROW_KNOWN, i] = known
        work[ROW_FLOW_FACTOR, i] = fi
        work[ROW_E, i] = e[i]
        work[ROW_E_DOT, i] = e_dot[i]
    filt_gains[2] = 1.0
    return 0.5 * np.dot(s, matmul(mass, s))


@njit(cache=True)
def arc_update(u, work, y, a_hat, theta, friction, rates, friction_rates, com_min, com_max,
               dt, settings):  # fmt: skip
    """The estimators after saturation, in place; returns True when the payload projection
    clipped.

    * I&I (exact over the sample) with the applied current ``u``,
      ``F = K0 f u - (A1 x2 + C_lc x3 + x3d_dot / g)``, clamped at ``a_lim``;
    * payload: ``theta - dt Gamma Y^T s``, projected (:func:`project_payload`) when outside;
    * friction: ``theta_f - dt Gamma_f Y_f^T s`` with ``Gamma_f = Gamma (1 1^T + f I)`` per
      coefficient (the step of leg i: ``rates[j] (sum_k Y_f[k, j] s_k + f Y_f[i, j] s_i)``),
      clipped to ``[0, (b_max, F_c_max)]``.

    ``settings``: the ``U_*`` entries.
    """
    k0, g, rho2, gamma = settings[U_K0], settings[U_G], settings[U_RHO2], settings[U_GAMMA]
    delta, a_lim = settings[U_DELTA], settings[U_A_LIM]
    s = work[ROW_S]
    for i in range(6):
        c = k0 * work[ROW_FLOW_FACTOR, i] * u[i] - work[ROW_KNOWN, i] + work[ROW_BETA, i]
        rate = g * rho2 * (gamma + 0.5 / math.sqrt(abs(work[ROW_X3T, i]) + delta))
        value = -c + (a_hat[i] + c) * math.exp(-rate * dt)
        a_hat[i] = min(max(value, -a_lim), a_lim)
    active = False
    if settings[U_ADAPT_PAYLOAD] > 0.5:
        step = np.empty(10)  # theta - dt rates Y^T s
        for i in range(10):
            acc = 0.0
            for k in range(6):
                acc += y[k, i] * s[k]
            step[i] = theta[i] - dt * rates[i] * acc
        mmin, mmax = settings[U_MASS_MIN], settings[U_MASS_MAX]
        lo, hi = settings[U_LO], settings[U_HI]
        if not sigma_in_bounds(step, mmin, mmax, com_min, com_max, lo, hi):
            step, active = project_payload(step, mmin, mmax, com_min, com_max, lo, hi)
        for i in range(10):
            theta[i] = step[i]
    if settings[U_ADAPT_FRICTION] > 0.5:
        individual = settings[U_INDIVIDUAL]
        for j in range(2):
            row = ROW_YF_VISCOUS + j
            upper = settings[U_B_MAX + j]
            common = 0.0
            for i in range(6):
                common += work[row, i] * s[i]
            for i in range(6):
                d = dt * friction_rates[j] * (common + individual * work[row, i] * s[i])
                friction[i, j] = min(max(friction[i, j] - d, 0.0), upper)
    return active


# entries of the buffer of the estimates a step's law used (the signals show them)
SHOWN_A_HAT, SHOWN_THETA, SHOWN_FRICTION, SHOWN_SIZE = 0, 6, 16, 28


@njit(cache=True)
def arc_step(
    g_map, g_dot, mass_full, coriolis_full, gravity_full, with_ship, v_rel, jac, jac_dot,
    blocks, matrices, vectors,
    lengths, velocity, x3, l_d, ld_dot, ld_ddot,
    rot, trans, xi, xi_dot, ship_twist, ship_acc, rot_ws, gravity,
    theta, theta0, friction, integral, a_hat, filt, filt_gains, dt, gains, work, y,
    limit, u_sat, shown, rates, friction_rates, com_min, com_max, settings,
):  # fmt: skip
    """One whole sample of the adaptive robust controller in one compiled call: the leg-space
    model terms from the tree quantities
    (the two halves of :func:`stewart_pin._dynamics_kernels.projection_kernel`), the law
    (:func:`arc_law`), the
    saturation at ``limit`` into ``u_sat``, and, for a finite
    command, the estimators (:func:`arc_update`) after ``shown`` has kept the estimates the
    law used (``SHOWN_*``).

    Returns ``(status, V_s, projection_active)``: status 0 (fine), 1 (a singular leg
    Jacobian: nothing updated), 2 (a non-finite command: the estimators not updated).
    """
    task_projection_into(g_map, g_dot, mass_full, coriolis_full, gravity_full, with_ship, v_rel,
                         blocks, matrices, vectors)  # fmt: skip
    if not leg_projection_into(jac, jac_dot, matrices, vectors):
        return 1, 0.0, False
    return arc_step_projected(
        matrices, vectors, lengths, velocity, x3, l_d, ld_dot, ld_ddot, rot, trans, xi, xi_dot,
        ship_twist, ship_acc, rot_ws, gravity, theta, theta0, friction, integral, a_hat, filt,
        filt_gains, dt, gains, work, y, limit, u_sat, shown, rates, friction_rates, com_min,
        com_max, settings,
    )  # fmt: skip


@njit(cache=True)
def arc_step_projected(
    matrices, vectors, lengths, velocity, x3, l_d, ld_dot, ld_ddot,
    rot, trans, xi, xi_dot, ship_twist, ship_acc, rot_ws, gravity,
    theta, theta0, friction, integral, a_hat, filt, filt_gains, dt, gains, work, y,
    limit, u_sat, shown, rates, friction_rates, com_min, com_max, settings,
):  # fmt: skip
    """:func:`arc_step` from the leg-space model terms already in ``matrices`` (``[2]`` M_l,
    ``[3]`` C_l, ``[4]`` J^-1) and ``vectors`` (``[2]`` G_l, ``[3]`` h_l), the layout of
    :func:`stewart_pin._dynamics_kernels.projection_kernel`: the law, the saturation and the
    estimators. Returns ``(status, V_s, projection_active)`` (status 0 or 2, as
    :func:`arc_step`)."""
    v_s = arc_law(
        lengths, velocity, x3, l_d, ld_dot, ld_ddot, rot, trans, xi, xi_dot, ship_twist,
        ship_acc, rot_ws, gravity, matrices[2], matrices[3], vectors[2], vectors[3],
        matrices[4], theta, theta0, friction, integral, a_hat, filt, filt_gains, dt, gains,
        work, y,
    )  # fmt: skip
    finite = True
    for i in range(6):
        value = work[ROW_U, i]
        if not math.isfinite(value):
            finite = False
        u_sat[i] = min(max(value, -limit), limit)
    if not finite:
        return 2, v_s, False
    for i in range(6):
        shown[SHOWN_A_HAT + i] = a_hat[i]
        shown[SHOWN_FRICTION + 2 * i] = friction[i, 0]
        shown[SHOWN_FRICTION + 2 * i + 1] = friction[i, 1]
    for i in range(10):
        shown[SHOWN_THETA + i] = theta[i]
    active = arc_update(u_sat, work, y, a_hat, theta, friction, rates, friction_rates, com_min,
                        com_max, dt, settings)  # fmt: skip
    return 0, v_s, active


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


@njit(cache=True)
def project_payload(theta, mass_min, mass_max, com_min, com_max, lo, hi):
    """Compiled :func:`controllers.adaptive_robust.project_payload_parameters` (same steps).

    Returns (theta, active); ``theta`` itself when nothing is clipped.
    """
    m_raw = theta[0]
    hx, hy, hz = theta[1], theta[2], theta[3]
    m = min(max(m_raw, mass_min), mass_max)
    m_conv = m_raw if m_raw > 0.0 else m
    k = 1.0 / m_conv
    c_raw = np.array([hx * k, hy * k, hz * k])
    sxx = theta[4] - k * (hy * hy + hz * hz)
    syy = theta[6] - k * (hx * hx + hz * hz)
    szz = theta[9] - k * (hx * hx + hy * hy)
    sxy, sxz, syz = theta[5] + k * hx * hy, theta[7] + k * hx * hz, theta[8] + k * hy * hz
    ht = 0.5 * (sxx + syy + szz)
    sigma = np.empty((3, 3))
    sigma[0, 0], sigma[1, 1], sigma[2, 2] = ht - sxx, ht - syy, ht - szz
    sigma[0, 1] = sigma[1, 0] = -sxy
    sigma[0, 2] = sigma[2, 0] = -sxz
    sigma[1, 2] = sigma[2, 1] = -syz
    c = np.empty(3)
    active = m != m_raw
    for i in range(3):
        c[i] = min(max(c_raw[i], com_min[i]), com_max[i])
        if c[i] != c_raw[i]:
            active = True
    a00, a11, a22 = sigma[0, 0], sigma[1, 1], sigma[2, 2]
    a01, a02, a12 = sigma[0, 1], sigma[0, 2], sigma[1, 2]
    inside = _pd(a00 - lo, a11 - lo, a22 - lo, a01, a02, a12) and _pd(
        hi - a00, hi - a11, hi - a22, -a01, -a02, -a12
    )
    if not inside:
        values, vectors = np.linalg.eigh(sigma)
        for i in range(3):
            values[i] = min(max(values[i], lo), hi)
        sigma = (vectors * values) @ vectors.T
        active = True
    if not active:
        return theta, False
    tr = sigma[0, 0] + sigma[1, 1] + sigma[2, 2]
    cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    io = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            ic = (tr if i == j else 0.0) - sigma[i, j]
            io[i, j] = ic + m * ((cc if i == j else 0.0) - c[i] * c[j])
    out = np.empty(10)
    out[0] = m
    out[1], out[2], out[3] = m * c[0], m * c[1], m * c[2]
    out[4], out[5], out[6] = io[0, 0], io[0, 1], io[1, 1]
    out[7], out[8], out[9] = io[0, 2], io[1, 2], io[2, 2]
    return out, True


# layout of one knot of the leg-space model terms (a row of the (2, TERMS_SIZE) buffer of
# :func:`model_terms_knot`): M_l, C_l, J^-1 (row-major 6x6 each), G_l, the coupling without the
# ship's acceleration n_l, the leg-space ship-acceleration coupling K_l (row-major 6x6)
TERMS_MASS, TERMS_CORIOLIS, TERMS_JACOBIAN_INV, TERMS_GRAVITY, TERMS_COUPLING = 0, 36, 72, 108, 114
TERMS_SHIP_COUPLING, TERMS_SIZE = 120, 156


@njit(cache=True)
def ship_acceleration_coupling(g_map, mass_full, blocks, ship_start, jinv, out):
    """``out`` (6, 6) = ``K_l = J^-T G_r^T M_rs``: the leg-space coupling ``h_l`` is linear in
    the ship's acceleration ``a_s`` (``rnea`` is linear in the accelerations), ``h_l = n_l +
    K_l a_s``, with ``M_rs`` the relative rows' ship columns of the CRBA's mass matrix (the ship
    joint's rows come first: ``M_rs = M_sr^T``, in the valid upper triangle)."""
    coupling_p = np.zeros((6, 6))
    for b in range(blocks.shape[0]):
        start, size = blocks[b, 0], blocks[b, 1]
        for i in range(size):
            r = start + i
            for c in range(6):
                m_rc = mass_full[ship_start + c, r]
                for a in range(6):
                    coupling_p[a, c] += g_map[r, a] * m_rc
    for a in range(6):
        for c in range(6):
            acc = 0.0
            for k in range(6):
                acc += jinv[k, a] * coupling_p[k, c]
            out[a, c] = acc


@njit(cache=True)
def model_terms_knot(g_map, mass_full, blocks, ship_start, matrices, vectors, a_ship, knots):
    """A new knot: ``knots[1] = knots[0]`` (the previous), then ``knots[0]`` = the leg-space
    terms the projection left in ``matrices`` and ``vectors`` (``TERMS_*`` layout), the ship's
    acceleration ``a_ship`` taken out of the coupling (:func:`ship_acceleration_coupling`)."""
    for k in range(TERMS_SIZE):
        knots[1, k] = knots[0, k]
    knot_row_into(g_map, mass_full, blocks, ship_start, matrices, vectors, a_ship, knots[0])


@njit(cache=True)
def knot_row_into(g_map, mass_full, blocks, ship_start, matrices, vectors, a_ship, row):
    """One knot's leg-space terms into ``row`` (``TERMS_*`` layout), from the projection in
    ``matrices`` and ``vectors`` (see :func:`model_terms_knot`)."""
    coupling = np.empty((6, 6))
    ship_acceleration_coupling(g_map, mass_full, blocks, ship_start, matrices[4], coupling)
    for i in range(6):
        known = 0.0
        for j in range(6):
            row[TERMS_MASS + 6 * i + j] = matrices[2, i, j]
            row[TERMS_CORIOLIS + 6 * i + j] = matrices[3, i, j]
            row[TERMS_JACOBIAN_INV + 6 * i + j] = matrices[4, i, j]
            row[TERMS_SHIP_COUPLING + 6 * i + j] = coupling[i, j]
            known += coupling[i, j] * a_ship[j]
        row[TERMS_GRAVITY + i] = vectors[2, i]
        row[TERMS_COUPLING + i] = vectors[3, i] - known


@njit(cache=True)
def model_terms_knot_ahead(g_map, g_dot, mass_full, coriolis_full, gravity_full, with_ship,
                           v_rel, jac, jac_dot, blocks, ship_start, a_ship, matrices, vectors,
                           row):  # fmt: skip
    """A knot computed a block ahead (the compiled loop): the projection :func:`arc_step`
    makes of the tree's terms into ``matrices`` and ``vectors`` (what the knot's sample's law
    reads) and :func:`knot_row_into`'s ``row``. Returns False for a singular leg Jacobian
    (the sample then goes through :func:`arc_step`, which reports it)."""
    task_projection_into(g_map, g_dot, mass_full, coriolis_full, gravity_full, with_ship, v_rel,
                         blocks, matrices, vectors)  # fmt: skip
    if not leg_projection_into(jac, jac_dot, matrices, vectors):
        return False
    knot_row_into(g_map, mass_full, blocks, ship_start, matrices, vectors, a_ship, row)
    return True


@njit(cache=True)
def model_terms_extrapolated(knots, fraction, a_ship, matrices, vectors):
    """The leg-space terms ``fraction`` knot intervals after the last knot, extrapolated
    linearly from the last two (``last + fraction (last - previous)``), the coupling with the
    ship's acceleration ``a_ship`` of this sample, into ``matrices`` and ``vectors`` (the
    layout :func:`arc_step_projected` reads)."""
    for i in range(6):
        coupling = 0.0
        for j in range(6):
            k = 6 * i + j
            last = knots[0, TERMS_MASS + k]
            matrices[2, i, j] = last + fraction * (last - knots[1, TERMS_MASS + k])
            last = knots[0, TERMS_CORIOLIS + k]
            matrices[3, i, j] = last + fraction * (last - knots[1, TERMS_CORIOLIS + k])
            last = knots[0, TERMS_JACOBIAN_INV + k]
            matrices[4, i, j] = last + fraction * (last - knots[1, TERMS_JACOBIAN_INV + k])
            last = knots[0, TERMS_SHIP_COUPLING + k]
            coupling += (last + fraction * (last - knots[1, TERMS_SHIP_COUPLING + k])) * a_ship[j]
        last = knots[0, TERMS_GRAVITY + i]
        vectors[2, i] = last + fraction * (last - knots[1, TERMS_GRAVITY + i])
        last = knots[0, TERMS_COUPLING + i]
        vectors[3, i] = last + fraction * (last - knots[1, TERMS_COUPLING + i]) + coupling


# ---------------------------------------------------------------------- the compiled loop
class ArcConstants(NamedTuple):
    """What the compiled samples of the adaptive robust controller read only."""

    law: FloatArray1  # the G_* gains of arc_law
    settings: FloatArray1  # the U_* settings of arc_update
    rates: FloatArray1  # payload adaptation rates
    friction_rates: FloatArray1
    com_min: FloatArray1  # [m]
    com_max: FloatArray1
    gravity: FloatArray1  # [m/s^2]
    theta_nominal: FloatArray1
    no_input: FloatArray1  # zeros: the observer's input without feedforward
    every: int  # model_terms_every
    ship_start: int
    rated: float  # [mA]
    area_ratio: float  # n
    observer_alpha: float
    observer_beta_over_dt: float
    feedforward: bool  # the observer's reference feedforward


class ArcState(NamedTuple):
    """The controller's own arrays that its compiled samples update (the arrays
    :meth:`~controllers.adaptive_robust.AdaptiveRobustController.get_state` reads: the
    simulator packs them for the compiled call and copies them back before the law's sync)."""

    observer_position: FloatArray1
    observer_rate: FloatArray1
    previous_acceleration: FloatArray1  # the last reference's leg accelerations
    output: FloatArray1  # the held (saturated) command [mA]
    integral: FloatArray1
    theta_hat: FloatArray1
    friction_hat: FloatArray2  # (6, 2)
    disturbance_hat: FloatArray1
    filter_state: FloatArray2  # (2, 6)
    filter_gains: FloatArray1  # alpha, beta / dt, started
    knots: FloatArray2  # (2, TERMS_SIZE)
    counters: IntArray1  # int64: knots held, samples since the last knot
    work: FloatArray2  # the law's rows (ROW_*)
    shown: FloatArray1
    regressor: FloatArray2
    matrices: FloatArray3  # the extrapolated leg-space terms
    vectors: FloatArray2
    u_sat: FloatArray1  # the last sample's command [mA]
    velocity: FloatArray1  # its velocity estimate [m/s]
    x3: FloatArray1  # its load pressures [Pa]
    last: FloatArray1  # its V_s and projection flag
    saved: FloatArray1  # a sample's starting state (arc_save), for a sample given back


class ArcBlock(NamedTuple):
    """The knots of the model terms of a block's samples, computed ahead (Pinocchio's
    passes at the desired state: :meth:`AdaptiveRobustController._command`'s)."""

    knot_at: IntArray1  # int64 per step of the block: the knot's index, -1: none
    matrices: FloatArray4  # (knots, 5, 6, 6) the projections
    vectors: FloatArray3  # (knots, 4, 6)
    rows: FloatArray2  # (knots, TERMS_SIZE)
    ok: BoolArray1  # bool: a regular leg Jacobian


@njit(cache=True)
def _save_state(st, saved):
    """``saved`` <- the sample's starting state (undone by :func:`_restore_state`).

    (Two kernels, not one with a direction flag: a flag passed as a constant makes numba
    compile a copy per value.)"""
    k = 0
    for a in (st.observer_position, st.observer_rate, st.previous_acceleration, st.integral,
              st.disturbance_hat, st.filter_gains, st.theta_hat):  # fmt: skip
        for i in range(a.shape[0]):
            saved[k] = a[i]
            k += 1
    for a in (st.friction_hat, st.filter_state, st.knots):
        for i in range(a.shape[0]):
            for m in range(a.shape[1]):
                saved[k] = a[i, m]
                k += 1
    for i in range(2):
        saved[k] = float(st.counters[i])
        k += 1


@njit(cache=True)
def _restore_state(st, saved):
    """The sample's starting state back from ``saved`` (:func:`_save_state`'s order)."""
    k = 0
    for a in (st.observer_position, st.observer_rate, st.previous_acceleration, st.integral,
              st.disturbance_hat, st.filter_gains, st.theta_hat):  # fmt: skip
        for i in range(a.shape[0]):
            a[i] = saved[k]
            k += 1
    for a in (st.friction_hat, st.filter_state, st.knots):
        for i in range(a.shape[0]):
            for m in range(a.shape[1]):
                a[i, m] = saved[k]
                k += 1
    for i in range(2):
        st.counters[i] = int(saved[k])
        k += 1


@njit(cache=True, inline="always")
def arc_sample(ac, st, blk, j, lengths, pressures, l_d, ld_dot, ld_ddot, rot, trans, xi,
               xi_dot, ship_twist, ship_acc, rot_ws, dt):  # fmt: skip
    """One sample of :meth:`BaseController.step` and
    :meth:`AdaptiveRobustController._command` on arrays: the input check, the observer, the
    model terms (the block's knot computed ahead, or extrapolated), :func:`arc_step_projected`;
    the command into ``st.u_sat``. Returns False (the state as it was, :func:`_restore_state`)
    when the sample must go through the Python path (a non-finite input or command, a
    singular knot): it reports those."""
    if not all_finite(lengths, pressures, l_d, ld_dot, ld_ddot):
        return False
    _save_state(st, st.saved)
    x3 = load_pressures(pressures, ac.area_ratio)
    previous = st.previous_acceleration
    tracker_update_into(
        st.observer_position, st.observer_rate, lengths, dt, previous,
        ld_ddot if ac.feedforward else ac.no_input, ac.feedforward, ac.observer_alpha,
        ac.observer_beta_over_dt,
    )  # fmt: skip
    for i in range(6):
        previous[i] = ld_ddot[i]
        st.velocity[i] = st.observer_rate[i]
        st.x3[i] = x3[i]
    every = ac.every
    held, since = st.counters[0], st.counters[1]
    velocity = st.velocity
    if every > 1 and held > 0 and since < every:
        fraction = since / every if held > 1 else 0.0
        model_terms_extrapolated(st.knots, fraction, ship_acc, st.matrices, st.vectors)
        matrices, vectors = st.matrices, st.vectors
        knot = -1
    else:
        knot = blk.knot_at[j]
        if knot < 0 or not blk.ok[knot]:
            _restore_state(st, st.saved)
            return False
        matrices, vectors = blk.matrices[knot], blk.vectors[knot]
    status, v_s, active = arc_step_projected(
        matrices, vectors, lengths, velocity, x3, l_d, ld_dot, ld_ddot, rot, trans, xi, xi_dot,
        ship_twist, ship_acc, rot_ws, ac.gravity, st.theta_hat, ac.theta_nominal,
        st.friction_hat, st.integral, st.disturbance_hat, st.filter_state, st.filter_gains, dt,
        ac.law, st.work, st.regressor, ac.rated, st.u_sat, st.shown, ac.rates,
        ac.friction_rates, ac.com_min, ac.com_max, ac.settings,
    )  # fmt: skip
    if status != 0:
        _restore_state(st, st.saved)
        return False
    if knot < 0:
        st.counters[1] = since + 1
    elif every > 1:
        for m in range(TERMS_SIZE):
            st.knots[1, m] = st.knots[0, m]
            st.knots[0, m] = blk.rows[knot, m]
        st.counters[0] = min(held + 1, 2)
        st.counters[1] = 1
    st.last[0] = v_s
    st.last[1] = 1.0 if active else 0.0
    return True


@njit(cache=True, inline="always")
def arc_loop_sample(loop, ac, st, blk, j, t, dt, supply):
    """One controller sample of the compiled loop with this law: the measurement and the
    supervisor's quiet checks (:func:`~stewart_pin.simulation._loop_sample.sample_inputs`),
    :func:`arc_sample`, then the command faults, the end-stop guard and the updates
    (:func:`~stewart_pin.simulation._loop_sample.sample_command`): :meth:`Simulator._control`
    and :meth:`Simulator._command`. Returns False, nothing changed, for a sample the general
    composition must take."""
    taken, lengths, pressures, filtered, baseline = sample_inputs(loop, j, t, dt, supply)
    if not taken:
        return False
    m, r = loop.measured, loop.references
    if not arc_sample(ac, st, blk, j, lengths, pressures, r.leg_lengths[j], r.leg_rates[j],
                      r.leg_accelerations[j], r.rotations[j], r.translations[j], r.twists[j],
                      r.accelerations[j], m.twist[j], m.acceleration[j], m.rotation[j], dt):
        return False  # fmt: skip
    if not sample_command(loop, j, t, st.u_sat, st.output, lengths, filtered, baseline):
        _restore_state(st, st.saved)
        return False
    return True


_ARC_STATE_ROW = LAW_CALL_ROW + layout_rows(ArcConstants)


@njit(cache=True)
def arc_interval(block, call, tree, j0, stop, step0, k, evaluate, supply, dt):
    """The compiled loop's steps ``j0 <= j < stop`` of a block (``step0``: the block's first
    step) with the adaptive robust controller (:class:`controllers.base.CompiledLaw`):
    controller samples (:func:`arc_loop_sample`), plant steps
    (:func:`~stewart_pin.simulation._step.interval_plant_step`, the mechanism evaluated at
    ``j0`` with ``evaluate``; the supply pressure of each step from the loop's fault tables,
    its first sample measuring ``supply`` [Pa], the later ones the step's before), output
    rows from ``k``; at a stop for the plant's Pinocchio pass, the pass's tree map into
    ``tree`` (:func:`~stewart_pin.simulation._step.mapped_mechanism_due`). Returns
    ``(LoopStatus, next step, next row)``. ``block`` is the block's
    packed set (:data:`~stewart_pin.simulation._step.LOOP_BLOCK_BUNDLES`, then an
    :class:`ArcBlock`), ``call`` the call's
    (:data:`~stewart_pin.simulation._step.LOOP_CALL_BUNDLES`, then :class:`ArcConstants`
    and :class:`ArcState`; :func:`stewart_pin.packed.pack` of a tuple): their views are taken
    here, by name."""
    loop = loop_views(block, call)
    ac = unpack(ArcConstants, call, LAW_CALL_ROW)
    st = unpack(ArcState, call, _ARC_STATE_ROW)
    blk = unpack(ArcBlock, block, LAW_BLOCK_ROW)
    pc, plant = loop.plant_constants, loop.plant
    j = j0
    while j < stop:
        if j > j0 and mechanism_due(pc, plant):
            return mapped_mechanism_due(tree, plant, loop.ship, j), j, k
        step = step0 + j
        t = loop.times[j]
        if step % pc.substeps == 0:
            if not arc_loop_sample(loop, ac, st, blk, j, t, dt, supply):
                return 2, j, k  # LoopStatus.GENERAL_SAMPLE
        output = step % pc.output_every == 0
        supply = loop.faults.supply[j]  # (the next sample measures the supply of this step)
        code = interval_plant_step(pc, plant, loop.ship, loop.given, j, t, evaluate and j == j0,
                                   output, loop.rows, k, supply)  # fmt: skip
        if code == 4:
            return 4, j, k  # LoopStatus.SINGULAR
        if output:
            k += 1
        j += 1
        if code != 0:
            return 3, j, k  # LoopStatus.STATE_CHECK
    return 0, j, k  # LoopStatus.DONE
