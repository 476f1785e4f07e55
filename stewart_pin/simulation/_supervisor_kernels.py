"""Compiled numeric checks of the supervisor (:mod:`.supervisor`), one call per check.

The supervisor runs at every controller sample; its checks are a few comparisons on 6- to
24-vectors, which NumPy turns into a dozen small calls each. These kernels do each check in
one pass and leave the decisions (events, modes) to the supervisor's Python code. The tests of
:mod:`.supervisor` exercise every branch through them.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit

from ..packed import BoolArray1, FloatArray1

__all__ = [
    "Q_LAST_SAMPLE",
    "Q_LAST_TIME",
    "Q_LOAD_BASELINE",
    "Q_LOAD_FILTERED",
    "Q_MOVED",
    "Q_PRESSURE_REPORTED",
    "Q_PRESSURE_SINCE",
    "Q_SIZE",
    "Q_TAKEN",
    "Q_TIME_BEFORE",
    "Q_UNCHANGED_SINCE",
    "guard_cuts",
    "SUPERVISION_PLANNED",
    "SUPERVISION_PLANNED_TRACKED",
    "SUPERVISION_QUIET",
    "SupervisorQuiet",
    "planned_sample_check",
    "guard_check",
    "guard_commit",
    "quiet_commit",
    "quiet_sample_check",
    "pressure_check",
    "quiet_checks",
    "reading_values",
    "tracking_check",
    "unchanged_may_be_quiet",
    "within",
]


@njit(cache=True)
def reading_values(values, previous, rotation, translation, twist, acceleration):
    """Pack a reading into ``values`` (translation, rotation row-major, twist, acceleration:
    24 entries) and compare it with ``previous``.

    Returns 1 if a value is not finite, 2 if finite and bit-identical to ``previous``, else 0.
    With no previous reading, ``previous`` is NaN (never identical to a finite value). (No
    flag for it: a constant ``True`` from :func:`quiet_checks` where Python passes a variable
    compiled a second copy.)
    """
    for i in range(3):
        values[i] = translation[i]
        for j in range(3):
            values[3 + 3 * i + j] = rotation[i, j]
    for i in range(6):
        values[12 + i] = twist[i]
        values[18 + i] = acceleration[i]
    same = True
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
def unchanged_may_be_quiet(t, moved, unchanged_since, last_time, frozen_time):
    """Whether a reading bit-identical to the last one at ``t`` [s] is not yet *frozen* for
    :meth:`.Supervisor.reading` (a sensor sampled slower than the loop repeats its reading
    between samples): not ``moved`` yet, or unchanged (since ``unchanged_since``; NaN: since
    the last sample, ``last_time``) for no longer than ``frozen_time`` [s]."""
    since = last_time if math.isnan(unchanged_since) else unchanged_since
    return not (moved and t - since > frozen_time)


@njit(cache=True)
def quiet_checks(
    values, previous, rotation, translation, twist, acceleration, pressures, relief, cavitation,
    area_1, area_2, lengths, last_legs, tracking_limit, tracking_since, reference_legs, low,
    high, unchanged_quiet,
):  # fmt: skip
    """Whether one sample is quiet for the supervisor, and the measured leg-force sum: the
    reading finite and moving (:func:`reading_values` code 0 against ``previous``), or
    unchanged when ``unchanged_quiet`` (:func:`unchanged_may_be_quiet`), no chamber at a
    pressure bound (:func:`pressure_check`), no tracking error nor timer
    (:func:`tracking_check`), the reference inside the stroke margin (:func:`within`).
    ``values`` receives the packed reading. Returns ``(quiet, load)``."""
    code = reading_values(values, previous, rotation, translation, twist, acceleration)
    if code == 1 or (code == 2 and not unchanged_quiet):
        return False, 0.0
    at_limit, load = pressure_check(pressures, relief, cavitation, area_1, area_2)
    if at_limit or tracking_check(lengths, last_legs, tracking_limit, tracking_since):
        return False, load
    return within(reference_legs, low, high), load


# ---------------------------------------------------------------------- the compiled loop
# entries of SupervisorQuiet.scalars
(Q_LOAD_FILTERED, Q_LOAD_BASELINE, Q_LAST_TIME, Q_TIME_BEFORE, Q_TAKEN, Q_LAST_SAMPLE,
 Q_PRESSURE_SINCE, Q_PRESSURE_REPORTED, Q_PRESSURE_NEXT, Q_MOVED, Q_UNCHANGED_SINCE,
 Q_SIZE) = range(12)  # fmt: skip
# (Q_MOVED: 1.0 once the reading has moved; Q_UNCHANGED_SINCE: when the reading last stopped
# changing [s], NaN while it changes: Supervisor._moved and _unchanged_since, which the quiet
# samples carry)
# (the pressure timer's start, NaN: none, and whether it was reported; Q_PRESSURE_NEXT: a
# planned sample's value of the timer, taken with the sample)
# a controller sample's supervision in the compiled loop (MeasuredShip.supervision): the quiet
# checks; planned (:mod:`._supervisor_plan`), with the tracking check; planned, without it
SUPERVISION_QUIET, SUPERVISION_PLANNED_TRACKED, SUPERVISION_PLANNED = 0, 1, 2


class SupervisorQuiet(NamedTuple):
    """The supervisor's state and thresholds that its quiet samples, and its planned ones
    (:meth:`.Supervisor.planned_bundle`: the plant-dependent checks), read and update, as
    arrays (:meth:`.Supervisor.quiet_bundle`; the arrays are the supervisor's own: the
    simulator packs them for the compiled loop (:mod:`stewart_pin.packed`) and copies them
    back before :meth:`.Supervisor.quiet_sync` takes back ``scalars``, so that
    :meth:`.Supervisor.get_state` sees what the compiled loop wrote)."""

    previous: FloatArray1  # (24,) the last reading, packed (reading_values)
    spare: FloatArray1  # (24,) the other buffer
    last_legs: FloatArray1  # the last reference's leg lengths [m]
    tracking_since: FloatArray1  # tracking timers (NaN: none runs)
    tracking_next: FloatArray1  # a planned sample's timers, taken with the sample
    lengths_before: FloatArray1  # the legs at the last command [m]
    speed: FloatArray1  # the guard's work arrays (guard_check)
    margin_low: FloatArray1
    margin_high: FloatArray1
    cut: BoolArray1
    guarded: BoolArray1  # (6,) the legs the guard has cut and not released yet
    scalars: FloatArray1  # Q_* entries (the load baseline NaN: none yet)
    relief: float  # [Pa]
    cavitation: float  # [Pa]
    area_1: float  # [m^2]
    area_2: float  # [m^2]
    tracking_limit: float  # [m]
    tracking_time: float  # [s]
    reference_low: float  # the stroke margin's ends [m]
    reference_high: float
    load_change: float  # relative
    stale_time: float  # [s]
    frozen_time: float  # [s]
    supply_low: float  # [Pa]
    pressure_limit_time: float  # [s]
    length_min: float  # [m]
    length_max: float
    guard_margin: float  # [m]
    guard_time: float  # [s]


@njit(cache=True, inline="always")
def quiet_sample_check(sq, t, rotation, position, twist, acceleration, stamp, pressures,
                       lengths, reference_legs, dt, supply):  # fmt: skip
    """:meth:`.Supervisor.quiet_sample`'s checks after its state's (which the caller made
    when it built ``sq``): ``(quiet, filtered load, load baseline)``; nothing is updated (see
    :func:`quiet_commit`)."""
    if not t - stamp <= sq.stale_time + 1e-12:
        return False, 0.0, 0.0
    if math.isfinite(supply) and supply < sq.supply_low:
        return False, 0.0, 0.0
    s = sq.scalars
    unchanged_quiet = unchanged_may_be_quiet(
        t, s[Q_MOVED] != 0.0, s[Q_UNCHANGED_SINCE], s[Q_LAST_TIME], sq.frozen_time
    )
    quiet, load = quiet_checks(
        sq.spare, sq.previous, rotation, position, twist, acceleration, pressures, sq.relief,
        sq.cavitation, sq.area_1, sq.area_2, lengths, sq.last_legs, sq.tracking_limit,
        sq.tracking_since, reference_legs, sq.reference_low, sq.reference_high,
        unchanged_quiet,
    )  # fmt: skip
    if not quiet:
        return False, 0.0, 0.0
    return _load_step(sq, t, load, dt)


@njit(cache=True, inline="always")
def _load_step(sq, t, load, dt):
    """The load filter's step on the measured leg-force sum ``load`` [N]: ``(no load change
    to report, filtered load, load baseline)`` (nothing updated)."""
    current = sq.scalars[Q_LOAD_FILTERED]
    filtered = current + min(1.0, dt / 2.0) * (load - current)
    baseline = sq.scalars[Q_LOAD_BASELINE]
    if t >= 2.0:
        if math.isnan(baseline):
            baseline = filtered
        if abs(baseline) > 0 and abs(filtered - baseline) > sq.load_change * abs(baseline):
            return False, 0.0, 0.0
    return True, filtered, baseline


@njit(cache=True, inline="always")
def planned_sample_check(sq, t, pressures, lengths, dt, tracked):
    """The plant-dependent checks of :meth:`.Supervisor.reference` on a planned sample (its
    reading, supply check and composed reference are the plan's, :mod:`._supervisor_plan`):
    no chamber at a pressure bound for ``pressure_limit_time`` unreported (the pressure
    timer's next value into ``Q_PRESSURE_NEXT``), no load change to report and, when
    ``tracked`` (the sample is one on which the supervisor makes its tracking check), no
    tracking timer run out (:func:`_tracking_timers`). Returns ``(quiet, filtered load, load
    baseline)``; nothing of the state is updated (see :func:`quiet_commit`)."""
    at_limit, load = pressure_check(pressures, sq.relief, sq.cavitation, sq.area_1, sq.area_2)
    since = math.nan
    if at_limit:  # (the pressure timer: its report is the general composition's)
        since = sq.scalars[Q_PRESSURE_SINCE]
        if math.isnan(since):
            since = t
        if sq.scalars[Q_PRESSURE_REPORTED] == 0.0 and t - since >= sq.pressure_limit_time:
            return False, 0.0, 0.0
    sq.scalars[Q_PRESSURE_NEXT] = since
    if not _tracking_timers(sq, t, lengths, tracked):
        return False, 0.0, 0.0
    return _load_step(sq, t, load, dt)


@njit(cache=True, inline="always")
def _tracking_timers(sq, t, lengths, tracked):
    """:meth:`.Supervisor.reference`'s tracking check on a planned sample: when ``tracked``,
    each leg beyond the tracking limit from the last reference starts its timer (or keeps it
    running), the others stop theirs, into ``sq.tracking_next``; False when a timer has run
    ``tracking_time`` (the report is the general composition's). Not ``tracked``: the timers
    as they are."""
    for k in range(lengths.shape[0]):
        since = sq.tracking_since[k]
        if tracked:
            if abs(lengths[k] - sq.last_legs[k]) > sq.tracking_limit:
                if math.isnan(since):
                    since = t
                if t - since >= sq.tracking_time:
                    return False
            else:
                since = math.nan
        sq.tracking_next[k] = since
    return True


@njit(cache=True, inline="always")
def quiet_commit(sq, filtered, baseline, reference_legs, t, sample, quiet):
    """What :meth:`.Supervisor.quiet_sample` updates on a ``quiet`` sample (the two reading
    buffers swapped by value, the reading's unchanged timer), and on a planned one (not
    ``quiet``: its readings are the plan's; the pressure and tracking timers the sample's,
    :func:`planned_sample_check`); ``sample``: its index in the block, for the sync."""
    if quiet:
        same = True  # (the new reading, in spare, bit-identical to the last: both finite)
        for i in range(sq.previous.shape[0]):
            value = sq.spare[i]
            if value != sq.previous[i]:
                same = False
            sq.spare[i] = sq.previous[i]
            sq.previous[i] = value
        if same:
            if math.isnan(sq.scalars[Q_UNCHANGED_SINCE]):
                sq.scalars[Q_UNCHANGED_SINCE] = sq.scalars[Q_LAST_TIME]
        else:
            sq.scalars[Q_MOVED] = 1.0
            sq.scalars[Q_UNCHANGED_SINCE] = math.nan
    else:
        since = sq.scalars[Q_PRESSURE_NEXT]
        sq.scalars[Q_PRESSURE_SINCE] = since
        if math.isnan(since):
            sq.scalars[Q_PRESSURE_REPORTED] = 0.0
        for i in range(sq.tracking_since.shape[0]):
            sq.tracking_since[i] = sq.tracking_next[i]
    for i in range(sq.last_legs.shape[0]):
        sq.last_legs[i] = reference_legs[i]
    sq.scalars[Q_LOAD_FILTERED] = filtered
    sq.scalars[Q_LOAD_BASELINE] = baseline
    sq.scalars[Q_LAST_TIME] = t
    sq.scalars[Q_TAKEN] += 1.0
    sq.scalars[Q_LAST_SAMPLE] = sample


@njit(cache=True, inline="always")
def guard_cuts(sq, lengths, u, t):
    """Whether :meth:`.Supervisor.command`'s end-stop guard would report on this sample: a
    leg it cuts that is not guarded already (a guarded leg is released first when it is 5 mm
    out of the guard zone, as there). The guard's work arrays are written, nothing of the
    supervisor's state (see :func:`guard_commit`)."""
    elapsed = t - sq.scalars[Q_TIME_BEFORE]
    count = guard_check(
        lengths, sq.lengths_before, elapsed, u, sq.length_min, sq.length_max, sq.guard_margin,
        sq.guard_time, sq.speed, sq.margin_low, sq.margin_high, sq.cut,
    )  # fmt: skip
    if count == 0:
        return False
    for k in range(lengths.shape[0]):
        if sq.cut[k] and not (sq.guarded[k] and not _released(sq, lengths, k)):
            return True
    return False


@njit(cache=True, inline="always")
def _released(sq, lengths, k):
    """Whether guarded leg ``k`` is 5 mm out of the guard zone (the margins of this
    sample's :func:`guard_check`)."""
    return (sq.length_min + sq.margin_low[k] + 0.005 < lengths[k]
            < sq.length_max - sq.margin_high[k] - 0.005)  # fmt: skip


@njit(cache=True, inline="always")
def guard_commit(sq, lengths, t, u):
    """What :meth:`.Supervisor.command` updates when it reports nothing (after
    :func:`guard_cuts`): the guarded legs released, the command ``u`` of those still guarded
    that it cuts set to zero (in place), the legs and time of this command kept."""
    for k in range(lengths.shape[0]):
        if sq.guarded[k]:
            if _released(sq, lengths, k):
                sq.guarded[k] = False
            elif sq.cut[k]:
                u[k] = 0.0
    for i in range(lengths.shape[0]):
        sq.lengths_before[i] = lengths[i]
    sq.scalars[Q_TIME_BEFORE] = t
