"""The supervisor's stroke bounds, each end on its own.

A pure heave of the ship moves all six legs of the paper's symmetric platform together, so a
heave sea that brings the reference inside the upper stroke margin never comes near the lower
end (and the other way round): each test sees one bound only. The supervisor is driven through
its public calls with ideal tracking (the measured legs are the reference it gave last time),
so nothing but the stroke bound can change its mode.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.hydraulics import HydraulicParams
from stewart_pin.params import PlatformParams
from stewart_pin.reference import Measurement, ReferenceGenerator
from stewart_pin.simulation.supervisor import NORMAL, REDUCED, Supervisor, SupervisorParams
from stewart_pin.states import ShipState

PLATFORM = PlatformParams.paper()
LMIN, LMAX = PLATFORM.legs.length_min, PLATFORM.legs.length_max
MARGIN = SupervisorParams().stroke_margin  # 40 mm
GUARD = SupervisorParams().guard_margin  # 15 mm
GENERATOR = ReferenceGenerator(PLATFORM, check_stroke=False)


def _ship(heave: float, heave_rate: float = 0.0, heave_acceleration: float = 0.0) -> ShipState:
    return ShipState(
        pin.SE3(np.eye(3), np.array([0.0, 0.0, heave])),
        pin.Motion(np.array([0.0, 0.0, heave_rate, 0.0, 0.0, 0.0])),
        pin.Motion(np.array([0.0, 0.0, heave_acceleration, 0.0, 0.0, 0.0])),
    )


def _heave_for_leg_length(length: float) -> float:
    """The static ship heave [m] whose reference puts every leg at ``length`` (bisection)."""
    lo, hi = -0.5, 0.5
    increasing = GENERATOR(_ship(hi)).leg_lengths[0] > GENERATOR(_ship(lo)).leg_lengths[0]
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        longer = GENERATOR(_ship(mid)).leg_lengths[0] > length
        if longer == increasing:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _drive(peak_length: float, duration: float = 6.0, period: float = 4.0, dt: float = 0.01):
    """Run a heave sea whose reference goes from mid-stroke out to ``peak_length`` and back
    (one cosine swell of ``period``); returns the supervisor, the references it passed on and
    the unsupervised references."""
    supervisor = Supervisor(SupervisorParams(), PLATFORM, HydraulicParams.paper())
    mid = _heave_for_leg_length(0.5 * (LMIN + LMAX))
    peak = _heave_for_leg_length(peak_length)
    pressures = np.column_stack([np.full(6, 8e6), np.full(6, 4e6)])  # well inside the bounds
    given, wanted = [], []
    measured = GENERATOR(_ship(mid)).leg_lengths
    w = 2.0 * math.pi / period
    for k in range(int(round(duration / dt)) + 1):
        t = k * dt
        phase = min(t, period) * w
        a = 0.5 * (peak - mid)
        heave = mid + a * (1.0 - math.cos(phase))
        rate = a * w * math.sin(phase) if t < period else 0.0
        acceleration = a * w * w * math.cos(phase) if t < period else 0.0
        ship = _ship(heave, rate, acceleration)
        reference = GENERATOR(ship)
        out = supervisor.reference(t, Measurement(t, measured, pressures, ship), reference, dt)
        wanted.append(reference.leg_lengths)
        given.append(np.array(out.leg_lengths))
        measured = np.array(out.leg_lengths)
    return supervisor, np.array(given), np.array(wanted)


def _kinds(supervisor):
    return [event["kind"] for event in supervisor.pop_events()]


@pytest.mark.parametrize("end", ["long", "short"])
def test_a_sea_into_one_stroke_margin_is_reduced_to_that_margin(end):
    # the reference reaches half-way into the margin at one end only
    peak = LMAX - 0.5 * MARGIN if end == "long" else LMIN + 0.5 * MARGIN
    supervisor, given, wanted = _drive(peak)
    if end == "long":
        assert wanted.max() == pytest.approx(peak, abs=1e-9)
        assert wanted.min() > LMIN + 0.25  # the other end stays far away
    else:
        assert wanted.min() == pytest.approx(peak, abs=1e-9)
        assert wanted.max() < LMAX - 0.25
    kinds = _kinds(supervisor)
    assert "reference_beyond_stroke" in kinds
    assert supervisor.mode == REDUCED
    # kept inside the margin: alpha is found by 30 bisections (2^-30 of a ~0.3 m excursion)
    assert given.max() <= LMAX - MARGIN + 1e-6
    assert given.min() >= LMIN + MARGIN - 1e-6
    # and it compensates as much as the margin allows: the reduced reference touches it
    if end == "long":
        assert given.max() == pytest.approx(LMAX - MARGIN, abs=1e-6)
    else:
        assert given.min() == pytest.approx(LMIN + MARGIN, abs=1e-6)


@pytest.mark.parametrize("end", ["long", "short"])
def test_a_sea_just_outside_the_margin_is_passed_on_untouched(end):
    peak = LMAX - 1.1 * MARGIN if end == "long" else LMIN + 1.1 * MARGIN
    supervisor, given, wanted = _drive(peak)
    assert "reference_beyond_stroke" not in _kinds(supervisor)
    assert supervisor.mode == NORMAL
    np.testing.assert_array_equal(given, wanted)


@pytest.mark.parametrize("end", ["long", "short"])
def test_the_end_stop_guard_closes_a_valve_driving_a_leg_into_either_end(end):
    supervisor = Supervisor(SupervisorParams(), PLATFORM, HydraulicParams.paper())
    mid = 0.5 * (LMIN + LMAX)
    lengths = np.full(6, mid)
    # leg 3 at rest half a guard margin from the end (no speed: the margin is guard_margin)
    lengths[2] = LMAX - 0.5 * GUARD if end == "long" else LMIN + 0.5 * GUARD
    towards = 1.0 if end == "long" else -1.0
    ship = ShipState()
    pressures = np.column_stack([np.full(6, 8e6), np.full(6, 4e6)])
    measurement = Measurement(0.0, lengths, pressures, ship)
    u = np.full(6, 2.0 * towards)
    supervisor.command(0.0, u, measurement)  # first sample: sets the speed estimate's origin
    measurement = Measurement(0.01, lengths, pressures, ship)
    cut = supervisor.command(0.01, u, measurement)
    assert cut[2] == 0.0
    np.testing.assert_array_equal(np.delete(cut, 2), np.delete(u, 2))
    assert "end_stop_guard" in _kinds(supervisor)
    # driven away from the end: untouched
    away = supervisor.command(0.02, -u, Measurement(0.02, lengths, pressures, ship))
    np.testing.assert_array_equal(away, -u)


def test_the_one_check_path_refuses_a_stale_reading_and_takes_a_fresh_one():
    """``quiet_sample`` with a reading's stamp: one older than the stale time is left to
    ``reading`` (which reports it), one on time is taken (a moving ship in mid-stroke, the
    legs on their reference, pressures inside the bounds: nothing to do)."""
    from stewart_pin.simulation.faults import SensorReading

    supervisor = Supervisor(SupervisorParams(), PLATFORM, HydraulicParams.paper())
    mid = _heave_for_leg_length(0.5 * (LMIN + LMAX))
    pressures = np.column_stack([np.full(6, 8e6), np.full(6, 4e6)])
    dt = 0.01
    measured = GENERATOR(_ship(mid)).leg_lengths
    for k in range(300):  # 3 s (past the load baseline's start): the checks' memory set
        t = k * dt
        ship = _ship(mid + 1e-3 * math.sin(t), 1e-3 * math.cos(t), -1e-3 * math.sin(t))
        used = supervisor.reading(t, SensorReading(ship, t))
        measurement = Measurement(t, measured, pressures, used)
        measured = np.array(supervisor.reference(t, measurement, GENERATOR(used), dt).leg_lengths)
    t = 300 * dt
    ship = _ship(mid + 1e-3 * math.sin(t), 1e-3 * math.cos(t), -1e-3 * math.sin(t))
    reference = GENERATOR(ship)
    stale = t - 2.0 * supervisor.stale_time
    assert not supervisor.quiet_sample(t, ship, measured, pressures, math.nan, reference, dt,
                                       stamp=stale)  # fmt: skip
    assert supervisor.quiet_sample(t, ship, measured, pressures, math.nan, reference, dt,
                                   stamp=t - 0.5 * supervisor.stale_time)  # fmt: skip
    assert supervisor.mode == NORMAL and not supervisor.events


def test_a_state_taken_is_a_snapshot_that_the_supervisor_going_on_does_not_change():
    """``get_state()`` gives copies: the guarded legs' set and the events taken before a guard
    cut stay as they were after it (they were the supervisor's live set and list)."""
    supervisor = Supervisor(SupervisorParams(), PLATFORM, HydraulicParams.paper())
    lengths = np.full(6, 0.5 * (LMIN + LMAX))
    lengths[2] = LMAX - 0.5 * GUARD
    ship = ShipState()
    pressures = np.column_stack([np.full(6, 8e6), np.full(6, 4e6)])
    u = np.full(6, 2.0)
    before = supervisor.get_state()
    supervisor.command(0.0, u, Measurement(0.0, lengths, pressures, ship))
    supervisor.command(0.01, u, Measurement(0.01, lengths, pressures, ship))
    after = supervisor.get_state()
    assert after["_guarded"] == {2} and before["_guarded"] == set()
    assert before["events"] == [] and after["events"]
