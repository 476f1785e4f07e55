"""Recorded CSV motion and the motion-sensor model."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_pin.errors import RecordedMotionError, ShipMotionError
from stewart_pin.ship import (
    MotionSensor,
    RecordedMotion,
    SineComponent,
    SineMotion,
    motion_from_spec,
    paper_scenario,
    read_motion_csv,
    sensor_from_spec,
    write_motion_csv,
)

DEG = np.pi / 180.0


def _truth():
    return SineMotion(
        [
            SineComponent("x", 0.3, 0.11),
            SineComponent("z", 0.2, 0.5),
            SineComponent("roll", 8 * DEG, 0.1),
            SineComponent("pitch", 3 * DEG, 0.13, 0.5),
            SineComponent("yaw", 5 * DEG, 0.05, 1.0),
        ]
    )


@pytest.fixture
def record(tmp_path):
    truth = _truth()
    t = np.arange(0.0, 30.0 + 1e-9, 0.05)
    q = truth.coordinates(t)[0]
    path = write_motion_csv(tmp_path / "motion.csv", t + 100.0, q, comment="test\nrecord")
    return path, truth, t, q


@pytest.mark.parametrize("angles", ["deg", "rad"])
def test_csv_round_trip(tmp_path, angles):
    t = np.linspace(0.0, 5.0, 11)
    q = np.random.default_rng(0).normal(size=(11, 6))
    path = write_motion_csv(tmp_path / "m.csv", t, q, angles=angles)
    t2, q2 = read_motion_csv(path)
    np.testing.assert_array_equal(t2, t)
    np.testing.assert_allclose(q2, q, rtol=1e-14, atol=1e-15)
    header = [line for line in path.read_text().splitlines() if not line.startswith("#")][0]
    assert header == f"time_s,x_m,y_m,z_m,roll_{angles},pitch_{angles},yaw_{angles}"


def test_recorded_motion_reproduces_samples_and_derivatives(record):
    path, truth, t, q = record
    m = RecordedMotion.from_csv(path)
    assert m.time_range == pytest.approx((0.0, 30.0))
    q_back, qd, qdd = m.coordinates(t)
    np.testing.assert_allclose(q_back, q, atol=1e-12)  # through every sample
    inner = (t > 1.0) & (t < 29.0)
    _, qd_true, qdd_true = truth.coordinates(t)
    np.testing.assert_allclose(qd[inner], qd_true[inner], atol=2e-5)
    # cubic spline: O(h^2) error in the second derivative, ~(w h)^2 / 12 of w^2 A
    np.testing.assert_allclose(qdd[inner], qdd_true[inner], atol=5e-3)
    # state between samples is smooth and self-consistent
    s = m.state(12.345)
    ref = truth.state(12.345)
    assert s.pose_ship_in_world.isApprox(ref.pose_ship_in_world, 1e-6)


def test_recorded_spec_and_extrapolation(record):
    path = record[0]
    m = motion_from_spec({"type": "recorded", "path": str(path)})
    assert motion_from_spec(m.to_spec()).to_spec() == m.to_spec()
    with pytest.raises(ShipMotionError, match="outside the record"):
        m.state(31.0)
    held = motion_from_spec({"type": "recorded", "path": str(path), "extrapolate": "hold"})
    late = held.state(40.0)
    assert late.pose_ship_in_world.isApprox(held.state(30.0).pose_ship_in_world, 1e-12)
    assert np.all(late.twist_ship_in_ship.vector == 0.0)
    shifted = motion_from_spec({"type": "recorded", "path": str(path), "time_shift": 110.0})
    assert shifted.state(0.0).pose_ship_in_world.isApprox(m.state(10.0).pose_ship_in_world)


def test_yaw_is_unwrapped(tmp_path):
    t = np.arange(6.0)
    yaw = np.deg2rad([356.0, 358.0, 0.0, 2.0, 4.0, 6.0])
    q = np.zeros((6, 6))
    q[:, 5] = yaw
    m = RecordedMotion.from_csv(write_motion_csv(tmp_path / "y.csv", t, q))
    rates = m.coordinates(np.linspace(0.0, 5.0, 21))[1][:, 5]
    np.testing.assert_allclose(rates, 2.0 * DEG, rtol=1e-6)


GOOD_HEADER = "time_s,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg"


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("", ["no header"]),
        ("time_s,x_m,y_m,z_m,roll_deg,pitch_deg\n0,0,0,0,0,0\n1,0,0,0,0,0", [":1:", "yaw_deg"]),
        ("t,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg\n0,0,0,0,0,0,0", ["time_s"]),
        (
            f"{GOOD_HEADER}\n0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n1,0,0,0,0,0,0",
            [":4:", "time_s", "increas"],
        ),
        (f"# comment\n{GOOD_HEADER}\n0,0,0,0,0,0,0\n1,0,0,nan,0,0,0", [":4:", "z_m", "non-finite"]),
        (f"{GOOD_HEADER}\n0,0,0,0,0,0,0\n1,0,0,0,abc,0,0", [":3:", "roll_deg", "not a number"]),
        (f"{GOOD_HEADER}\n0,0,0,0,0,0,0\n1,0,0,0,0,0", [":3:", "fields"]),
        (f"{GOOD_HEADER}\n0,0,0,0,0,0,0", ["at least 2"]),
        (f"{GOOD_HEADER},roll_rad\n0,0,0,0,0,0,0,0\n1,0,0,0,0,0,0,0", ["both"]),
        (f"{GOOD_HEADER},x_m\n0,0,0,0,0,0,0,0\n1,0,0,0,0,0,0,0", ["twice"]),
    ],
)
def test_malformed_csv_raises(tmp_path, text, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(RecordedMotionError) as info:
        read_motion_csv(path)
    for word in words:
        assert word in str(info.value)
    assert str(path) in str(info.value) or "no header" in str(info.value)


def test_missing_csv_is_a_recorded_motion_error(tmp_path):
    with pytest.raises(RecordedMotionError, match="cannot read"):
        motion_from_spec({"type": "recorded", "path": str(tmp_path / "absent.csv")})


def test_extra_columns_and_rad_units_are_accepted(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text(
        "yaw_rad,time_s,x_m,y_m,z_m,roll_rad,pitch_rad,heading_note\n"
        "0.1,0,0,0,0,0.2,0,a\n0.1,1,0,0,0,0.2,0,b\n"
    )
    _, q = read_motion_csv(path)
    np.testing.assert_allclose(q[0], [0, 0, 0, 0.2, 0, 0.1])


# ---------------------------------------------------------------------------- sensor
def test_default_sensor_is_perfect():
    m = paper_scenario("roll-sine")
    sensor = MotionSensor()
    assert sensor.is_perfect
    for t in (0.0, 1.3, 7.7):
        a, b = sensor.measure(t, m), m.state(t)
        assert a.pose_ship_in_world == b.pose_ship_in_world
        assert np.array_equal(a.twist_ship_in_ship.vector, b.twist_ship_in_ship.vector)


def test_latency_shifts_and_sampling_holds():
    m = _truth()
    sensor = MotionSensor(latency=0.05)
    for t in (1.0, 2.5, 9.0):
        assert sensor.measure(t, m).pose_ship_in_world.isApprox(
            m.state(t - 0.05).pose_ship_in_world, 1e-14
        )
    held = MotionSensor(sample_rate=10.0, latency=0.02)
    a, b = held.measure(1.21, m), held.measure(1.29, m)
    assert a.pose_ship_in_world == b.pose_ship_in_world
    assert a.pose_ship_in_world.isApprox(m.state(1.2 - 0.02).pose_ship_in_world, 1e-14)
    assert not held.measure(1.31, m).pose_ship_in_world.isApprox(a.pose_ship_in_world, 1e-9)


def test_noisy_sensor_is_deterministic_for_a_seed():
    m = _truth()
    sensor = MotionSensor(
        position_noise=0.01, angle_noise=0.001, angular_rate_noise=0.002, sample_rate=100.0, seed=7
    )
    times = np.linspace(0.0, 5.0, 50)
    first = [sensor.measure(t, m).pose_ship_in_world.homogeneous for t in times]
    again = [sensor.measure(t, m).pose_ship_in_world.homogeneous for t in times[::-1]][::-1]
    np.testing.assert_array_equal(first, again)
    other = MotionSensor(position_noise=0.01, sample_rate=100.0, seed=8)
    assert not np.allclose(
        other.measure(1.0, m).pose_ship_in_world.translation,
        sensor.measure(1.0, m).pose_ship_in_world.translation,
    )


@pytest.mark.parametrize("rate", [0.0, 200.0])
def test_a_block_of_readings_equals_one_reading_at_a_time(rate):
    m = _truth()
    sensor = MotionSensor(
        position_noise=0.01, angle_noise=0.001, velocity_noise=0.003, latency=0.002,
        sample_rate=rate, seed=3,
    )  # fmt: skip
    times = np.arange(400) * 1e-3 + 0.5
    states, stamps = sensor.measure_block(times, m)
    for t, state, stamp in zip(times, states, stamps, strict=True):
        one = sensor.measure(t, m)
        assert stamp == sensor.sample_instant(t)[0]
        # 1e-12: the true motion sampled in one call or many (rounding of the sums)
        np.testing.assert_allclose(
            state.pose_ship_in_world.homogeneous, one.pose_ship_in_world.homogeneous, atol=1e-12
        )
        np.testing.assert_allclose(
            state.twist_ship_in_ship.vector, one.twist_ship_in_ship.vector, atol=1e-12
        )
        np.testing.assert_allclose(
            state.acceleration_ship_in_ship.vector,
            one.acceleration_ship_in_ship.vector,
            atol=1e-12,
        )
    if rate:  # a sample is shown for 5 ms: its readings are one state
        assert len({id(state) for state in states}) == 80


def test_noise_and_bias_statistics():
    m = paper_scenario("heave-sine")
    bias = (0.001, -0.002, 0.003)
    sensor = MotionSensor(
        position_noise=0.004, position_bias=bias, angular_rate_noise=0.01, sample_rate=200.0, seed=3
    )
    times = np.arange(4000) / 200.0
    err = np.array(
        [
            sensor.measure(t, m).pose_ship_in_world.translation
            - m.state(t).pose_ship_in_world.translation
            for t in times
        ]
    )
    np.testing.assert_allclose(err.mean(axis=0), bias, atol=4 * 0.004 / np.sqrt(4000))
    np.testing.assert_allclose(err.std(axis=0), 0.004, rtol=0.05)
    rate_err = np.array(
        [
            sensor.measure(t, m).twist_ship_in_ship.angular - m.state(t).twist_ship_in_ship.angular
            for t in times[:1000]
        ]
    )
    np.testing.assert_allclose(rate_err.std(axis=0), 0.01, rtol=0.1)
    # independent axes
    assert abs(np.corrcoef(err[:, 0], err[:, 1])[0, 1]) < 0.1


def test_sensor_spec_round_trip_and_errors():
    spec = {
        "position_noise": "1 mm",
        "angle_noise": "0.01 deg",
        "latency": "5 ms",
        "sample_rate": "100 Hz",
        "seed": 4,
        "angle_bias": ["0.1 deg", 0, 0],
    }
    sensor = sensor_from_spec(spec)
    assert sensor.position_noise == pytest.approx(1e-3)
    assert sensor.latency == pytest.approx(5e-3)
    assert sensor.angle_bias[0] == pytest.approx(0.1 * DEG)
    assert sensor_from_spec(sensor.to_spec()) == sensor
    assert MotionSensor.from_spec(None).is_perfect
    with pytest.raises(ShipMotionError, match="sensor.noise"):
        sensor_from_spec({"noise": 1})
    with pytest.raises(ShipMotionError, match="sensor.latency"):
        sensor_from_spec({"latency": "-1 s"})
    with pytest.raises(ShipMotionError, match="sensor.sample_rate"):
        sensor_from_spec({"sample_rate": "10 m"})
