"""Compiled numeric checks of the supervisor (:mod:`.supervisor`), one call per check.

The supervisor runs at every controller sample; its checks are a few comparisons on 6- to
24-vectors, which NumPy turns into a dozen small calls each. These kernels do each check in
one pass and leave the decisions (events, modes) to the supervisor's Python code. The tests of
:mod:`.supervisor` exercise every branch through them.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = [
    "guard_check",
    "pressure_check",
    "quiet_checks",
    "reading_values",
    "tracking_check",
    "within",
]


@njit(cache=True)
def reading_values(values, previous, has_previous, rotation, translation, twist, acceleration):
    """Pack a reading into ``values`` (translation, rotation row-major, twist, acceleration:
    24 entries) and compare it with ``previous``.

    Returns 1 if a value is not finite, 2 if finite and bit-identical to ``previous`` (when
    ``has_previous``), else 0.
    """
    for i in range(3):
        values[i] = translation[i]
        for j in range(3):
            values[3 + 3 * i + j] = rotation[i, j]
    for i in range(6):
        values[12 + i] = twist[i]
        values[18 + i] = acceleration[i]
    same = has_previous
    for i in range(24):
        if not math.isfinite(values[i]):
            return 1
        if same and values[i] != previous[i]:
            same = False
    return 2 if same else 0


@njit(cache=True)
def pressure_check(pressures, relief, cavitation, area_1, area_2):
    """``(at_limit, load)``: a chamber at 0.999 relief or within 1 kPa of cavitation, and the
    sum of the leg forces ``P1 A1 - P2 A2`` [N]."""
    at_limit = False
    load = 0.0
    for k in range(pressures.shape[0]):
        p1, p2 = pressures[k, 0], pressures[k, 1]
        if p1 >= 0.999 * relief or p2 >= 0.999 * relief:
            at_limit = True
        if p1 <= cavitation + 1e3 or p2 <= cavitation + 1e3:
            at_limit = True
        load += p1 * area_1 - p2 * area_2
    return at_limit, load


@njit(cache=True)
def tracking_check(lengths, last_legs, limit, tracking_since):
    """True when a leg is more than ``limit`` from its last reference or a tracking timer
    (a non-NaN entry of ``tracking_since``) runs."""
    for k in range(lengths.shape[0]):
        if abs(lengths[k] - last_legs[k]) > limit or not math.isnan(tracking_since[k]):
            return True
    return False


@njit(cache=True)
def within(lengths, low, high):
    """Every length in ``[low, high]``."""
    for k in range(lengths.shape[0]):
        if not (low <= lengths[k] <= high):
            return False
    return True


@njit(cache=True)
def guard_check(
    lengths, before, elapsed, u, low, high, guard_margin, guard_time, speed, margin_low,
    margin_high, cut,
):  # fmt: skip
    """The end-stop guard's arithmetic: leg speeds from ``before`` over ``elapsed`` seconds
    (zero when ``elapsed <= 0``), the speed-dependent margins, and ``cut`` (a leg within its
    margin of an end whose command drives it further). Fills the four output arrays; returns
    how many legs are cut."""
    count = 0
    for k in range(lengths.shape[0]):
        v = (lengths[k] - before[k]) / elapsed if elapsed > 0.0 else 0.0
        speed[k] = v
        hi_margin = guard_margin + max(v, 0.0) * guard_time
        lo_margin = guard_margin + max(-v, 0.0) * guard_time
        margin_high[k] = hi_margin
        margin_low[k] = lo_margin
        c = (lengths[k] > high - hi_margin and u[k] > 0.0) or (
            lengths[k] < low + lo_margin and u[k] < 0.0
        )
        cut[k] = c
        if c:
            count += 1
    return count


@njit(cache=True)
def quiet_checks(
    values, previous, rotation, translation, twist, acceleration, pressures, relief, cavitation,
    area_1, area_2, lengths, last_legs, tracking_limit, tracking_since, reference_legs, low,
    high,
):  # fmt: skip
    """Whether one sample is quiet for the supervisor, and the measured leg-force sum: the
    reading finite and moving (:func:`reading_values` code 0 against ``previous``), no chamber
    at a pressure bound (:func:`pressure_check`), no tracking error nor timer
    (:func:`tracking_check`), the reference inside the stroke margin (:func:`within`).
    ``values`` receives the packed reading. Returns ``(quiet, load)``."""
    if reading_values(values, previous, True, rotation, translation, twist, acceleration) != 0:
        return False, 0.0
    at_limit, load = pressure_check(pressures, relief, cavitation, area_1, area_2)
    if at_limit or tracking_check(lengths, last_legs, tracking_limit, tracking_since):
        return False, load
    return within(reference_legs, low, high), load
