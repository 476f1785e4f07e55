"""Compiled twin of :meth:`stewart_pin.estimation.kalman.WaveKalmanEstimator.reading` over a
block of controller samples (numba): the same steps (the frozen and non-finite checks, the
sea-adaptive level, the prediction and the channel-by-channel update of each group, the move
over the latency, the output stage, the ship state of its coordinates), in plain loops.

The kernels know nothing of the wave model: the transitions ``Phi(dt)``, the unit process
noises and the matching low-pass's discretisation come in tables keyed by ``dt`` in whole
nanoseconds (the keys of the NumPy caches, filled from them: the same matrices), the
measurement rows and variances in a :class:`GroupModel` per group. A key the tables lack stops
the kernel *before* the sample that needs it (its state restored from the sample's start):
:func:`estimate_block` returns ``(MISSING, j, table, key)``, Python adds the entry and calls
again from ``j``. The arithmetic is the NumPy code's in another summation order (BLAS
products against plain loops), so the numbers agree to rounding, not bit for bit (the tests
state the bound).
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
    ship_state_kernel,
)

__all__ = [
    "BlockStatus",
    "FilterConstants",
    "FilterState",
    "GroupModel",
    "MatchTable",
    "ModelTable",
    "ReadingArrays",
    "Table",
    "estimate_block",
    "ship_coordinates_kernel",
]


class BlockStatus(IntEnum):
    """What :func:`estimate_block` returns first."""

    DONE = 0  # every sample estimated
    MISSING = 1  # a table lacks a key: add it and call again from the sample returned


class Table(IntEnum):
    """Which table a missing key belongs to."""

    TRANSLATION_MODEL = 0  # Phi and the unit process noises of the translations
    TRANSLATION_MOVE = 1  # Phi alone (a prediction of the state) of the translations
    ROTATION_MODEL = 2
    ROTATION_MOVE = 3
    MATCH = 4  # the matching low-pass of the sea-adaptive level


# (the kernels return plain integers: numba types an IntEnum member apart from an int)
_NONE = np.int64(-1)
_MODEL = (np.int64(Table.TRANSLATION_MODEL), np.int64(Table.ROTATION_MODEL))
_MOVE = (np.int64(Table.TRANSLATION_MOVE), np.int64(Table.ROTATION_MOVE))
_MATCH = np.int64(Table.MATCH)
_DONE, _MISSING = np.int64(BlockStatus.DONE), np.int64(BlockStatus.MISSING)


class ModelTable(NamedTuple):
    """``Phi(dt)`` (and for a model table the unit process noises) per ``dt`` in ns;
    ``count[0]`` entries used (the arrays have room for more)."""

    keys: np.ndarray  # (capacity,) int64 [ns]
    count: np.ndarray  # (1,) int64
    phis: np.ndarray  # (capacity, n, n)
    units: np.ndarray  # (capacity, sources, n, n) (a move table: (capacity, 1, 1, 1), unused)


class MatchTable(NamedTuple):
    """The matching low-pass moved over ``dt`` with a held input, per ``dt`` in ns."""

    keys: np.ndarray  # (capacity,) int64 [ns]
    count: np.ndarray  # (1,) int64
    phis: np.ndarray  # (capacity, 2, 2)
    gammas: np.ndarray  # (capacity, 2)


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


@njit(cache=True)
def _predict(model, state, entry):
    """``x <- Phi x``, ``P <- Phi P Phi^T + Q`` with ``Q = sum_k intensity_k units_k``."""
    phi, units = model.model.phis[entry], model.model.units[entry]
    x, p, intensity = state.x, state.p, state.intensity
    n = x.shape[1]
    xn = np.empty(n)
    tmp = np.empty((n, n))
    for d in range(3):
        for i in range(n):
            total = 0.0
            for j in range(n):
                total += x[d, j] * phi[i, j]
            xn[i] = total
        x[d, :] = xn
        for i in range(n):
            for c in range(n):
                total = 0.0
                for j in range(n):
                    total += phi[i, j] * p[d, j, c]
                tmp[i, c] = total
        for i in range(n):
            for c in range(n):
                total = 0.0
                for j in range(n):
                    total += tmp[i, j] * phi[c, j]
                q = 0.0
                for s in range(intensity.shape[1]):
                    q += intensity[d, s] * units[s, i, c]
                p[d, i, c] = total + q


@njit(cache=True)
def _update(model, state, coordinates):
    """Scalar updates channel by channel (the NumPy ``_Group.update``), then ``P``
    symmetrised."""
    x, p = state.x, state.p
    n = x.shape[1]
    ph = np.empty(n)
    for c in range(model.rows.shape[0]):
        h = model.rows[c]
        row = model.rows_of_z[c]
        for d in range(3):
            for i in range(n):
                total = 0.0
                for j in range(n):
                    total += p[d, i, j] * h[j]
                ph[i] = total
            total, predicted = 0.0, 0.0
            for i in range(n):
                total += ph[i] * h[i]
                predicted += x[d, i] * h[i]
            denominator = total + model.variances[c]
            innovation = coordinates[row, model.offset + d] - predicted
            for i in range(n):
                gain = ph[i] / denominator
                x[d, i] += gain * innovation
                for j in range(n):
                    p[d, i, j] -= gain * ph[j]
    for d in range(3):
        for i in range(n):
            for j in range(i + 1, n):
                mean = 0.5 * (p[d, i, j] + p[d, j, i])
                p[d, i, j] = mean
                p[d, j, i] = mean
            p[d, i, i] = 0.5 * (p[d, i, i] + p[d, i, i])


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
def _moved_into(model, state, entry, out):
    """``out`` (3, n): the state moved by ``Phi`` of move-table entry ``entry`` (-1: not
    moved)."""
    x = state.x
    n = x.shape[1]
    if entry < 0:
        out[:, :] = x
        return
    phi = model.move.phis[entry]
    for d in range(3):
        for i in range(n):
            total = 0.0
            for j in range(n):
                total += x[d, j] * phi[i, j]
            out[d, i] = total


@njit(cache=True)
def _lag(constants, state, t):
    """The prediction interval ``t - tau`` (0: not predicting, or no sample yet)."""
    tau = state.clock[0]
    if constants.predict and math.isfinite(tau):
        return max(0.0, t - tau)
    return 0.0


@njit(cache=True)
def _move_entry(model, dt):
    """``(entry, key)``: the move-table entry of ``dt`` and its key (entry -1: not in the
    table, or ``dt == 0``: not moved)."""
    if dt == 0.0:
        return _NONE, np.int64(0)
    key = _ns(dt)
    return _find(model.move.keys, model.move.count, key), key


@njit(cache=True)
def _target_into(translation, rotation, state, dt, target, jerk, scratch_t, scratch_r):
    """The filter's ``(q, q', q'')`` (3, 6) moved over ``dt`` and its model's jerk (6,);
    returns ``(table, key)`` of a missing move (table -1: none missing)."""
    for g in range(2):
        model = translation if g == 0 else rotation
        group = state.translation if g == 0 else state.rotation
        scratch = scratch_t if g == 0 else scratch_r
        entry, key = _move_entry(model, dt)
        if entry == -1 and dt != 0.0:
            return _MOVE[g], key
        _moved_into(model, group, entry, scratch)
        n = scratch.shape[1]
        for d in range(3):
            for r in range(3):
                target[r, model.offset + d] = scratch[d, model.k + r]
            total = 0.0
            for j in range(n):
                total += scratch[d, j] * model.jerk_row[j]
            jerk[model.offset + d] = total
    return _NONE, np.int64(0)


@njit(cache=True)
def _output_step(constants, state, t, target, jerk):
    """The output stage's step (the NumPy ``_OutputStage.step``), in place."""
    out, previous, feed = state.output, state.output_target, state.output_jerk
    time = state.output_time[0]
    w = constants.output_w
    gains = constants.output_gains
    dt = t - time
    if not (math.isfinite(time) and dt * w <= 0.5):
        out[:, :] = target
        feed[:] = jerk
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
        previous[:3, :] = target
        previous[3, :] = jerk
        state.output_time[0] = t


@njit(cache=True)
def _copy_state(source, target):
    for g in range(2):
        a = source.translation if g == 0 else source.rotation
        b = target.translation if g == 0 else target.rotation
        b.x[:, :] = a.x
        b.p[:, :, :] = a.p
        b.intensity[:, :] = a.intensity
    target.clock[:] = source.clock
    target.values[:] = source.values
    target.rejected[:] = source.rejected
    target.level[:, :] = source.level
    target.output[:, :] = source.output
    target.output_target[:, :] = source.output_target
    target.output_jerk[:] = source.output_jerk
    target.output_time[:] = source.output_time


@njit(cache=True)
def _write_ship(q, readings, i, centre):
    row, _ = ship_state_kernel(q[0], q[1], q[2], centre)
    for a in range(3):
        for b in range(3):
            readings.out_rotations[i, a, b] = row[3 * a + b]
        readings.out_positions[i, a] = row[SHIP_POSITION + a]
    for a in range(6):
        readings.out_twists[i, a] = row[SHIP_TWIST + a]
        readings.out_accelerations[i, a] = row[SHIP_ACCELERATION + a]


@njit(cache=True)
def _sample(constants, translation, rotation, state, readings, i, scratch):
    """One controller sample ``i`` (the NumPy ``reading``); returns ``(table, key)`` of a
    missing entry (table -1: done)."""
    coordinates, target, jerk, scratch_t, scratch_r, centre = scratch
    t, stamp = readings.times[i], readings.stamps[i]
    clock = state.clock
    readings.out_nan[i] = False
    if readings.nan[i]:
        state.rejected[0] += 1
        readings.out_nan[i] = True
        return _NONE, np.int64(0)
    if stamp > clock[1] or not math.isfinite(clock[0]):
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
        if same:
            if not math.isfinite(clock[2]):
                clock[2] = clock[3]
            clock[1] = stamp
        else:
            clock[2] = math.nan
            for r in range(3):
                for c in range(6):
                    state.values[6 * r + c] = coordinates[r, c]
            # the filter's update (the NumPy ``update``)
            tau = stamp - constants.latency
            start = not math.isfinite(clock[0])
            if constants.adapt_time > 0.0:
                dt = 0.0 if start else tau - clock[0]
                weight = dt if dt > 0.0 else 1.0 / max(constants.sample_rate, 1.0)
                key = _ns(weight)
                entry = _find(constants.match.keys, constants.match.count, key)
                if entry < 0:
                    return _MATCH, key
                _adapt(constants, translation, state, entry, weight, coordinates)
            for g in range(2):
                model = translation if g == 0 else rotation
                group = state.translation if g == 0 else state.rotation
                if not start:
                    key = _ns(tau - clock[0])
                    entry = _find(model.model.keys, model.model.count, key)
                    if entry < 0:
                        return _MODEL[g], key
                    _predict(model, group, entry)
                _update(model, group, coordinates)
            clock[0], clock[1] = tau, stamp
    clock[3] = t
    if constants.output_bandwidth == 0.0:
        at = clock[2] if math.isfinite(clock[2]) else t
        table, key = _target_into(translation, rotation, state, _lag(constants, state, at),
                                  target, jerk, scratch_t, scratch_r)  # fmt: skip
        if table >= 0:
            return table, key
    elif math.isfinite(clock[2]):  # a frozen sensor: the output held where it is
        if math.isfinite(state.output_time[0]):
            target[:, :] = state.output
        else:
            table, key = _target_into(translation, rotation, state,
                                      _lag(constants, state, clock[2]), target, jerk,
                                      scratch_t, scratch_r)  # fmt: skip
            if table >= 0:
                return table, key
    else:
        table, key = _target_into(translation, rotation, state, _lag(constants, state, t),
                                  target, jerk, scratch_t, scratch_r)  # fmt: skip
        if table >= 0:
            return table, key
        _output_step(constants, state, t, target, jerk)
        target[:, :] = state.output
    _write_ship(target, readings, i, centre)
    return _NONE, np.int64(0)


@njit(cache=True)
def estimate_block(constants, translation, rotation, state, spare, readings, start):
    """The estimates of readings ``start..`` in order, the state ``state`` updated in place
    (``spare``: a state of the same shapes, the sample's start kept in it). Returns
    ``(status, sample, table, key)``: :attr:`BlockStatus.DONE`, or
    :attr:`BlockStatus.MISSING` with the sample that needs table ``table``'s ``key`` [ns]
    (its state as before it)."""
    coordinates = np.empty((3, 6))
    target = np.empty((3, 6))
    jerk = np.empty(6)
    scratch = (
        coordinates, target, jerk, np.empty(state.translation.x.shape),
        np.empty(state.rotation.x.shape), np.zeros(3),
    )  # fmt: skip
    for i in range(start, readings.times.shape[0]):
        _copy_state(state, spare)
        table, key = _sample(constants, translation, rotation, state, readings, i, scratch)
        if table >= 0:
            _copy_state(spare, state)
            return _MISSING, i, table, key
    return _DONE, readings.times.shape[0], _NONE, np.int64(0)
