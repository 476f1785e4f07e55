"""Compiled RK4 step of the platform's plant (numba): legs, hydraulics and the task-space ODE.

The hydraulics come from :func:`stewart_pin.hydraulics._kernel.hydraulic_derivative`, the
same compiled equations :meth:`HydraulicPlant.derivative` runs.
:func:`plant_step` evaluates or extrapolates the mechanism's ``M_p^-1`` and bias and integrates
one step with :func:`rk4_step`, which extrapolates them linearly to its stages (see
:mod:`stewart_pin.simulation.simulator`).
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np
from numba import njit

from .._dynamics_kernels import mass_bias_kernel
from .._kinematics_kernels import leg_lengths_into, legs_into
from .._model_kernels import TreeMapBundle, tree_map_into
from ..hydraulics._kernel import hydraulic_derivative
from ..packed import (
    BoolArray1,
    FloatArray1,
    FloatArray2,
    FloatArray3,
    IntArray1,
    IntArray2,
    Packed,
    ReadOnlyFloatArray2,
    layout_rows,
    pack,
    unpack,
)
from ..small_linalg import rpy_into
from ._supervisor_kernels import SupervisorQuiet
from .faults.compiled import FaultTables

__all__ = [
    "GivenBuffers",
    "LoopStatus",
    "MeasuredShip",
    "BlockSteps",
    "LAW_BLOCK_ROW",
    "LAW_CALL_ROW",
    "PlantBuffers",
    "PlantConstants",
    "ReferenceArrays",
    "ShipBlock",
    "interval_plant_step",
    "loop_views",
    "mapped_mechanism_due",
    "pack_loop_set",
    "mechanism_due",
    "take_given",
    "ROW_CONFIDENCE",
    "ROW_CURRENTS",
    "ROW_LEGS_REFERENCE",
    "ROW_LOOP_RESIDUAL",
    "ROW_MODE",
    "ROW_POSE_ROTATION",
    "ROW_POSE_TRANSLATION",
    "ROW_PRESSURES",
    "ROW_SHIP_MEASURED",
    "ROW_SHIP_POSE",
    "ROW_SIZE",
    "ROW_TIME",
    "ROW_WIDTH",
    "StepStatus",
    "measurement_arrays",
    "plant_step",
    "sample_row",
    "split_row",
    "state_check",
    "MECH_BIAS",
    "MECH_BIAS_RATE",
    "MECH_MASS_INV",
    "MECH_MASS_INV_RATE",
    "HYD_SUPPLY",
    "MECH_SIZE",
    "MECH_VALID",
    "SAMPLE_CURRENTS",
    "SAMPLE_LEGS_DESIRED",
    "SAMPLE_POSE_IN_SHIP",
    "SAMPLE_PRESSURES",
    "SAMPLE_RESIDUAL",
    "SAMPLE_SHIP_AT_PLATFORM",
    "SPLIT_SENSING",
    "SPLIT_SHIP_USED",
    "SPLIT_TRACKING",
    "finite_vector",
]


class StepStatus(IntEnum):
    """What :func:`state_check`, :func:`rk4_step` and :func:`plant_step` return: the compiled
    code returns these integers (plain ints: numba boxes an enum member through the class, half
    a microsecond a call), which compare equal to the members."""

    SOUND = 0
    NON_FINITE = 1
    """A state entry is NaN or infinite."""
    TWIST_ABOVE_BOUND = 2
    """The platform's twist above its bound."""
    FAR_FROM_NEUTRAL = 3
    """The platform farther from its neutral pose than the bound."""
    SINGULAR_MASS = 4
    """A singular task-space mass matrix (:func:`plant_step`; its outputs not written)."""


@njit(cache=True)
def _exp3_left(delta, rotation, out):
    """out = exp([delta]x) @ rotation (Rodrigues)."""
    theta2 = delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]
    theta = math.sqrt(theta2)
    if theta < 1e-8:
        a = 1.0 - theta2 / 6.0
        b = 0.5 - theta2 / 24.0
    else:
        a = math.sin(theta) / theta
        b = (1.0 - math.cos(theta)) / theta2
    x, y, z = delta[0], delta[1], delta[2]
    e = np.empty((3, 3))
    e[0, 0] = 1.0 - b * (y * y + z * z)
    e[1, 1] = 1.0 - b * (x * x + z * z)
    e[2, 2] = 1.0 - b * (x * x + y * y)
    e[0, 1] = -a * z + b * x * y
    e[1, 0] = a * z + b * x * y
    e[0, 2] = a * y + b * x * z
    e[2, 0] = -a * y + b * x * z
    e[1, 2] = -a * x + b * y * z
    e[2, 1] = a * x + b * y * z
    for i in range(3):
        for j in range(3):
            out[i, j] = (
                e[i, 0] * rotation[0, j] + e[i, 1] * rotation[1, j] + e[i, 2] * rotation[2, j]
            )


@njit(cache=True)
def _stage(base, top, rotation, translation, xi, hyd, u, mass_inv, bias, lmin, c, xi_dot, dhyd,
           lengths, rates, force, mass_inv_rate, bias_rate, tau, legs, x, wrench):  # fmt: skip
    """The rates at one RK4 stage: ``xi_dot`` and ``dhyd``, with the stage's leg lengths,
    rates and forces (``legs``: the scratch arrays of :func:`legs_into`)."""
    vectors, units, arms, jac, jac_dot = legs
    legs_into(base, top, rotation, translation, xi, vectors, lengths, units, arms, jac, jac_dot)
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += jac[i, j] * xi[j]
        rates[i] = acc
        x[i] = lengths[i] - lmin
    hydraulic_derivative(c, hyd, x, rates, u, dhyd, force)
    for j in range(6):
        acc = -(bias[j] + tau * bias_rate[j])
        for i in range(6):
            acc += jac[i, j] * force[i]
        wrench[j] = acc
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += (mass_inv[i, j] + tau * mass_inv_rate[i, j]) * wrench[j]
        xi_dot[i] = acc


@njit(cache=True)
def _next_stage(base, top, rotation, translation, xi, hyd, u, mass_inv, bias, lmin, c,
                mass_inv_rate, bias_rate, h, scale, xi_prev, a_prev, h_prev, out_a, out_h,
                xi_s, scratch):  # fmt: skip
    """RK4 stage at ``t + scale h``: the state moved along the previous stage's rates.

    Writes the stage's twist (its pose rate) into ``xi_s``, its acceleration and hydraulic
    rate into ``out_a`` and ``out_h``; ``scratch`` holds the work arrays.
    """
    delta, rot_s, t_s, hyd_s, lengths, rates, force, legs, x, wrench = scratch
    step = scale * h
    for i in range(6):
        xi_s[i] = xi[i] + step * a_prev[i]
    for i in range(3):
        delta[i] = step * xi_prev[3 + i]
        t_s[i] = translation[i] + step * xi_prev[i]
    _exp3_left(delta, rotation, rot_s)
    for i in range(hyd.shape[0]):
        hyd_s[i] = hyd[i] + step * h_prev[i]
    _stage(base, top, rot_s, t_s, xi_s, hyd_s, u, mass_inv, bias, lmin, c, out_a, out_h,
           lengths, rates, force, mass_inv_rate, bias_rate, step, legs, x, wrench)  # fmt: skip


@njit(cache=True)
def rk4_step(
    base,
    top,
    rotation,
    translation,
    xi,
    hyd,
    u,
    mass_inv,
    bias,
    h,
    lmin,
    c,
    mass_inv_rate,
    bias_rate,
    neutral_translation,
    twist_bound,
    offset_bound,
    new_rotation,
    new_translation,
    new_xi,
    new_hyd,
    lengths,
    rates,
    force,
):
    """One RK4 step into the ``new_*`` arrays (the new state) and ``lengths``, ``rates``,
    ``force`` (at the step's start); returns the :func:`state_check` status of the new state
    (:class:`StepStatus`).

    ``mass_inv`` and ``bias`` are the mechanism's ``M_p^-1`` and ``b_p`` at the step's start;
    at stage time ``t + tau`` they are extrapolated linearly with the rates given (see
    :func:`plant_step`). (The work arrays are allocated once per call.)
    """
    nh = hyd.shape[0]
    a1 = np.empty(6)
    a2 = np.empty(6)
    a3 = np.empty(6)
    a4 = np.empty(6)
    h1 = np.empty(nh)
    h2 = np.empty(nh)
    h3 = np.empty(nh)
    h4 = np.empty(nh)
    xi2 = np.empty(6)
    xi3 = np.empty(6)
    xi4 = np.empty(6)
    legs = (np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 6)),
            np.empty((6, 6)))  # fmt: skip
    x = np.empty(6)
    wrench = np.empty(6)
    scratch = (np.empty(3), np.empty((3, 3)), np.empty(3), np.empty(nh), np.empty(6),
               np.empty(6), np.empty(6), legs, x, wrench)  # fmt: skip
    _stage(base, top, rotation, translation, xi, hyd, u, mass_inv, bias, lmin, c, a1, h1,
           lengths, rates, force, mass_inv_rate, bias_rate, 0.0, legs, x, wrench)  # fmt: skip
    args = (base, top, rotation, translation, xi, hyd, u, mass_inv, bias, lmin, c,
            mass_inv_rate, bias_rate, h)  # fmt: skip
    _next_stage(*args, 0.5, xi, a1, h1, a2, h2, xi2, scratch)
    _next_stage(*args, 0.5, xi2, a2, h2, a3, h3, xi3, scratch)
    _next_stage(*args, 1.0, xi3, a3, h3, a4, h4, xi4, scratch)
    delta = scratch[0]
    for i in range(3):
        delta[i] = h * ((xi[3 + i] + 2.0 * xi2[3 + i] + 2.0 * xi3[3 + i] + xi4[3 + i]) / 6.0)
        new_translation[i] = translation[i] + h * (
            (xi[i] + 2.0 * xi2[i] + 2.0 * xi3[i] + xi4[i]) / 6.0
        )
    _exp3_left(delta, rotation, new_rotation)
    sixth = h / 6.0
    for i in range(6):
        new_xi[i] = xi[i] + sixth * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i])
    for i in range(nh):
        new_hyd[i] = hyd[i] + sixth * (h1[i] + 2.0 * h2[i] + 2.0 * h3[i] + h4[i])
    lo, hi = c[0], c[1]
    for i in range(2 * 6):
        if new_hyd[i] < lo:
            new_hyd[i] = lo
        elif new_hyd[i] > hi:
            new_hyd[i] = hi
    return state_check(
        new_xi, new_hyd, new_translation, neutral_translation, twist_bound, offset_bound
    )


# layout of the mechanism-terms buffer of :func:`plant_step`
MECH_MASS_INV, MECH_BIAS, MECH_MASS_INV_RATE, MECH_BIAS_RATE, MECH_VALID = 0, 36, 42, 78, 84
MECH_SIZE = 85
HYD_SUPPLY = 2
"""The supply pressure's place in the hydraulic plant's compiled constants
(:meth:`~stewart_pin.hydraulics.HydraulicPlant.compiled_constants`)."""


@njit(cache=True)
def plant_step(
    base, top, rotation, translation, xi, hyd, u, g_map, mass_full, bias_full, blocks, h, lmin,
    c, evaluate, elapsed, interval, mechanism, neutral_translation, twist_bound, offset_bound,
    out_rotation, out_translation, out_xi, out_hyd, out_lengths, out_rates, out_force,
):  # fmt: skip
    """One step of the plant, its results into the ``out_*`` arrays (preallocated by the
    caller: no array crosses back to Python).

    The mechanism terms ``M_p^-1`` and ``b_p`` are evaluated every ``interval`` seconds (a
    whole number of steps): with ``evaluate``, from the tree's Pinocchio terms
    (:func:`stewart_pin._dynamics_kernels.mass_bias_kernel`), their rates taken from the previous
    evaluation ``interval`` earlier (zero without one); in between they are extrapolated
    linearly from the last evaluation, ``elapsed`` seconds before the step's start, and within
    the step at the RK4 stages (:func:`rk4_step`). ``mechanism`` (``MECH_*`` layout) holds the
    last evaluation, the rates and whether they are valid.

    Returns :func:`rk4_step`'s :class:`StepStatus`; ``SINGULAR_MASS`` for a singular
    task-space mass matrix (the outputs then not written).
    """
    rotation = np.ascontiguousarray(rotation)  # one layout for the callees (Pinocchio's is F)
    mass_inv_last = mechanism[MECH_MASS_INV:MECH_BIAS].reshape(6, 6)
    bias_last = mechanism[MECH_BIAS:MECH_MASS_INV_RATE]
    mass_inv_rate = mechanism[MECH_MASS_INV_RATE:MECH_BIAS_RATE].reshape(6, 6)
    bias_rate = mechanism[MECH_BIAS_RATE:MECH_VALID]
    if evaluate:
        mass_inv, bias, ok = mass_bias_kernel(g_map, mass_full, bias_full, blocks)
        if not ok:
            return 4  # StepStatus.SINGULAR_MASS
        if mechanism[MECH_VALID] > 0.5:
            for i in range(6):
                bias_rate[i] = (bias[i] - bias_last[i]) / interval
                for j in range(6):
                    mass_inv_rate[i, j] = (mass_inv[i, j] - mass_inv_last[i, j]) / interval
        else:
            bias_rate[:] = 0.0
            mass_inv_rate[:, :] = 0.0
        for i in range(6):
            bias_last[i] = bias[i]
            for j in range(6):
                mass_inv_last[i, j] = mass_inv[i, j]
        mechanism[MECH_VALID] = 1.0
    else:
        mass_inv = np.empty((6, 6))
        bias = np.empty(6)
        for i in range(6):
            bias[i] = bias_last[i] + elapsed * bias_rate[i]
            for j in range(6):
                mass_inv[i, j] = mass_inv_last[i, j] + elapsed * mass_inv_rate[i, j]
    return rk4_step(
        base, top, rotation, translation, xi, hyd, u, mass_inv, bias, h, lmin, c,
        mass_inv_rate, bias_rate, neutral_translation, twist_bound, offset_bound, out_rotation,
        out_translation, out_xi, out_hyd, out_lengths, out_rates, out_force,
    )  # fmt: skip


@njit(cache=True)
def state_check(xi, hyd, translation, neutral_translation, twist_bound, offset_bound):
    """:class:`StepStatus`: ``SOUND``, or ``NON_FINITE``, ``TWIST_ABOVE_BOUND``,
    ``FAR_FROM_NEUTRAL``."""
    total = 0.0
    twist = 0.0
    for i in range(6):
        total += xi[i]
        twist = max(twist, abs(xi[i]))
    for i in range(hyd.shape[0]):
        total += hyd[i]
    offset = 0.0
    for i in range(3):
        total += translation[i]
        offset = max(offset, abs(translation[i] - neutral_translation[i]))
    if not math.isfinite(total):
        return 1  # StepStatus.NON_FINITE
    if twist > twist_bound:
        return 2  # StepStatus.TWIST_ABOVE_BOUND
    if offset > offset_bound:
        return 3  # StepStatus.FAR_FROM_NEUTRAL
    return 0  # StepStatus.SOUND


@njit(cache=True)
def measurement_arrays(base, top, rotation, translation, hyd):
    """What the leg sensors report at a state: ``(lengths (6,), chamber pressures (6, 2),
    spool currents (6,))``, the hydraulic state laid out as ``P1, P2, spool, spool_rate``."""
    lengths = np.empty(6)
    leg_lengths_into(base, top, np.ascontiguousarray(rotation), translation, lengths)
    pressures = np.empty((6, 2))
    currents = np.empty(6)
    for k in range(6):
        pressures[k, 0] = hyd[k]
        pressures[k, 1] = hyd[6 + k]
        currents[k] = hyd[12 + k]
    return lengths, pressures, currents


@njit(cache=True)
def _compose(rot_a, pos_a, rot_b, pos_b, rot_out, pos_out):
    """``X_out = X_a X_b``."""
    for i in range(3):
        pos_out[i] = pos_a[i]
        for j in range(3):
            pos_out[i] += rot_a[i, j] * pos_b[j]
            acc = 0.0
            for k in range(3):
                acc += rot_a[i, k] * rot_b[k, j]
            rot_out[i, j] = acc


@njit(cache=True, inline="always")
def _pose_error_into(rot_d, pos_d, rot, pos, out, offset):
    """``out[offset:offset + 6]``: ``pos - pos_d`` (world axes) and the roll, pitch, yaw of
    ``R_d^T R``.

    (Written into its callers, :func:`sample_row` and :func:`split_row`: they pass constant
    offsets, ``SAMPLE_*`` and ``SPLIT_*``, and numba compiled a kernel of its own for each.)"""
    rel = np.empty((3, 3))
    for i in range(3):
        out[offset + i] = pos[i] - pos_d[i]
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += rot_d[k, i] * rot[k, j]
            rel[i, j] = acc
    rpy_into(rel, out, offset + 3)


# entries of the row :func:`sample_row` fills
SAMPLE_RESIDUAL, SAMPLE_SHIP_AT_PLATFORM, SAMPLE_POSE_IN_SHIP, SAMPLE_LEGS_DESIRED = 0, 6, 12, 18
SAMPLE_PRESSURES, SAMPLE_CURRENTS, SAMPLE_SIZE = 24, 36, 42


@njit(cache=True)
def sample_row(base, top, rot_ship, pos_ship, rot_p, pos_p, rot_wp, pos_wp, rot_n, pos_n, hyd,
               u, rated):  # fmt: skip
    """One output sample's pose figures in one pass (see ``SAMPLE_*`` for the layout).

    With ``X_ws`` the ship, ``X_sp`` the platform in the ship, ``X_wp`` where the platform is to
    stay and ``X_n`` the neutral pose: the residual ``X_ws X_sp`` against ``X_wp``, the ship's
    motion at the platform ``X_ws X_n`` against ``X_wp`` (both as position differences and
    roll, pitch, yaw of ``R_wp^T R``), ``X_sp`` itself (position, roll, pitch, yaw), the desired
    leg lengths ``IK(X_ws^-1 X_wp)``, the chamber pressures and the currents clipped at
    ``rated``.
    """
    rot_p = np.ascontiguousarray(rot_p)  # one layout for the callees (Pinocchio's is F)
    out = np.empty(SAMPLE_SIZE)
    rot = np.empty((3, 3))
    pos = np.empty(3)
    _compose(rot_ship, pos_ship, rot_p, pos_p, rot, pos)
    _pose_error_into(rot_wp, pos_wp, rot, pos, out, SAMPLE_RESIDUAL)
    _compose(rot_ship, pos_ship, rot_n, pos_n, rot, pos)
    _pose_error_into(rot_wp, pos_wp, rot, pos, out, SAMPLE_SHIP_AT_PLATFORM)
    for i in range(3):
        out[SAMPLE_POSE_IN_SHIP + i] = pos_p[i]
    rpy_into(rot_p, out, SAMPLE_POSE_IN_SHIP + 3)
    # the desired pose X_ws^-1 X_wp and its legs
    for i in range(3):
        acc = 0.0
        for k in range(3):
            acc += rot_ship[k, i] * (pos_wp[k] - pos_ship[k])
        pos[i] = acc
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += rot_ship[k, i] * rot_wp[k, j]
            rot[i, j] = acc
    lengths = np.empty(6)
    leg_lengths_into(base, top, rot, pos, lengths)
    for k in range(6):
        out[SAMPLE_LEGS_DESIRED + k] = lengths[k]
        out[SAMPLE_CURRENTS + k] = min(max(u[k], -rated), rated)
    for i in range(12):
        out[SAMPLE_PRESSURES + i] = hyd[i]
    return out


# entries of the row :func:`split_row` fills
SPLIT_SENSING, SPLIT_TRACKING, SPLIT_SHIP_USED, SPLIT_SIZE = 0, 6, 12, 18


@njit(cache=True)
def split_row(rot_ship, pos_ship, rot_given, pos_given, rot_p, pos_p, rot_wp, pos_wp, rot_m,
              pos_m):  # fmt: skip
    """The residual split of one output sample in one pass (see ``SPLIT_*`` for the layout).

    With ``X_ws`` the true ship, ``X_sp_given`` the platform pose in the ship the controller's
    reference asked for, ``X_sp`` the platform's, ``X_wp`` where it is to stay and ``X_m`` the
    (measured) ship pose that reference was built from: the *sensing* part ``X_ws X_sp_given``
    against ``X_wp``, the *tracking* part ``X_ws X_sp`` against ``X_ws X_sp_given`` (both as
    position differences in world axes and roll, pitch, yaw of ``R_ref^T R``), and ``X_m`` as
    x, y, z, roll, pitch, yaw.
    """
    # one layout for the callees (Pinocchio's rotations are F-ordered)
    rot_ship, rot_given = np.ascontiguousarray(rot_ship), np.ascontiguousarray(rot_given)
    rot_p, rot_wp = np.ascontiguousarray(rot_p), np.ascontiguousarray(rot_wp)
    rot_m = np.ascontiguousarray(rot_m)
    out = np.empty(SPLIT_SIZE)
    rot_g = np.empty((3, 3))
    pos_g = np.empty(3)
    _compose(rot_ship, pos_ship, rot_given, pos_given, rot_g, pos_g)
    _pose_error_into(rot_wp, pos_wp, rot_g, pos_g, out, SPLIT_SENSING)
    rot = np.empty((3, 3))
    pos = np.empty(3)
    _compose(rot_ship, pos_ship, rot_p, pos_p, rot, pos)
    _pose_error_into(rot_g, pos_g, rot, pos, out, SPLIT_TRACKING)
    for i in range(3):
        out[SPLIT_SHIP_USED + i] = pos_m[i]
    rpy_into(rot_m, out, SPLIT_SHIP_USED + 3)
    return out


@njit(cache=True)
def finite_vector(values):
    """True when every entry of a 1-D array is finite."""
    for i in range(values.shape[0]):
        if not math.isfinite(values[i]):
            return False
    return True


# ---------------------------------------------------------------------- the compiled loop
# One output sample as one row of floats, the series of
# :data:`~stewart_pin.simulation.results.SERIES` in their order (a width of 0 is one column);
# ``tests/simulation/test_compiled_loop.py`` checks the layout against SERIES.
(ROW_TIME, ROW_SHIP_POSE, ROW_RESIDUAL, ROW_SHIP_AT_PLATFORM, ROW_POSE_IN_SHIP, ROW_LEG_LENGTHS,
 ROW_LEGS_DESIRED, ROW_LEG_RATES, ROW_CURRENTS, ROW_PRESSURES, ROW_FORCES, ROW_LOOP_RESIDUAL,
 ROW_MODE, ROW_SENSING, ROW_TRACKING, ROW_LEGS_REFERENCE, ROW_SHIP_MEASURED, ROW_CONFIDENCE,
 ROW_SIZE) = (
    0, 1, 7, 13, 19, 25, 31, 37, 43, 49, 61, 67, 68, 69, 75, 81, 87, 93, 99)  # fmt: skip
# beyond the series: the platform pose at the sample (for the loop residual's Pinocchio pass)
ROW_POSE_ROTATION, ROW_POSE_TRANSLATION, ROW_WIDTH = 99, 108, 111


class LoopStatus(IntEnum):
    """Where a compiled interval (:func:`interval_steps` and the laws' drivers) stopped."""

    DONE = 0
    """Every step asked for was taken."""
    MECHANISM_DUE = 1
    """The next step needs the plant's Pinocchio pass (the mechanism terms are due)."""
    GENERAL_SAMPLE = 2
    """The next step's controller sample is not quiet (the supervisor would act, a reading is
    stale, missing or non-finite, the law reports a status): the general composition takes it."""
    STATE_CHECK = 3
    """The step just taken left a state that :func:`state_check` refuses."""
    SINGULAR = 4
    """The next step's task-space mass matrix is singular (nothing of it done)."""
    MECHANISM_MAPPED = 5
    """As :attr:`MECHANISM_DUE`, the pass's tree map written already into the dynamics' tree
    buffers (:func:`mapped_mechanism_due`): the pass is Pinocchio's RNEA and CRBA only."""


class PlantConstants(NamedTuple):
    """What the plant's compiled steps read and never write (one bundle per run)."""

    # (read-only in a kernel: the parameters' frozen arrays that the Python path passes to
    # the same kernels, plant_step, sample_row, measurement_arrays, and the tree map to legs_into)
    base: ReadOnlyFloatArray2  # (6, 3) base hinges in the ship [m]
    top: ReadOnlyFloatArray2  # (6, 3) platform hinges in the platform [m]
    blocks: IntArray2  # (n, 2) the relative joints' blocks of the tree
    length_min: float  # [m]
    step: float  # h [s]
    interval: float  # the mechanism interval [s]
    mechanism_steps: int
    substeps: int  # integration steps per controller sample
    output_every: int  # integration steps per output sample
    neutral_translation: FloatArray1  # [m]
    rotation_neutral: FloatArray2
    twist_bound: float
    offset_bound: float
    rotation_wp: FloatArray2  # where the platform is to stay (world)
    position_wp: FloatArray1  # [m]
    rated: float  # the valves' rated current [mA]
    supervised: bool  # a supervisor watches the samples (False: its checks are skipped)


class PlantBuffers(NamedTuple):
    """The plant's state and work arrays the compiled steps update in place."""

    rotation: FloatArray2  # the platform in the ship (C-ordered)
    translation: FloatArray1  # [m]
    xi: FloatArray1  # twist (ship axes) [m/s, rad/s]
    hyd: FloatArray1  # P1, P2 [Pa], spool, spool rate
    new_rotation: FloatArray2  # the step's results, copied into the state after it
    new_translation: FloatArray1
    new_xi: FloatArray1
    new_hyd: FloatArray1
    lengths: FloatArray1  # the step's leg lengths, rates and forces (at its start)
    rates: FloatArray1
    force: FloatArray1
    mechanism: FloatArray1  # the MECH_* buffer of plant_step
    counters: IntArray1  # int64: [steps since the mechanism's evaluation]
    u_valve: FloatArray1  # what the valves get [mA]
    u_sent: FloatArray1  # the controller's last command (the series' currents) [mA]
    hyd_constants: FloatArray1  # the hydraulic plant's compiled constants
    g_map: FloatArray2  # the tree's map of the last Pinocchio pass
    mass: FloatArray2  # its crba and rnea (read when the step evaluates)
    bias: FloatArray1


class ShipBlock(NamedTuple):
    """A block's true ship motion, per step."""

    rotation: FloatArray3  # (n, 3, 3) ship to world
    position: FloatArray2  # (n, 3) [m]
    rpy: FloatArray2  # (n, 3) [rad]
    q: FloatArray2  # (n, 7) the ship joint's free-flyer configuration (position, quaternion)
    twist: FloatArray2  # (n, 6) its body twist [m/s, rad/s]
    acceleration: FloatArray2  # (n, 6) its body acceleration [m/s^2, rad/s^2]


class GivenBuffers(NamedTuple):
    """:class:`~stewart_pin.simulation.simulator.GivenReference` as arrays written in place."""

    rotation_platform_to_ship: FloatArray2
    translation_platform_in_ship: FloatArray1
    leg_lengths: FloatArray1
    rotation_ship_to_world: FloatArray2
    translation_ship_in_world: FloatArray1


@njit(cache=True, inline="always")
def take_given(given, rotation, translation, legs, rotation_ship, translation_ship):
    """Copy a sample's reference and the ship state it was built from into ``given``."""
    for i in range(3):
        given.translation_platform_in_ship[i] = translation[i]
        given.translation_ship_in_world[i] = translation_ship[i]
        for k in range(3):
            given.rotation_platform_to_ship[i, k] = rotation[i, k]
            given.rotation_ship_to_world[i, k] = rotation_ship[i, k]
    for i in range(6):
        given.leg_lengths[i] = legs[i]


@njit(cache=True, inline="always")
def output_row(pc, plant, ship, given, j, time_now, rows, k):
    """Row ``k`` of ``rows``: the output sample of step ``j`` (the state at its start, still in
    ``plant``'s state arrays; the step's leg lengths, rates and forces), as
    :meth:`Simulator._sample` builds it (:func:`sample_row`, :func:`split_row`); the loop
    residual is left NaN (a Pinocchio pass, done by the caller), the mode 0 (normal) and the
    estimator's confidence 1 (the caller writes an estimator's)."""
    row = rows[k]
    row[ROW_TIME] = time_now
    for i in range(3):
        row[ROW_SHIP_POSE + i] = ship.position[j, i]
        row[ROW_SHIP_POSE + 3 + i] = ship.rpy[j, i]
    figures = sample_row(
        pc.base, pc.top, ship.rotation[j], ship.position[j], plant.rotation, plant.translation,
        pc.rotation_wp, pc.position_wp, pc.rotation_neutral, pc.neutral_translation, plant.hyd,
        plant.u_sent, pc.rated,
    )  # fmt: skip
    for i in range(6):
        row[ROW_RESIDUAL + i] = figures[SAMPLE_RESIDUAL + i]
        row[ROW_SHIP_AT_PLATFORM + i] = figures[SAMPLE_SHIP_AT_PLATFORM + i]
        row[ROW_POSE_IN_SHIP + i] = figures[SAMPLE_POSE_IN_SHIP + i]
        row[ROW_LEG_LENGTHS + i] = plant.lengths[i]
        row[ROW_LEGS_DESIRED + i] = figures[SAMPLE_LEGS_DESIRED + i]
        row[ROW_LEG_RATES + i] = plant.rates[i]
        row[ROW_CURRENTS + i] = figures[SAMPLE_CURRENTS + i]
        row[ROW_FORCES + i] = plant.force[i]
        row[ROW_LEGS_REFERENCE + i] = given.leg_lengths[i]
    for i in range(12):
        row[ROW_PRESSURES + i] = figures[SAMPLE_PRESSURES + i]
    row[ROW_LOOP_RESIDUAL] = math.nan
    row[ROW_MODE] = 0.0
    for i in range(6):  # (the estimator's gate: filled by the caller when there is one)
        row[ROW_CONFIDENCE + i] = 1.0
    for i in range(3):
        row[ROW_POSE_TRANSLATION + i] = plant.translation[i]
        for m in range(3):
            row[ROW_POSE_ROTATION + 3 * i + m] = plant.rotation[i, m]
    split = split_row(
        ship.rotation[j], ship.position[j], given.rotation_platform_to_ship,
        given.translation_platform_in_ship, plant.rotation, plant.translation, pc.rotation_wp,
        pc.position_wp, given.rotation_ship_to_world, given.translation_ship_in_world,
    )  # fmt: skip
    for i in range(6):
        row[ROW_SENSING + i] = split[SPLIT_SENSING + i]
        row[ROW_TRACKING + i] = split[SPLIT_TRACKING + i]
        row[ROW_SHIP_MEASURED + i] = split[SPLIT_SHIP_USED + i]


@njit(cache=True, inline="always")
def mechanism_due(pc, plant):
    """Whether the next step needs the plant's Pinocchio pass (as :meth:`Simulator._rk4`)."""
    return plant.counters[0] >= pc.mechanism_steps or plant.mechanism[MECH_VALID] < 0.5


@njit(cache=True, inline="always")
def mapped_mechanism_due(tree, plant, ship, j):
    """The :class:`LoopStatus` of a compiled interval that stops at step ``j`` for the
    plant's Pinocchio pass: the pass's tree map at the plant's state and the true ship's at
    ``j`` written into ``tree`` (the dynamics' packed
    :class:`~stewart_pin._model_kernels.TreeMapBundle`: what
    :meth:`~stewart_pin.model.StewartModel.fill_tree` writes, the same compiled arithmetic)
    and MECHANISM_MAPPED, or MECHANISM_DUE when the map refuses the state (the pass then maps
    it again in Python, which raises the map's own error)."""
    b = unpack(TreeMapBundle, tree)
    status = tree_map_into(
        b.base, b.top, b.rotations_leg_base_to_ship, b.neutral_lengths, plant.rotation,
        plant.translation, plant.xi, ship.q[j], b.leg_q, b.leg_v, b.pq, b.pv, b.q, b.g_map,
        b.g_dot, b.vectors, b.lengths, b.units, b.arms, b.jac, b.jac_dot, b.v_rel, b.drift,
        ship.twist[j], ship.acceleration[j], b.ship_v0, b.v_full, b.a_full, b.a_ship_only,
    )  # fmt: skip
    return 5 if status == 0 else 1  # LoopStatus.MECHANISM_MAPPED, MECHANISM_DUE


@njit(cache=True, inline="always")
def interval_plant_step(pc, plant, ship, given, j, time_now, evaluate, output, rows, k, supply):
    """The plant's part of one step of a compiled interval: :func:`plant_step` (the mechanism
    terms evaluated from ``plant.mass``, ``plant.bias`` with ``evaluate``; the valves seeing
    the supply pressure ``supply`` [Pa], as :meth:`Simulator._supply_at` sets it per step),
    the output row ``k`` of ``rows`` when ``output`` (:func:`output_row`), the new state
    copied into ``plant``'s state arrays. Returns the :class:`StepStatus` of the new state."""
    plant.hyd_constants[HYD_SUPPLY] = supply
    code = plant_step(
        pc.base, pc.top, plant.rotation, plant.translation, plant.xi, plant.hyd, plant.u_valve,
        plant.g_map, plant.mass, plant.bias, pc.blocks, pc.step, pc.length_min,
        plant.hyd_constants, evaluate, plant.counters[0] * pc.step, pc.interval,
        plant.mechanism, pc.neutral_translation, pc.twist_bound, pc.offset_bound,
        plant.new_rotation, plant.new_translation, plant.new_xi, plant.new_hyd, plant.lengths,
        plant.rates, plant.force,
    )  # fmt: skip
    if code == 4:
        return code
    if evaluate:
        plant.counters[0] = 0
    plant.counters[0] += 1
    if output:
        output_row(pc, plant, ship, given, j, time_now, rows, k)
    for i in range(3):
        plant.translation[i] = plant.new_translation[i]
        for m in range(3):
            plant.rotation[i, m] = plant.new_rotation[i, m]
    for i in range(6):
        plant.xi[i] = plant.new_xi[i]
    for i in range(plant.hyd.shape[0]):
        plant.hyd[i] = plant.new_hyd[i]
    return code


class MeasuredShip(NamedTuple):
    """The ship states the controller's samples of a block get (the true ones with a perfect
    sensor, else the estimator's), per step of the block (rows of other steps unused)."""

    rotation: FloatArray3  # (n, 3, 3) ship to world
    position: FloatArray2  # (n, 3) [m]
    twist: FloatArray2  # (n, 6) ship axes
    acceleration: FloatArray2  # (n, 6)
    stamp: FloatArray1  # (n,) the reading's time stamp [s]
    valid: BoolArray1  # (n,) bool: a finite reading computed ahead
    supervision: IntArray1  # (n,) int64: the supervisor's part (SUPERVISION_* of
    # _supervisor_kernels: its quiet checks, or a planned sample's plant-dependent ones)


class ReferenceArrays(NamedTuple):
    """The references of a block's measured ship states
    (:class:`~stewart_pin.reference.ReferenceBlock`'s arrays)."""

    rotations: FloatArray3  # (n, 3, 3) the desired platform in the ship
    translations: FloatArray2  # (n, 3) [m]
    twists: FloatArray2  # (n, 6)
    accelerations: FloatArray2  # (n, 6)
    leg_lengths: FloatArray2  # (n, 6) [m]
    leg_rates: FloatArray2  # [m/s]
    leg_accelerations: FloatArray2  # [m/s^2]


class LoopBundle(NamedTuple):
    """Everything of the loop a law's interval kernel reads and writes, as views (see
    :class:`controllers.base.CompiledLaw`): what :func:`loop_views` makes of a block's and a
    call's packed sets inside the kernel."""

    plant_constants: PlantConstants
    plant: PlantBuffers
    ship: ShipBlock
    given: GivenBuffers
    supervisor: SupervisorQuiet
    measured: MeasuredShip
    references: ReferenceArrays
    rows: np.ndarray  # (outputs of the block, ROW_WIDTH) the output samples
    times: np.ndarray  # (n,) the block's step times [s]
    faults: FaultTables  # the run's faults as tables, the supply pressure per step


class BlockSteps(NamedTuple):
    """A block's step times and the compiled loop's output rows (written by the kernels)."""

    times: FloatArray1  # (n,) the block's step times [s]
    rows: FloatArray2  # (outputs of the block, ROW_WIDTH) the output samples


LOOP_CALL_BUNDLES = (PlantConstants, PlantBuffers, GivenBuffers, SupervisorQuiet, FaultTables)
"""The loop's bundles of a compiled call's packed set, in their order: a law's interval
kernel gets ``pack((*these, law constants, law state))`` (:func:`stewart_pin.packed.pack` of
a tuple: one :class:`~stewart_pin.packed.Packed`, four arrays to unbox a call instead of forty),
the law's bundles from row :data:`LAW_CALL_ROW` of its layout."""

LOOP_BLOCK_BUNDLES = (ShipBlock, MeasuredShip, ReferenceArrays, BlockSteps)
"""The loop's bundles of a block's packed set (the inputs read only, computed ahead, and the
output rows), in their order: ``pack((*these, law block))``, the law's block inputs from row
:data:`LAW_BLOCK_ROW`."""


def _first_rows(classes: tuple) -> tuple[int, ...]:
    """The first layout row of each of ``classes`` packed as a set, and the row after them."""
    rows = [0]
    for cls in classes:
        rows.append(rows[-1] + layout_rows(cls))
    return tuple(rows)


(_PLANT_CONSTANTS_ROW, _PLANT_ROW, _GIVEN_ROW, _SUPERVISOR_ROW, _FAULTS_ROW,
 LAW_CALL_ROW) = _first_rows(LOOP_CALL_BUNDLES)  # fmt: skip
_SHIP_ROW, _MEASURED_ROW, _REFERENCES_ROW, _STEPS_ROW, LAW_BLOCK_ROW = _first_rows(
    LOOP_BLOCK_BUNDLES
)


def pack_loop_set(loop: tuple, law: tuple) -> tuple[Packed, tuple]:
    """``(packed, views)``: a compiled call's or a block's set
    (:func:`stewart_pin.packed.pack` of ``(*loop, *law)``): ``loop`` the loop's bundles, of
    the classes of :data:`LOOP_CALL_BUNDLES` or :data:`LOOP_BLOCK_BUNDLES` in their order
    (where :func:`loop_views` reads them), ``law`` the law's. Raises TypeError for another
    set of classes."""
    classes = tuple(type(bundle) for bundle in loop)
    if classes not in (LOOP_CALL_BUNDLES, LOOP_BLOCK_BUNDLES):
        raise TypeError(
            f"the loop's bundles of a packed set are {[c.__name__ for c in LOOP_CALL_BUNDLES]}"
            f" or {[c.__name__ for c in LOOP_BLOCK_BUNDLES]}, not {[c.__name__ for c in classes]}"
        )
    return pack((*loop, *law))


@njit(cache=True, inline="always")
def loop_views(block, call):
    """The :class:`LoopBundle` of views into a block's and a call's packed sets
    (:data:`LOOP_BLOCK_BUNDLES`, :data:`LOOP_CALL_BUNDLES`; no copy)."""
    steps = unpack(BlockSteps, block, _STEPS_ROW)
    return LoopBundle(
        unpack(PlantConstants, call, _PLANT_CONSTANTS_ROW), unpack(PlantBuffers, call, _PLANT_ROW),
        unpack(ShipBlock, block, _SHIP_ROW), unpack(GivenBuffers, call, _GIVEN_ROW),
        unpack(SupervisorQuiet, call, _SUPERVISOR_ROW), unpack(MeasuredShip, block, _MEASURED_ROW),
        unpack(ReferenceArrays, block, _REFERENCES_ROW), steps.rows, steps.times,
        unpack(FaultTables, call, _FAULTS_ROW),
    )  # fmt: skip
