"""Compiled twin of :meth:`stewart_pin.estimation.kalman.WaveKalmanEstimator.reading` over a
block of controller samples (numba): the same steps (the frozen and non-finite checks, the
sea-adaptive level, the heave sea's learner, the prediction and the channel-by-channel update
of each group and of each heave bank model, the bank's peak and weights, the confidence
gate's statistics, the move over the latency, the bank's mixture, the gate, the output stage
and its first period's check, the ship state of its coordinates), in plain loops.

The kernels know nothing of the wave model: the transitions ``Phi(dt)``, the unit process
noises (per group, and per bank model in a :class:`BankTable`) and the three low-passes'
discretisations (the level's matching one, the heave learner's, the bank's high-pass) come
in tables keyed by ``dt`` in whole nanoseconds (the keys of the NumPy caches,
filled from them: the same matrices), the measurement rows and variances in a
:class:`GroupModel` per group. Each sample first looks up
the entries it will need (from the clock alone); a key the tables lack stops the kernel
*before* that sample, nothing of it done: :func:`estimate_block` returns
``(MISSING, j, table, key)``, Python adds the entry and calls again from ``j``. A controller
too slow for the output stage stops it the same way before the sample that would step the
stage first (``(REFUSED, j, -1, 0)``: Python raises the per-sample path's error). The
arithmetic is the NumPy code's in another summation order (BLAS products against plain
loops), so the numbers agree to rounding, not bit for bit (the tests state the bound). No
slice assignment in these kernels: each instantiates numba's shape-error formatting, seconds
of compilation.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np
from numba import njit

from ..ship._motion_kernels import (
    SHIP_ACCELERATION,
    SHIP_POSITION,
    SHIP_TWIST,
    ship_state_into,
)

__all__ = [
    "BankModel",
    "BankState",
    "BankTable",
    "BlockScratch",
    "BlockStatus",
    "FilterConstants",
    "FilterState",
    "GateConstants",
    "GroupModel",
    "GroupState",
    "HeaveConstants",
    "MatchTable",
    "ModelTable",
    "ReadingArrays",
    "Table",
    "estimate_block",
]


class BlockStatus(IntEnum):
    """What :func:`estimate_block` returns first."""

    DONE = 0  # every sample estimated
    MISSING = 1  # a table lacks a key: add it and call again from the sample returned
    REFUSED = 2  # the controller's period is too long for the output stage (at that sample)


class Table(IntEnum):
    """Which table a missing key belongs to."""

    TRANSLATION_MODEL = 0  # Phi and the unit process noises of the translations
    TRANSLATION_MOVE = 1  # Phi alone (a prediction of the state) of the translations
    ROTATION_MODEL = 2
    ROTATION_MOVE = 3
    MATCH = 4  # the matching low-pass of the sea-adaptive level
    SEA = 5  # the heave learner's low-pass
    BANK_MODEL = 6  # Phi and the unit process noises of each heave bank model
    BANK_MOVE = 7  # Phi alone of each heave bank model
    BANK_HIGHPASS = 8  # the heave bank's high-pass of the unit's heave and rate


# (the kernels return plain integers: numba types an IntEnum member apart from an int)
_NONE = np.int64(-1)
_MODEL = (np.int64(Table.TRANSLATION_MODEL), np.int64(Table.ROTATION_MODEL))
_MOVE = (np.int64(Table.TRANSLATION_MOVE), np.int64(Table.ROTATION_MOVE))
_MATCH, _SEA = np.int64(Table.MATCH), np.int64(Table.SEA)
_BANK_MODEL, _BANK_MOVE = np.int64(Table.BANK_MODEL), np.int64(Table.BANK_MOVE)
_BANK_HIGHPASS = np.int64(Table.BANK_HIGHPASS)
_REFUSE = np.int64(-2)  # (from a sample: the output stage's first period too long)
_DONE, _MISSING = np.int64(BlockStatus.DONE), np.int64(BlockStatus.MISSING)
_REFUSED = np.int64(BlockStatus.REFUSED)


class ModelTable(NamedTuple):
    """``Phi(dt)`` (and for a model table the unit process noises) per ``dt`` in ns;
    ``count[0]`` entries used (the arrays have room for more)."""

    keys: np.ndarray  # (capacity,) int64 [ns]
    count: np.ndarray  # (1,) int64
    phis: np.ndarray  # (capacity, n, n)
    units: np.ndarray  # (capacity, sources, n, n) (a move table: (capacity, 1, 1, 1), unused)


class MatchTable(NamedTuple):
    """A second-order low-pass (the level's matching one, or the heave learner's) moved over
    ``dt`` with a held input, per ``dt`` in ns."""

    keys: np.ndarray  # (capacity,) int64 [ns]
    count: np.ndarray  # (1,) int64
    phis: np.ndarray  # (capacity, 2, 2)
    gammas: np.ndarray  # (capacity, 2)


class BankTable(NamedTuple):
    """``Phi(dt)`` of each heave bank model (and for a model table their unit process
    noises) per ``dt`` in ns."""

    keys: np.ndarray  # (capacity,) int64 [ns]
    count: np.ndarray  # (1,) int64
    phis: np.ndarray  # (capacity, models, n, n)
    units: np.ndarray  # (capacity, models, sources, n, n) (a move table: (capacity, 1, 1, 1, 1))


class BankModel(NamedTuple):
    """The heave bank's fixed model (the NumPy ``_HeaveBank``; ``count`` 0: no bank). Its
    models measure what the translations' z measures (their rows, the same layout)."""

    count: int  # models
    design: np.ndarray  # (models, sources) the design intensities
    jerk_rows: np.ndarray  # (models, n): each model's jerk row (A[k + 2])
    centres: np.ndarray  # (models,) [Hz]
    width: float  # the weights' width in log frequency
    floor: float  # the least weight
    middle: float  # [Hz] the peak before it is measured
    low_cut: float  # [rad/s] the unit-peak high-pass's corner
    memory: float  # [s] the unit-peak sums' forgetting
    noise_heave: float  # [m^2] the heave channel's white noise variance
    noise_rate: float  # [(m/s)^2] the heave rate channel's
    model: BankTable
    move: BankTable
    highpass: MatchTable


class BankState(NamedTuple):
    """The heave bank's state: ``x`` (models, n), ``p`` (models, n, n), ``intensity``
    (models, sources), ``unit`` (7,): the high-pass's states and the sums, ``weights``
    (models,)."""

    x: np.ndarray
    p: np.ndarray
    intensity: np.ndarray
    unit: np.ndarray
    weights: np.ndarray


class GroupModel(NamedTuple):
    """One group's fixed model (three coordinates of one state model) and its tables."""

    k: int  # the index of q in the state
    jerk_row: np.ndarray  # (n,): the model's row of q''' (A[k + 2])
    rows: np.ndarray  # (channels, n) measurement rows
    rows_of_z: np.ndarray  # (channels,) int64: which of q, q', q'' each channel measures
    variances: np.ndarray  # (channels,)
    design: np.ndarray  # (3, sources) the design intensities
    offset: int  # the group's first coordinate (0: x, y, z; 3: roll, pitch, yaw)
    model: ModelTable
    move: ModelTable


class GroupState(NamedTuple):
    """One group's state: ``x`` (3, n), ``p`` (3, n, n), ``intensity`` (3, sources)."""

    x: np.ndarray
    p: np.ndarray
    intensity: np.ndarray


class FilterState(NamedTuple):
    """Everything :meth:`~stewart_pin.estimation.kalman.WaveKalmanEstimator.get_state`
    holds, as arrays the kernel writes in place."""

    translation: GroupState
    rotation: GroupState
    clock: np.ndarray  # (4,): tau, stamp, hold_from, last_time [s] (NaN: not yet)
    values: np.ndarray  # (18,): the last sample's coordinates
    rejected: np.ndarray  # (1,) int64
    level: np.ndarray  # (5, 3): the sea-adaptive level
    output: np.ndarray  # (3, 6): the output stage's (q, q', q'')
    output_target: np.ndarray  # (4, 6)
    output_jerk: np.ndarray  # (6,)
    output_time: np.ndarray  # (1,) [s]
    sea: np.ndarray  # (14,): the heave learner's low-pass, sums, (frequency, level)
    gate: np.ndarray  # (4, 6): the confidence gate's weight, sums and gain
    output_checked: np.ndarray  # (1,) bool: the output stage's first period checked (not
    # in get_state: the stage's flag, which a restored state sets)
    bank: BankState


class HeaveConstants(NamedTuple):
    """The heave sea learner's constants (the NumPy ``_sea_setup``)."""

    noise_y: float  # the accelerometer's white noise through the low-pass, in y [(m/s^2)^2]
    noise_rate: float  # and in its rate y' [(m/s^3)^2]
    design_y: float  # the design sea's variance of y
    design_rate: float  # and of y'
    design_level: float  # the design heave RMS [m]
    band_low: float  # the least peak frequency learned, squared [(rad/s)^2]
    band_high: float  # the largest
    margin: float  # heave_margin
    attack: float  # the fast memory [s]
    lowpass: MatchTable


class GateConstants(NamedTuple):
    """The confidence gate's constants."""

    time: float  # gate_time [s] (0: off)
    lag: float  # the gain's lag, a fraction of gate_time
    margin: float  # the gate acts once the motion is under 1 / margin of the variance
    judge: float  # the weight [s] of samples in before the gain is judged
    floor: float  # the variance floor [SI^2]
    design_rms: np.ndarray  # (3,) the design translations' RMS [m]


class FilterConstants(NamedTuple):
    """The estimator's scalars and the adaptation's constants."""

    latency: float  # [s]
    predict: bool
    output_bandwidth: float  # [Hz] (0: the filter's estimate itself)
    output_w: float  # 2 pi output_bandwidth [rad/s]
    output_gains: np.ndarray  # (3,): the gains of (s + w_o)^3
    adapt_time: float  # [s] (0: no adaptation)
    adapt_floor: float
    adapt_prior: float  # [s]
    sample_rate: float  # [Hz]
    r_acc: np.ndarray  # (3,) the acceleration noise through the matching low-pass
    acc_design: np.ndarray  # (3,) the design's acceleration variance through it
    match: MatchTable
    heave: HeaveConstants
    gate: GateConstants
    bank: BankModel


class ReadingArrays(NamedTuple):
    """The block's readings (the controller samples' sensor outputs) and what the kernel
    writes for them: the estimated ship state, and whether the sample was rejected."""

    times: np.ndarray  # (m,) controller times [s]
    rotations: np.ndarray  # (m, 3, 3) the sensor's, C-ordered
    positions: np.ndarray  # (m, 3) [m]
    twists: np.ndarray  # (m, 6) body twist
    accelerations: np.ndarray  # (m, 6)
    stamps: np.ndarray  # (m,) [s]
    nan: np.ndarray  # (m,) bool: the sensor flagged the sample non-finite
    out_rotations: np.ndarray  # (m, 3, 3)
    out_positions: np.ndarray  # (m, 3)
    out_twists: np.ndarray  # (m, 6)
    out_accelerations: np.ndarray  # (m, 6)
    out_nan: np.ndarray  # (m,) bool: rejected (the raw sample goes on, flagged)
    out_confidence: np.ndarray  # (m, 6) the confidence gate's gains after the sample


class BlockScratch(NamedTuple):
    """The block's working arrays, written and read within one sample (none carries a value
    from one sample to the next): the estimator's own, allocated once, so that no sample
    allocates. ``n``: the larger of the two groups' state sizes; ``n_t``, ``n_r``: the
    translations' and the rotations'."""

    coordinates: np.ndarray  # (3, 6): the sample's q, q', q''
    target: np.ndarray  # (3, 6): the moved (q, q', q'') before the gate and the output stage
    jerk: np.ndarray  # (6,): the models' jerk [SI/s^3]
    moved_translation: np.ndarray  # (3, n_t): the translations' state moved over the lag
    moved_rotation: np.ndarray  # (3, n_r)
    moved_bank: np.ndarray  # (n_t,): one heave bank model's state moved over the lag
    centre: np.ndarray  # (3,) zeros: the estimate is of the ship frame's origin [m]
    ship: np.ndarray  # (SHIP_SIZE,): the estimated ship state's row
    vector: np.ndarray  # (n,): Phi x in a prediction
    matrix: np.ndarray  # (n, n): Phi P in a prediction
    ph: np.ndarray  # (n,): P h in an update
    variances: np.ndarray  # (4,): the heave learner's slow and fast variances
    qs: np.ndarray  # (6,): the gate's q of each coordinate
    errors: np.ndarray  # (6,): and the filter's P_qq


@njit(cache=True)
def ship_coordinates_kernel(rotation, position, twist, acceleration, out):
    """Into ``out`` (3, 6): the coordinates ``q, q', q''`` of a ship state, the formulas of
    :func:`~stewart_pin.estimation.kalman.ship_coordinates` (Pinocchio's ``matrixToRpy``, the
    rate matrix ``E`` inverted in closed form: ``det E = cos(pitch)``)."""
    for i in range(3):
        out[0, i] = position[i]
    m = math.sqrt(rotation[2, 1] * rotation[2, 1] + rotation[2, 2] * rotation[2, 2])
    p = math.atan2(-rotation[2, 0], m)
    if abs(abs(p) - 0.5 * math.pi) < 1e-3:  # (Pinocchio's gimbal branch)
        r = 0.0
        y = math.atan2(-rotation[0, 1], rotation[1, 1])
    else:
        y = math.atan2(rotation[1, 0], rotation[0, 0])
        r = math.atan2(rotation[2, 1], rotation[2, 2])
    out[0, 3], out[0, 4], out[0, 5] = r, p, y
    vx, vy, vz = twist[0], twist[1], twist[2]
    wx, wy, wz = twist[3], twist[4], twist[5]
    cx = acceleration[0] + (wy * vz - wz * vy)
    cy = acceleration[1] + (wz * vx - wx * vz)
    cz = acceleration[2] + (wx * vy - wy * vx)
    for i in range(3):
        out[1, i] = rotation[i, 0] * vx + rotation[i, 1] * vy + rotation[i, 2] * vz
        out[2, i] = rotation[i, 0] * cx + rotation[i, 1] * cy + rotation[i, 2] * cz
    sr, cr, sp, cp = math.sin(r), math.cos(r), math.sin(p), math.cos(p)
    # w = E rpy', E = [[1, 0, -sp], [0, cr, sr cp], [0, -sr, cr cp]]
    dp = cr * wy - sr * wz
    dy = (sr * wy + cr * wz) / cp
    dr = wx + sp * dy
    out[1, 3], out[1, 4], out[1, 5] = dr, dp, dy
    bx = acceleration[3] - (-cp * dp * dy)
    by = acceleration[4] - (-sr * dr * dp + cr * cp * dr * dy - sr * sp * dp * dy)
    bz = acceleration[5] - (-cr * dr * dp - sr * cp * dr * dy - cr * sp * dp * dy)
    ddp = cr * by - sr * bz
    ddy = (sr * by + cr * bz) / cp
    out[2, 3], out[2, 4], out[2, 5] = bx + sp * ddy, ddp, ddy


@njit(cache=True)
def _find(keys, count, key):
    for i in range(count[0]):
        if keys[i] == key:
            return i
    return -1


@njit(cache=True)
def _ns(dt):
    """``int(round(dt * 1e9))`` (round half to even, as Python's)."""
    return np.int64(np.rint(dt * 1e9))


@njit(cache=True, inline="always")
def _predict_row(phi, units, x, p, intensity, k, xn, tmp):
    """Filter ``k`` of a stack (a group's coordinate, a bank's model): ``x[k] <- Phi x[k]``,
    ``P[k] <- Phi P[k] Phi^T + Q`` with ``Q = sum_s intensity[k, s] units_s`` (``xn``, ``tmp``:
    scratch)."""
    n = x.shape[1]
    for i in range(n):
        total = 0.0
        for j in range(n):
            total += x[k, j] * phi[i, j]
        xn[i] = total
    for i in range(n):
        x[k, i] = xn[i]
    for i in range(n):
        for c in range(n):
            total = 0.0
            for j in range(n):
                total += phi[i, j] * p[k, j, c]
            tmp[i, c] = total
    for i in range(n):
        for c in range(n):
            total = 0.0
            for j in range(n):
                total += tmp[i, j] * phi[c, j]
            q = 0.0
            for s in range(intensity.shape[1]):
                q += intensity[k, s] * units[s, i, c]
            p[k, i, c] = total + q


@njit(cache=True, inline="always")
def _update_row(h, variance, measured, x, p, k, ph):
    """One scalar channel's update of filter ``k`` of a stack: its row ``h``, its noise
    ``variance``, its ``measured`` value (``ph``: scratch)."""
    n = x.shape[1]
    for i in range(n):
        total = 0.0
        for j in range(n):
            total += p[k, i, j] * h[j]
        ph[i] = total
    total, predicted = 0.0, 0.0
    for i in range(n):
        total += ph[i] * h[i]
        predicted += x[k, i] * h[i]
    denominator = total + variance
    innovation = measured - predicted
    for i in range(n):
        gain = ph[i] / denominator
        x[k, i] += gain * innovation
        for j in range(n):
            p[k, i, j] -= gain * ph[j]


@njit(cache=True, inline="always")
def _symmetrise_row(p, k):
    """``P[k]`` <- its symmetric part (after the updates' rounding)."""
    n = p.shape[1]
    for i in range(n):
        for j in range(i + 1, n):
            mean = 0.5 * (p[k, i, j] + p[k, j, i])
            p[k, i, j] = mean
            p[k, j, i] = mean
        p[k, i, i] = 0.5 * (p[k, i, i] + p[k, i, i])


@njit(cache=True)
def _predict(model, state, entry, xn, tmp):
    """``x <- Phi x``, ``P <- Phi P Phi^T + Q`` with ``Q = sum_k intensity_k units_k``, for each
    of the group's three coordinates (:func:`_predict_row`; ``xn`` (n,), ``tmp`` (n, n) at
    least: scratch)."""
    phi, units = model.model.phis[entry], model.model.units[entry]
    x, p, intensity = state.x, state.p, state.intensity
    for d in range(3):
        _predict_row(phi, units, x, p, intensity, d, xn, tmp)


@njit(cache=True)
def _update(model, state, coordinates, ph):
    """Scalar updates channel by channel (the NumPy ``_Group.update``; :func:`_update_row`;
    ``ph`` (n,) at least: scratch), then ``P`` symmetrised."""
    x, p = state.x, state.p
    for c in range(model.rows.shape[0]):
        h, row = model.rows[c], model.rows_of_z[c]
        for d in range(3):
            _update_row(h, model.variances[c], coordinates[row, model.offset + d], x, p, d, ph)
    for d in range(3):
        _symmetrise_row(p, d)


@njit(cache=True)
def _adapt(constants, translation, state, entry, weight, coordinates):
    """The sea-adaptive level (the NumPy ``_adapt``) from the sample's world accelerations."""
    level = state.level
    phi, gamma = constants.match.phis[entry], constants.match.gammas[entry]
    for c in range(3):
        y0 = phi[0, 0] * level[3, c] + phi[0, 1] * level[4, c] + gamma[0] * coordinates[2, c]
        y1 = phi[1, 0] * level[3, c] + phi[1, 1] * level[4, c] + gamma[1] * coordinates[2, c]
        level[3, c], level[4, c] = y0, y1
    forget = math.exp(-weight / constants.adapt_time)
    floor = constants.adapt_floor**2
    prior = constants.adapt_prior
    intensity = state.translation.intensity
    for c in range(3):
        y = level[3, c]
        level[0, c] = level[0, c] * forget + weight * 1.0
        level[1, c] = level[1, c] * forget + weight * y
        level[2, c] = level[2, c] * forget + weight * (y * y)
        w, total, square = level[0, c], level[1, c], level[2, c]
        variance = max(square / w - (total / w) ** 2 - constants.r_acc[c], 0.0)
        design = constants.acc_design[c]
        variance = (prior * design + w * variance) / (prior + w)
        scale = min(max(variance / design, floor), 1.0)
        if c < 2:  # (surge and sway only)
            intensity[c, 0] = translation.design[c, 0] * scale


@njit(cache=True)
def _learn_heave(constants, design_intensity, state, entry, dt, acceleration, variances):
    """The heave sea learned from the vertical world acceleration (the NumPy
    ``_learn_heave``): its low-pass, the slow and fast sums, the learned frequency and level,
    the heave model's intensity (``design_intensity`` at the design level). ``entry``: the
    low-pass table's entry of ``dt`` (``dt > 0``); ``variances`` (4,): scratch."""
    heave, sea = constants.heave, state.sea
    if dt <= 0.0:  # (the first sample: the low-pass starts on it)
        sea[0], sea[1] = acceleration, 0.0
        weight = 1.0 / max(constants.sample_rate, 1.0)
    else:
        weight = dt
        phi, gamma = heave.lowpass.phis[entry], heave.lowpass.gammas[entry]
        y0 = phi[0, 0] * sea[0] + phi[0, 1] * sea[1] + gamma[0] * acceleration
        y1 = phi[1, 0] * sea[0] + phi[1, 1] * sea[1] + gamma[1] * acceleration
        sea[0], sea[1] = y0, y1
    y, rate = sea[0], sea[1]
    # variances: slow y, slow y', fast y, fast y'
    for m in range(2):
        start = 2 + 5 * m
        forget = math.exp(-weight / (constants.adapt_time if m == 0 else heave.attack))
        sea[start] = sea[start] * forget + weight * 1.0
        sea[start + 1] = sea[start + 1] * forget + weight * y
        sea[start + 2] = sea[start + 2] * forget + weight * (y * y)
        sea[start + 3] = sea[start + 3] * forget + weight * rate
        sea[start + 4] = sea[start + 4] * forget + weight * (rate * rate)
        w = sea[start]
        mean, mean_rate = sea[start + 1] / w, sea[start + 3] / w
        variances[2 * m] = max(sea[start + 2] / w - mean * mean - heave.noise_y, 0.0)
        variances[2 * m + 1] = max(
            sea[start + 4] / w - mean_rate * mean_rate - heave.noise_rate, 0.0
        )
    var_y, var_rate, var_fast = variances[0], variances[1], variances[2]
    omega2 = (var_rate + heave.noise_y * heave.design_rate / heave.design_y) / (
        var_y + heave.noise_y
    )
    omega2 = min(max(omega2, heave.band_low), heave.band_high)
    level = math.sqrt(max(var_y, var_fast)) / omega2
    sea[12], sea[13] = math.sqrt(omega2) / (2.0 * math.pi), level
    design = heave.design_level
    start_level = design * math.exp(-sea[2] / heave.attack)
    lowest = constants.adapt_floor * design
    model = min(max(heave.margin * level, start_level, lowest), design)
    ratio = model / design
    state.translation.intensity[2, 0] = design_intensity * (ratio * ratio)


@njit(cache=True)
def _bank_step(bank, translation, state, entry, highpass, dt, scale, coordinates, xn, tmp, ph):
    """The heave bank's sample (the NumPy ``_HeaveBank.step``): each model predicted over
    ``dt`` (model-table ``entry``; ``dt <= 0``: the first sample, not moved) at ``scale``
    times its design intensity and updated on the translations' z channels, the unit-peak
    high-pass (``highpass`` its table's entry) and sums, the weights (``xn``, ``tmp``,
    ``ph``: scratch, as :func:`_predict`'s and :func:`_update`'s)."""
    b = state.bank
    x, p, intensity = b.x, b.p, b.intensity
    for m in range(bank.count):
        intensity[m, 0] = bank.design[m, 0] * scale
        if dt > 0.0:
            _predict_row(bank.model.phis[entry, m], bank.model.units[entry, m], x, p,
                         intensity, m, xn, tmp)  # fmt: skip
        for c in range(translation.rows.shape[0]):
            _update_row(translation.rows[c], translation.variances[c],
                        coordinates[translation.rows_of_z[c], 2], x, p, m, ph)  # fmt: skip
        _symmetrise_row(p, m)
    # the unit's heave and rate through the high-pass, their squares summed
    unit, w = b.unit, bank.low_cut
    if dt <= 0.0:
        for i in range(7):
            unit[i] = 0.0
        unit[0], unit[2] = coordinates[0, 2] / (w * w), coordinates[1, 2] / (w * w)
    else:
        phi, gamma = bank.highpass.phis[highpass], bank.highpass.gammas[highpass]
        out0, out1 = 0.0, 0.0
        for c in range(2):
            u = coordinates[c, 2]
            s0 = phi[0, 0] * unit[2 * c] + phi[0, 1] * unit[2 * c + 1] + gamma[0] * u
            s1 = phi[1, 0] * unit[2 * c] + phi[1, 1] * unit[2 * c + 1] + gamma[1] * u
            unit[2 * c], unit[2 * c + 1] = s0, s1
            out = u - w * w * s0 - math.sqrt(2.0) * w * s1
            if c == 0:
                out0 = out
            else:
                out1 = out
        forget = math.exp(-dt / bank.memory)
        unit[4] = forget * unit[4] + dt * 1.0
        unit[5] = forget * unit[5] + dt * (out0 * out0)
        unit[6] = forget * unit[6] + dt * (out1 * out1)
    _bank_weights(bank, b)


@njit(cache=True)
def _bank_weights(bank, b):
    """The weights about the measured peak (the NumPy ``_HeaveBank.peak`` and
    ``_weights``)."""
    unit, weights = b.unit, b.weights
    peak = bank.middle
    if not unit[4] < 1.0 / bank.middle:
        heave = unit[5] / unit[4] - bank.noise_heave  # (less the channels' white noise)
        rate = max(unit[6] / unit[4] - bank.noise_rate, 0.0)
        if heave > 0.0:
            peak = math.sqrt(rate / heave) / (2.0 * math.pi)
            peak = min(max(peak, bank.centres[0]), bank.centres[bank.count - 1])
    total = 0.0
    for m in range(bank.count):
        z = math.log(bank.centres[m] / peak) / bank.width
        weights[m] = math.exp(-0.5 * z * z)
        total += weights[m]
    floored = 0.0
    for m in range(bank.count):
        weights[m] = max(weights[m] / total, bank.floor)
        floored += weights[m]
    for m in range(bank.count):
        weights[m] = weights[m] / floored


@njit(cache=True)
def _bank_mixture(bank, b, k):
    """The mixture's heave ``q`` and variance ``P_qq`` (the NumPy ``_HeaveBank.mixture`` at
    ``dt = 0``: the weighted variances plus the spread of the means)."""
    mean = 0.0
    for m in range(bank.count):
        mean += b.weights[m] * b.x[m, k]
    spread = 0.0
    for m in range(bank.count):
        spread += b.weights[m] * b.p[m, k, k]
    for m in range(bank.count):
        d = b.x[m, k] - mean
        spread += b.weights[m] * (d * d)
    return mean, spread


@njit(cache=True)
def _bank_target(bank, b, k, entry, target, jerk, moved):
    """The mixture's ``(q, q', q'')`` moved by each model (move-table ``entry``, -1: not
    moved) into column 2 (z) of ``target`` (3, 6), its models' jerk into ``jerk[2]``
    (``moved`` (n,): scratch)."""
    n = b.x.shape[1]
    for r in range(3):
        target[r, 2] = 0.0
    total_jerk = 0.0
    for m in range(bank.count):
        if entry < 0:
            for i in range(n):
                moved[i] = b.x[m, i]
        else:
            phi = bank.move.phis[entry, m]
            for i in range(n):
                total = 0.0
                for j in range(n):
                    total += b.x[m, j] * phi[i, j]
                moved[i] = total
        for r in range(3):
            target[r, 2] += b.weights[m] * moved[k + r]
        total = 0.0
        for j in range(n):
            total += moved[j] * bank.jerk_rows[m, j]
        total_jerk += b.weights[m] * total
    jerk[2] = total_jerk


@njit(cache=True)
def _gate_update(constants, kt, kr, state, dt, qs, errors):
    """The confidence gate's statistics and gain after a sample ``dt`` [s] after the last
    (the NumPy ``_gate_update`` and ``_measured_translation``); ``kt``, ``kr``: the index of
    ``q`` in the translations' and the rotations' states; ``qs``, ``errors`` (6,): scratch
    (the filter's q and P_qq)."""
    gc, gate, level = constants.gate, state.gate, state.level
    memory = gc.time
    weight = dt if dt > 0.0 else 1.0 / max(constants.sample_rate, 1.0)
    forget = math.exp(-weight / memory)
    xt, xr = state.translation.x, state.rotation.x
    for d in range(3):
        qs[d], errors[d] = xt[d, kt], state.translation.p[d, kt, kt]
        qs[3 + d], errors[3 + d] = xr[d, kr], state.rotation.p[d, kr, kr]
    if constants.bank.count > 0:
        qs[2], errors[2] = _bank_mixture(constants.bank, state.bank, kt)
    for c in range(6):
        q = qs[c]
        gate[0, c] = gate[0, c] * forget + weight
        gate[1, c] = gate[1, c] * forget + weight * q
        gate[2, c] = gate[2, c] * forget + weight * q * q
    w = gate[0, 0]
    if w < gc.judge:
        return
    lag = 1.0 - math.exp(-weight / (gc.lag * memory))
    for c in range(6):
        mean = gate[1, c] / w
        variance = max(gate[2, c] / w - mean * mean, gc.floor)
        motion = max(variance - errors[c], 0.0)  # (the rotations: the filter's own error)
        if constants.adapt_time > 0.0 and c < 3:  # (the translations: the accelerometers')
            rms2 = gc.design_rms[c] * gc.design_rms[c]
            if c == 2:
                motion = state.sea[13] * state.sea[13]
            elif level[0, 0] > 0.0:
                mean = level[1, c] / level[0, c]
                band = max(level[2, c] / level[0, c] - mean * mean - constants.r_acc[c], 0.0)
                motion = rms2 * band / constants.acc_design[c]
            else:
                motion = rms2
        raw = min(gc.margin * motion / variance, 1.0)
        gate[3, c] += lag * (raw - gate[3, c])


@njit(cache=True)
def _gated(gate_time, gate, target, jerk):
    """``target`` (3, 6) and ``jerk`` (6,) shrunk by the gate (``gate_time`` [s], 0: off;
    the state's ``gate`` (4, 6)) toward the running mean, in place (the NumPy ``_gated``):
    ``m + g (q - m)``, ``g q'``, ``g q''``, ``g j``."""
    if gate_time == 0.0 or gate[0, 0] <= 0.0:
        return
    for c in range(6):
        gain = gate[3, c]
        target[0, c] = target[0, c] * gain + (1.0 - gain) * (gate[1, c] / gate[0, c])
        target[1, c] = target[1, c] * gain
        target[2, c] = target[2, c] * gain
        jerk[c] = jerk[c] * gain


@njit(cache=True)
def _lag(constants, tau, t):
    """The prediction interval ``t - tau`` [s] (0: not predicting, or no sample yet)."""
    if constants.predict and math.isfinite(tau):
        return max(0.0, t - tau)
    return 0.0


@njit(cache=True)
def _target_into(model, group, entry, target, jerk, moved):
    """The group's ``(q, q', q'')`` moved by move-table entry ``entry`` (-1: not moved) into
    its columns of ``target`` (3, 6), its model's jerk into ``jerk`` (6,) (the NumPy
    ``_target``); ``moved`` (3, n) scratch."""
    x = group.x
    n = x.shape[1]
    if entry < 0:
        for d in range(3):
            for i in range(n):
                moved[d, i] = x[d, i]
    else:
        phi = model.move.phis[entry]
        for d in range(3):
            for i in range(n):
                total = 0.0
                for j in range(n):
                    total += x[d, j] * phi[i, j]
                moved[d, i] = total
    for d in range(3):
        for r in range(3):
            target[r, model.offset + d] = moved[d, model.k + r]
        total = 0.0
        for j in range(n):
            total += moved[d, j] * model.jerk_row[j]
        jerk[model.offset + d] = total


@njit(cache=True)
def _output_step(constants, state, t, target, jerk):
    """The output stage's step (the NumPy ``_OutputStage.step``), in place."""
    out, previous, feed = state.output, state.output_target, state.output_jerk
    time = state.output_time[0]
    w = constants.output_w
    gains = constants.output_gains
    dt = t - time
    if not (math.isfinite(time) and dt * w <= 0.5):
        for c in range(6):
            out[0, c], out[1, c], out[2, c] = target[0, c], target[1, c], target[2, c]
            feed[c] = jerk[c]
    elif dt > 0.0:
        lag = 1.0 - math.exp(-w * dt)
        for c in range(6):
            feed[c] = feed[c] + lag * ((target[2, c] - previous[2, c]) / dt - feed[c])
            j = feed[c] - (
                gains[0] * (out[0, c] - previous[0, c])
                + gains[1] * (out[1, c] - previous[1, c])
                + gains[2] * (out[2, c] - previous[2, c])
            )
            q, v, a = out[0, c], out[1, c], out[2, c]
            out[0, c] = q + dt * (v + dt * (0.5 * a + dt * j / 6.0))
            out[1, c] = v + dt * (a + 0.5 * dt * j)
            out[2, c] = a + dt * j
    if not dt <= 0.0:
        for c in range(6):
            previous[0, c], previous[1, c], previous[2, c] = target[0, c], target[1, c], \
                target[2, c]  # fmt: skip
            previous[3, c] = jerk[c]
        state.output_time[0] = t


@njit(cache=True)
def _sample(constants, translation, rotation, state, readings, i, scratch):
    """One controller sample ``i`` (the NumPy ``reading``). First the entries it needs are
    looked up (from the clock alone: what the sample will do to it); a missing one returns
    ``(table, key)`` with nothing changed. Then the sample: ``(-1, 0)``."""
    coordinates, target, jerk = scratch.coordinates, scratch.target, scratch.jerk
    xn, tmp, ph = scratch.vector, scratch.matrix, scratch.ph
    t, stamp = readings.times[i], readings.stamps[i]
    clock = state.clock
    readings.out_nan[i] = False
    if readings.nan[i]:
        state.rejected[0] += 1
        readings.out_nan[i] = True
        return _NONE, np.int64(0)
    fresh = stamp > clock[1] or not math.isfinite(clock[0])
    same = False
    if fresh:
        ship_coordinates_kernel(readings.rotations[i], readings.positions[i],
                                readings.twists[i], readings.accelerations[i],
                                coordinates)  # fmt: skip
        finite, same = True, True
        for r in range(3):
            for c in range(6):
                value = coordinates[r, c]
                if not math.isfinite(value):
                    finite = False
                if value != state.values[6 * r + c]:
                    same = False
        if not finite:
            state.rejected[0] += 1
            readings.out_nan[i] = True
            return _NONE, np.int64(0)
    update = fresh and not same
    # ---- the plan: the clock after the sample, the entries it needs
    start = not math.isfinite(clock[0])
    tau = stamp - constants.latency if update else clock[0]
    hold = clock[2]
    if update:
        hold = math.nan
    elif fresh and not math.isfinite(hold):
        hold = clock[3]
    match, sea, model_t, model_r, model_b, highpass = -1, -1, -1, -1, -1, -1
    weight, dt_update = 0.0, 0.0
    if update and not start:
        dt_update = tau - clock[0]
    if update:
        if constants.adapt_time > 0.0:
            dt = dt_update
            weight = dt if dt > 0.0 else 1.0 / max(constants.sample_rate, 1.0)
            key = _ns(weight)
            match = _find(constants.match.keys, constants.match.count, key)
            if match < 0:
                return _MATCH, key
            if dt > 0.0:
                key = _ns(dt)
                lowpass = constants.heave.lowpass
                sea = _find(lowpass.keys, lowpass.count, key)
                if sea < 0:
                    return _SEA, key
        if not start:
            key = _ns(tau - clock[0])
            model_t = _find(translation.model.keys, translation.model.count, key)
            if model_t < 0:
                return _MODEL[0], key
            model_r = _find(rotation.model.keys, rotation.model.count, key)
            if model_r < 0:
                return _MODEL[1], key
            if constants.bank.count > 0:
                bank = constants.bank
                model_b = _find(bank.model.keys, bank.model.count, key)
                if model_b < 0:
                    return _BANK_MODEL, key
                highpass = _find(bank.highpass.keys, bank.highpass.count, key)
                if highpass < 0:
                    return _BANK_HIGHPASS, key
    output = constants.output_bandwidth > 0.0
    held = output and math.isfinite(hold)
    moves = not (held and math.isfinite(state.output_time[0]))  # (else: the output held)
    at = t
    if not output and math.isfinite(hold):
        at = hold
    elif held:
        at = hold
    move_t, move_r, move_b = -1, -1, -1
    if moves:
        dt = _lag(constants, tau, at)
        if dt != 0.0:
            key = _ns(dt)
            move_t = _find(translation.move.keys, translation.move.count, key)
            if move_t < 0:
                return _MOVE[0], key
            move_r = _find(rotation.move.keys, rotation.move.count, key)
            if move_r < 0:
                return _MOVE[1], key
            if constants.bank.count > 0:
                move_b = _find(constants.bank.move.keys, constants.bank.move.count, key)
                if move_b < 0:
                    return _BANK_MOVE, key
    steps = moves and output and not held  # (the output stage steps at t)
    if steps and not state.output_checked[0]:
        period = t - state.output_time[0]
        if math.isfinite(state.output_time[0]) and period > 0.0:
            if period * constants.output_w > 0.5:  # (the NumPy ``_check_period``)
                return _REFUSE, np.int64(0)
            state.output_checked[0] = True
    # ---- the sample
    if fresh:
        if same:
            clock[2] = hold
            clock[1] = stamp
        else:
            clock[2] = math.nan
            for r in range(3):
                for c in range(6):
                    state.values[6 * r + c] = coordinates[r, c]
            # the filter's update (the NumPy ``update``)
            if match >= 0:
                _adapt(constants, translation, state, match, weight, coordinates)
                _learn_heave(constants, translation.design[2, 0], state, sea, dt_update,
                             coordinates[2, 2], scratch.variances)  # fmt: skip
            if not start:
                _predict(translation, state.translation, model_t, xn, tmp)
            _update(translation, state.translation, coordinates, ph)
            if not start:
                _predict(rotation, state.rotation, model_r, xn, tmp)
            _update(rotation, state.rotation, coordinates, ph)
            if constants.bank.count > 0:  # (after the learner: its level scales the models)
                scale = state.translation.intensity[2, 0] / translation.design[2, 0]
                _bank_step(constants.bank, translation, state, model_b, highpass, dt_update,
                           scale, coordinates, xn, tmp, ph)  # fmt: skip
            if constants.gate.time > 0.0:
                _gate_update(constants, translation.k, rotation.k, state, dt_update, scratch.qs,
                             scratch.errors)  # fmt: skip
            clock[0], clock[1] = tau, stamp
    clock[3] = t
    if moves:
        _target_into(translation, state.translation, move_t, target, jerk,
                     scratch.moved_translation)  # fmt: skip
        _target_into(rotation, state.rotation, move_r, target, jerk, scratch.moved_rotation)
        if constants.bank.count > 0:
            _bank_target(constants.bank, state.bank, translation.k, move_b, target, jerk,
                         scratch.moved_bank)  # fmt: skip
        _gated(constants.gate.time, state.gate, target, jerk)
        if steps:
            _output_step(constants, state, t, target, jerk)
    if not moves or steps:  # (the output stage's state is the output)
        for r in range(3):
            for c in range(6):
                target[r, c] = state.output[r, c]
    row = scratch.ship
    ship_state_into(target[0], target[1], target[2], scratch.centre, row)
    for a in range(3):
        for b in range(3):
            readings.out_rotations[i, a, b] = row[3 * a + b]
        readings.out_positions[i, a] = row[SHIP_POSITION + a]
    for a in range(6):
        readings.out_twists[i, a] = row[SHIP_TWIST + a]
        readings.out_accelerations[i, a] = row[SHIP_ACCELERATION + a]
    return _NONE, np.int64(0)


@njit(cache=True)
def estimate_block(constants, translation, rotation, state, readings, start, scratch):
    """The estimates of readings ``start..`` in order (and the confidence gate's gains after
    each), ``state`` updated in place (``scratch``: a :class:`BlockScratch`, the estimator's
    own). Returns
    ``(status, sample, table, key)``: :attr:`BlockStatus.DONE`, or
    :attr:`BlockStatus.MISSING` with the sample that needs table ``table``'s ``key`` [ns]
    (the state as before that sample)."""
    for i in range(start, readings.times.shape[0]):
        table, key = _sample(constants, translation, rotation, state, readings, i, scratch)
        if table == _REFUSE:
            return _REFUSED, i, _NONE, key
        if table >= 0:
            return _MISSING, i, table, key
        for c in range(6):
            readings.out_confidence[i, c] = state.gate[3, c]
    return _DONE, readings.times.shape[0], _NONE, np.int64(0)
