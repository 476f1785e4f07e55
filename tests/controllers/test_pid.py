"""PID (Eq. 49) and PID with velocity feedforward, term by term."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from controller_harness import make_measurement
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers import Controller, NonFiniteMeasurementError, PIDController, PIDGains
from stewart_pin.errors import ControllerError, NonFiniteError

ERROR = np.array([1.0, -2.0, 0.5, 0.0, 3.0, -1.5]) * 1e-3
P_L = np.full(6, 12e6)


def test_is_a_controller():
    assert isinstance(PIDController(), Controller)
    assert PIDController().rate == 1000.0


def test_pid_terms(rolling_case, design):
    ship, ref = rolling_case
    gains = PIDGains(kp=100.0, ki=70.0, kd=20.0)
    ctrl = PIDController(gains, design=design)
    dt = 1e-3
    m1 = make_measurement(ship, ref, ERROR, P_L)
    u1 = ctrl.step(m1, ref, dt)
    # first sample: the observer starts at the reference rate, so de/dt = 0
    integral = dt * ERROR
    np.testing.assert_allclose(u1, -(100.0 * ERROR + 70.0 * integral), rtol=1e-12, atol=1e-15)
    m2 = make_measurement(ship, ref, 2 * ERROR, P_L)
    u2 = ctrl.step(m2, ref, dt)
    sig = ctrl.signals()
    e_dot = sig["velocity_estimate"] - ref.leg_rates
    integral = integral + dt * 2 * ERROR
    expected = -(100.0 * 2 * ERROR + 70.0 * integral + 20.0 * e_dot)
    np.testing.assert_allclose(u2, expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sig["integral"], integral)
    # the legs "moved" by ERROR in one sample: the observer sees a rate of that sign
    moved = ERROR != 0.0
    assert np.all(np.sign(e_dot[moved]) == np.sign(ERROR[moved]))


def test_positive_current_extends_a_short_leg(rolling_case):
    ship, ref = rolling_case
    u = PIDController().step(make_measurement(ship, ref, -np.full(6, 1e-3), P_L), ref, 1e-3)
    assert np.all(u > 0.0)


def test_feedforward_is_the_valve_model_inverse(rolling_case, design):
    ship, ref = rolling_case
    ctrl = PIDController(feedforward=True, design=design)
    assert ctrl.name == "pid-ff"
    pressures = np.linspace(5e6, 20e6, 6)
    u = ctrl.step(make_measurement(ship, ref, np.zeros(6), pressures), ref, 1e-3)
    f = np.maximum(design.flow_factor(pressures, ref.leg_rates), design.min_flow_factor)
    u_ff = design.piston_area * ref.leg_rates / (design.flow_coefficient * f)
    np.testing.assert_allclose(u, u_ff, rtol=1e-12)
    # the design model's pressure rate for that current is zero when the leg moves at l_dot_d
    rate = design.pressure_rate(u_ff, ref.leg_rates, np.zeros(6) + pressures) / design.gain
    np.testing.assert_allclose(rate, -design.leakage * pressures, rtol=1e-9, atol=1e-15)


def _u_ff(design, ref, pressures):
    f = np.maximum(design.flow_factor(pressures, ref.leg_rates), design.min_flow_factor)
    return design.piston_area * ref.leg_rates / (design.flow_coefficient * f)


def test_feedforward_pressure_is_low_passed(rolling_case, design):
    """f(p_L) takes the measured p_L through a first-order low-pass (default, 2 s) that starts
    at the first sample; 'measured' takes it raw."""
    ship, ref = rolling_case
    dt = 1e-3
    p0, p1 = np.linspace(5e6, 20e6, 6), np.linspace(15e6, 8e6, 6)
    gains = PIDGains(kp=0.0, ki=0.0, kd=0.0)
    ctrl = PIDController(gains, feedforward=True, design=design)
    assert gains.feedforward_pressure == "filtered"
    ctrl.step(make_measurement(ship, ref, np.zeros(6), p0), ref, dt)
    u = ctrl.step(make_measurement(ship, ref, np.zeros(6), p1), ref, dt)
    p_ff = p0 + (1.0 - np.exp(-dt / gains.feedforward_pressure_time_constant)) * (p1 - p0)
    np.testing.assert_allclose(ctrl.signals()["feedforward_pressure"], p_ff, rtol=1e-12)
    np.testing.assert_allclose(u, _u_ff(design, ref, p_ff), rtol=1e-12)
    raw = PIDController(
        PIDGains(kp=0.0, ki=0.0, kd=0.0, feedforward_pressure="measured"),
        feedforward=True,
        design=design,
    )
    raw.step(make_measurement(ship, ref, np.zeros(6), p0), ref, dt)
    u_raw = raw.step(make_measurement(ship, ref, np.zeros(6), p1), ref, dt)
    np.testing.assert_allclose(u_raw, _u_ff(design, ref, p1), rtol=1e-12)
    ctrl.reset()  # the filter starts again at the next sample
    u = ctrl.step(make_measurement(ship, ref, np.zeros(6), p1), ref, dt)
    np.testing.assert_allclose(u, _u_ff(design, ref, p1), rtol=1e-12)


def test_integral_is_clamped(rolling_case):
    ship, ref = rolling_case
    ctrl = PIDController(PIDGains(kp=0.0, ki=70.0, kd=0.0, anti_windup_current=2.0))
    for _ in range(200):
        u = ctrl.step(make_measurement(ship, ref, np.full(6, 0.2), P_L), ref, 1e-3)
    np.testing.assert_allclose(u, -2.0)


@settings(max_examples=60, deadline=None)
@given(
    error=st.lists(st.floats(-0.2, 0.2), min_size=6, max_size=6),
    pressure=st.floats(-5e6, 28e6),
    feedforward=st.booleans(),
)
def test_commands_stay_within_saturation(rolling_case, error, pressure, feedforward):
    ship, ref = rolling_case
    ctrl = PIDController(PIDGains(kp=1e4, ki=1e3, kd=1.0), feedforward=feedforward)
    for _ in range(3):
        u = ctrl.step(make_measurement(ship, ref, error, np.full(6, pressure)), ref, 1e-3)
        assert np.all(np.abs(u) <= 10.0)


@pytest.mark.parametrize("where", ["leg_lengths", "chamber_pressures"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_measurement_raises(rolling_case, where, bad):
    ship, ref = rolling_case
    ctrl = PIDController(feedforward=True)
    good = make_measurement(ship, ref, ERROR, P_L)
    array = np.array(getattr(good, where), dtype=float)
    array.flat[2] = bad
    with pytest.raises(NonFiniteMeasurementError) as info:
        ctrl.step(dataclasses.replace(good, **{where: array}), ref, 1e-3)
    assert isinstance(info.value, NonFiniteError) and isinstance(info.value, ControllerError)
    # nothing was integrated: the next good step equals a fresh controller's
    np.testing.assert_array_equal(
        ctrl.step(good, ref, 1e-3), PIDController(feedforward=True).step(good, ref, 1e-3)
    )


def test_bad_dt_and_reference_raise(rolling_case):
    ship, ref = rolling_case
    ctrl = PIDController()
    good = make_measurement(ship, ref, ERROR, P_L)
    for dt in (0.0, -1e-3, float("nan")):
        with pytest.raises(ControllerError):
            ctrl.step(good, ref, dt)
    bad_ref = dataclasses.replace(ref, leg_rates=np.full(6, np.nan))
    with pytest.raises(NonFiniteError):
        ctrl.step(good, bad_ref, 1e-3)
