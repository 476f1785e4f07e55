"""The motion reference unit model: its heave filter, drifts, quantisation, presets, spec."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stewart_pin.errors import ParameterError, SensorSpecError, ShipMotionError
from stewart_pin.ship import (
    SENSOR_PRESETS,
    MotionSensorParams,
    motion_from_spec,
    sensor_from_spec,
)

DEG = math.pi / 180.0


def _fit(times, values, omega):
    """Least-squares amplitude and phase [rad] of ``values`` at ``omega`` (with an offset)."""
    basis = np.stack([np.sin(omega * times), np.cos(omega * times), np.ones_like(times)], 1)
    s, c, _ = np.linalg.lstsq(basis, values, rcond=None)[0]
    return math.hypot(s, c), math.atan2(c, s)


@pytest.mark.parametrize("period", [8.0, 30.0])
def test_the_units_heave_is_the_third_order_high_pass_of_the_true_heave(period):
    """A heave sine through the unit (no noise): amplitude and phase of its heave against
    ``s^3 / D(s)``, D the third-order Butterworth of the 100 s corner. The discretisation is
    exact for an input linear between 50 ms samples; the truth is a sine, so the residue is of
    order (w dt)^2 / 12 < 1.3e-4 relative: the bounds 1e-3 (gain) and 1e-3 rad (phase)."""
    omega = 2 * math.pi / period
    motion = motion_from_spec({"type": "sine", "dof": "z", "amplitude": 0.5,
                               "frequency": 1.0 / period})  # fmt: skip
    sensor = sensor_from_spec({"heave_filter_period": 100.0, "sample_rate": 20.0})
    times = np.arange(0.0, 400.0, 0.05)
    states, stamps = sensor.measure_block(times, motion)
    heave = np.array([s.pose_ship_in_world.translation[2] for s in states])
    keep = times > 200.0  # the start transient (time constant ~ 100 s / 2 pi) gone
    amplitude, phase = _fit(stamps[keep], heave[keep], omega)
    x = 1j * period ** -1 * 100.0
    response = x**3 / (x**3 + 2 * x**2 + 2 * x + 1)
    assert amplitude / 0.5 == pytest.approx(abs(response), rel=1e-3)
    assert phase == pytest.approx(np.angle(response), abs=1e-3)
    assert np.angle(response) > 0.0  # a phase lead: the real-time heave's known error


def test_a_constant_accelerometer_bias_leaves_no_heave_offset():
    """``s / D(s)`` has no DC gain: 0.01 m/s^2 of bias settles to no heave (bound 1 mm after
    ten corner periods' worth of transient, against 0.01 / w_c^2 = 2.5 m for a second-order
    filter)."""
    motion = motion_from_spec({"type": "rest"})
    sensor = sensor_from_spec({"heave_filter_period": 100.0, "sample_rate": 2.0,
                               "acceleration_bias": [0.0, 0.0, 0.01]})  # fmt: skip
    states, _ = sensor.measure_block(np.arange(0.0, 1000.0, 0.5), motion)
    assert abs(states[-1].pose_ship_in_world.translation[2]) < 1e-3


def test_bias_drift_has_its_stated_stationary_spread_and_correlation_time():
    """The Gauss-Markov drift of the angles: over 20 correlation times of 2 s, its sample
    standard deviation is the stated 0.01 deg to within 25 % (about 20 independent values per
    axis, three axes), and the lag-one-tau autocorrelation near exp(-1) (within 0.2)."""
    motion = motion_from_spec({"type": "rest"})
    sensor = sensor_from_spec({"angle_bias_instability": "0.01 deg", "bias_correlation_time": 2.0,
                               "sample_rate": 20.0, "seed": 4})  # fmt: skip
    times = np.arange(0.0, 40.0, 0.05)
    states, _ = sensor.measure_block(times, motion)
    from stewart_pin.states import rpy_from_rotation

    rpy = np.array([rpy_from_rotation(s.pose_ship_in_world.rotation) for s in states])
    assert np.std(rpy) == pytest.approx(0.01 * DEG, rel=0.25)
    lag = int(2.0 / 0.05)
    corr = np.mean([np.corrcoef(rpy[:-lag, k], rpy[lag:, k])[0, 1] for k in range(3)])
    assert corr == pytest.approx(math.exp(-1.0), abs=0.2)


def test_outputs_are_quantised_to_the_stated_resolution():
    motion = motion_from_spec({"type": "scenario", "name": "roll-sine"})
    sensor = sensor_from_spec({"angle_resolution": "0.01 deg", "position_resolution": "1 cm",
                               "sample_rate": 100.0, "angle_noise": "0.003 deg"})  # fmt: skip
    states, _ = sensor.measure_block(np.arange(0.0, 5.0, 0.01), motion)
    from stewart_pin.states import rpy_from_rotation

    roll = np.array([rpy_from_rotation(s.pose_ship_in_world.rotation)[0] for s in states])
    steps = roll / (0.01 * DEG)
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)


def test_the_unit_continues_bit_for_bit_from_its_state():
    motion = motion_from_spec({"type": "scenario", "name": "heave-spectrum"})
    times = np.arange(0.0, 4.0, 1e-3)
    whole = sensor_from_spec({"preset": "mru-high-grade", "seed": 3})
    expected, _ = whole.measure_block(times, motion)
    first = sensor_from_spec({"preset": "mru-high-grade", "seed": 3})
    first.measure_block(times[:2000], motion)
    second = sensor_from_spec({"preset": "mru-high-grade", "seed": 3})
    second.set_state(first.get_state())
    rest, _ = second.measure_block(times[2000:], motion)
    for a, b in zip(expected[2000:], rest, strict=True):
        assert a.pose_ship_in_world == b.pose_ship_in_world
        np.testing.assert_array_equal(
            a.acceleration_ship_in_ship.vector, b.acceleration_ship_in_ship.vector
        )


def test_a_unit_reread_out_of_order_gives_the_same_samples():
    motion = motion_from_spec({"type": "scenario", "name": "roll-sine"})
    sensor = sensor_from_spec({"preset": "mru-standard", "seed": 1})
    times = np.arange(0.0, 2.0, 0.01)
    forward = [sensor.measure(t, motion).pose_ship_in_world.homogeneous for t in times]
    again = sensor_from_spec({"preset": "mru-standard", "seed": 1})
    backward = [again.measure(t, motion).pose_ship_in_world.homogeneous for t in times[::-1]]
    np.testing.assert_array_equal(forward, backward[::-1])


@pytest.mark.parametrize("name", sorted(SENSOR_PRESETS))
def test_presets_read_and_round_trip_through_toml(name):
    params = MotionSensorParams.from_dict({"preset": name, "seed": 2})
    assert not params.is_perfect and params.has_dynamics
    assert MotionSensorParams.from_dict(params.to_dict()) == params
    overridden = MotionSensorParams.from_dict({"preset": name, "latency": "20 ms"})
    assert overridden.latency == pytest.approx(0.02)
    assert overridden.angle_noise == params.angle_noise


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"angle_noise": "-0.01 deg"}, "sensor.angle_noise"),
        ({"preset": "mru-ultra"}, "sensor.preset"),
        ({"heave_filter_period": "100 s"}, "sensor.heave_filter_period"),
        ({"position_bias": [0, 0]}, "sensor.position_bias"),
        ({"bias_correlation_time": 0}, "sensor.bias_correlation_time"),
        ({"angular_acceleration": "guessed"}, "sensor.angular_acceleration"),
        ({"seed": 1.5}, "sensor.seed"),
    ],
)
def test_bad_sensor_specs_name_the_field(spec, field):
    with pytest.raises(SensorSpecError) as caught:
        sensor_from_spec(spec)
    assert caught.value.field == field, str(caught.value)
    assert isinstance(caught.value, ShipMotionError) and isinstance(caught.value, ParameterError)
