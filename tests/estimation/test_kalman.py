"""The wave-band Kalman filter against the truth: consistency (NEES), noise, prediction."""

from __future__ import annotations

import numpy as np
import pytest
from estimation_cases import IRREGULAR_SEA
from scipy.stats import chi2

from stewart_pin.errors import EstimatorSpecError
from stewart_pin.estimation import estimator_from_spec, ship_coordinates
from stewart_pin.ship import motion_from_spec, sensor_from_spec
from stewart_pin.simulation.faults import SensorReading

LATENCY = 0.005
RATE = 100.0

SEA = IRREGULAR_SEA


def _sensor(scale: float, seed: int = 2):
    """White noise on every channel (explicit form), ``scale`` times a middle-grade unit's."""
    return sensor_from_spec({
        "sample_rate": RATE, "latency": LATENCY, "seed": seed,
        "angle_noise": scale * 2e-4, "angular_rate_noise": scale * 1e-3,
        "position_noise": scale * 0.01, "velocity_noise": scale * 0.01,
        "acceleration_noise": scale * 0.02, "angular_acceleration_noise": scale * 0.02,
    })  # fmt: skip


def _truth(motion, instants):
    samples = motion.sample(np.asarray(instants))
    return np.stack(
        [samples.coordinates, samples.coordinate_rates, samples.coordinate_accelerations], axis=1
    )  # (n, 3, 6)


def _filtered_errors(motion, sensor, duration=40.0, settle=10.0):
    """Errors (n, 3, 6) of the filter at each sample's own instant and the NEES (n, 6)."""
    estimator = estimator_from_spec({}, sensor.params)
    times = np.arange(0.0, duration, 1.0 / RATE)
    states, stamps = sensor.measure_block(times, motion)
    estimates, covariances = [], []
    for t, state, stamp in zip(times, states, stamps, strict=True):
        estimator.reading(t, SensorReading(state, stamp))
        coordinates, covariance = estimator.coordinates(stamp - LATENCY)
        estimates.append(coordinates)
        covariances.append(covariance)
    keep = times >= settle
    errors = np.array(estimates)[keep] - _truth(motion, stamps[keep] - LATENCY)
    covariances = np.array(covariances)[keep]
    nees = np.einsum("nid,ndij,njd->nd", errors, np.linalg.inv(covariances), errors)
    return errors, nees


@pytest.mark.parametrize(
    "motion", [{"type": "scenario", "name": "roll-sine"}, SEA], ids=["harmonic", "irregular"]
)
def test_estimation_error_agrees_with_the_filters_covariance(motion):
    """NEES of the 3-state (q, q', q'') error per coordinate: a consistent filter gives a mean
    of 3 (the state's dimension). Samples 10 ms apart are correlated, so the mean is held to
    the 95 % band of a single chi-square(3) draw scaled to [0.5, 1.5] x 3 (gross inconsistency,
    an over- or under-confident filter by 2x in variance, falls outside), and the share of
    samples beyond the 95 % point to at most 10 % (5 % expected)."""
    errors, nees = _filtered_errors(motion_from_spec(motion), _sensor(1.0))
    assert np.all(nees.mean(axis=0) > 1.5) and np.all(nees.mean(axis=0) < 4.5), nees.mean(0)
    assert np.all((nees > chi2.ppf(0.95, 3)).mean(axis=0) < 0.10)


def test_the_error_falls_as_the_noise_falls():
    """Ten times less noise: the position and angle errors fall by at least 4x (a linear
    filter's error scales with the noise when the process noise is fixed: between sqrt(10) for
    a random-walk-limited and 10 for a measurement-limited estimate)."""
    motion = motion_from_spec({"type": "scenario", "name": "roll-sine"})
    rms = []
    for scale in (1.0, 0.1):
        errors, _ = _filtered_errors(motion, _sensor(scale), duration=25.0)
        rms.append(np.sqrt(np.mean(errors[:, 0, :] ** 2, axis=0)))
    assert np.all(rms[1] < rms[0] / 4.0), rms


def _error_now(motion, sensor, estimator_spec, times):
    """RMS error per coordinate of the estimate at the controller's instants."""
    estimator = estimator_from_spec(estimator_spec, sensor.params)
    states, stamps = sensor.measure_block(times, motion)
    estimates = [
        ship_coordinates(estimator.reading(t, SensorReading(state, stamp)).ship)[0]
        for t, state, stamp in zip(times, states, stamps, strict=True)
    ]
    raw = [ship_coordinates(state)[0] for state in states]
    truth = _truth(motion, times)[:, 0, :]
    return (np.sqrt(np.mean((np.array(x) - truth) ** 2, axis=0)) for x in (estimates, raw))


def test_prediction_over_the_latency_and_the_sample_hold():
    """100 Hz samples, 5 ms latency, no noise (the issue's orientation case): the reading is
    up to 15 ms old, 0.035 deg RMS in roll on roll-sine. Predicting over that age must cut the
    roll error by at least 10x against the filter without prediction and the raw reading."""
    motion = motion_from_spec({"type": "scenario", "name": "roll-sine"})
    sensor = sensor_from_spec({"sample_rate": RATE, "latency": LATENCY})
    times = np.arange(5.0, 15.0, 1e-3)
    predicted, raw = _error_now(motion, sensor, {}, times)
    held, _ = _error_now(motion, sensor, {"predict": False}, times)
    roll = 3
    assert raw[roll] > np.radians(0.02)
    factor = held[roll] / predicted[roll]
    assert factor > 10.0 and raw[roll] / predicted[roll] > 10.0, (factor, predicted, held, raw)


def test_a_frozen_sensor_holds_the_estimate_and_a_nan_sample_is_kept_out():
    motion = motion_from_spec({"type": "scenario", "name": "roll-sine"})
    sensor = _sensor(1.0)
    estimator = estimator_from_spec({}, sensor.params)
    times = np.arange(0.0, 2.0, 1e-3)
    states, stamps = sensor.measure_block(times, motion)
    for t, state, stamp in zip(times, states, stamps, strict=True):
        estimator.reading(t, SensorReading(state, stamp))
    before = estimator.get_state()
    nan_state = estimator.reading(2.0, SensorReading(states[-1], 2.0, nan=True))
    assert nan_state.nan and estimator.rejected_samples == 1
    after = estimator.get_state()
    for key in before:
        if key != "rejected":
            np.testing.assert_array_equal(before[key], after[key])
    # the same sample under new stamps: a frozen unit; the estimate stops moving
    frozen = [estimator.reading(2.0 + k * 0.01, SensorReading(states[-1], 2.0 + k * 0.01)).ship
              for k in (1, 2, 3)]  # fmt: skip
    assert frozen[1].pose_ship_in_world == frozen[2].pose_ship_in_world


def test_state_round_trip_continues_bit_for_bit():
    motion = motion_from_spec(SEA)
    sensor = sensor_from_spec({"preset": "mru-standard", "seed": 5})
    times = np.arange(0.0, 3.0, 1e-3)
    states, stamps = sensor.measure_block(times, motion)
    a = estimator_from_spec({}, sensor.params)
    for t, state, stamp in zip(times[:1500], states[:1500], stamps[:1500], strict=True):
        a.reading(t, SensorReading(state, stamp))
    b = estimator_from_spec({}, sensor.params)
    b.set_state(a.get_state())
    for t, state, stamp in zip(times[1500:], states[1500:], stamps[1500:], strict=True):
        ea = a.reading(t, SensorReading(state, stamp)).ship
        eb = b.reading(t, SensorReading(state, stamp)).ship
        assert ea.pose_ship_in_world == eb.pose_ship_in_world
        np.testing.assert_array_equal(ea.twist_ship_in_ship.vector, eb.twist_ship_in_ship.vector)


def test_a_perfect_sensor_gets_no_estimator():
    perfect = sensor_from_spec({})
    assert estimator_from_spec({}, perfect.params) is None
    assert estimator_from_spec({"name": "none"}, _sensor(1.0).params) is None
    assert estimator_from_spec({}, _sensor(1.0).params) is not None


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"name": "particle"}, "estimator.name"),
        ({"design_rms_rotation": [0.1, 0.0, 0.1]}, "estimator.design_rms_rotation"),
        ({"design_rms_translation": [1, 1]}, "estimator.design_rms_translation"),
        ({"band_frequency": "-0.1 Hz"}, "estimator.band_frequency"),
        ({"smoothing_frequency": "0.05 Hz"}, "estimator.smoothing_frequency"),
        ({"output_bandwidth": "0.05 Hz"}, "estimator.output_bandwidth"),
        ({"longest_period": "-1 s"}, "estimator.longest_period"),
        ({"longest_period": "2 s"}, "estimator.longest_period"),  # inside the 10 s band
        ({"adapt_time": "-1 s"}, "estimator.adapt_time"),
        ({"adapt_floor": 0.0}, "estimator.adapt_floor"),
        ({"adapt_floor": 1.5}, "estimator.adapt_floor"),
        ({"gain": 3}, "estimator.gain"),
        ({"name": "none", "band_frequency": 0.1}, "estimator"),
    ],
)
def test_bad_estimator_specs_name_the_field(spec, field):
    with pytest.raises(EstimatorSpecError) as caught:
        estimator_from_spec(spec, _sensor(1.0).params)
    assert caught.value.field == field, str(caught.value)


def _outputs(estimator_spec, sensor, motion, times):
    """The readings' coordinates (n, 3, 6) at the controller's instants."""
    estimator = estimator_from_spec(estimator_spec, sensor.params)
    states, stamps = sensor.measure_block(times, motion)
    return np.array([
        ship_coordinates(estimator.reading(t, SensorReading(state, stamp)).ship)
        for t, state, stamp in zip(times, states, stamps, strict=True)
    ])  # fmt: skip


def test_the_output_rates_are_the_derivatives_of_its_pose():
    """mru-standard at 100 Hz read at 1 kHz on roll-sine: the output's rate against the
    central difference of its angles and position, and its acceleration against that of its
    rates. The output stage moves a triple integrator exactly (jerk held per period), so the
    difference is the central difference's own error, ``dt^2 / 6`` times the jerk's change;
    the filter's own estimate (``output_bandwidth = 0``) jumps at every sample by its
    correction, which the difference sees as an impulse in the rates. Bounds: the roll rate
    within a fifth of ``dt / 2`` times the roll acceleration (what a position moved without
    its acceleration term, or a rate half a period late, would be off by; measured 0.035);
    100x less inconsistency than the filter's in both the rates and the accelerations
    (measured: 1e-4 and 2e-3 to 8e-3 of it); and the largest step of the acceleration from
    one 1 ms period to the next a fifth of the filter's: a correction ``da`` reaches the
    stage's jerk as ``3 w_o da``, a ramp over ``1 / (3 w_o)`` = 27 ms at the default 2 Hz, so
    a step of about 1/27 of it per period, plus the jerk fed forward."""
    motion = motion_from_spec({"type": "scenario", "name": "roll-sine"})
    sensor = sensor_from_spec({"preset": "mru-standard", "seed": 3})
    dt = 1e-3
    times = np.arange(0.0, 8.0, dt)
    keep = slice(3000, -1)
    mismatch = []
    for spec in ({}, {"output_bandwidth": 0.0}):
        q = _outputs(spec, sensor, motion, times)
        rate = (q[2:, 0] - q[:-2, 0]) / (2 * dt)
        acceleration = (q[2:, 1] - q[:-2, 1]) / (2 * dt)
        if not spec:  # the stage: exact to the central difference's own dt^2 / 6 j'
            slip = 0.5 * dt * np.sqrt(np.mean(q[3000:, 2, 3] ** 2))
            roll_mismatch = np.sqrt(np.mean((rate - q[1:-1, 1])[keep, 3] ** 2))
            assert roll_mismatch < 0.2 * slip, (roll_mismatch, slip)
        mismatch.append((
            np.sqrt(np.mean((rate - q[1:-1, 1])[keep] ** 2, axis=0)),
            np.sqrt(np.mean((acceleration - q[1:-1, 2])[keep] ** 2, axis=0)),
            np.abs(np.diff(q[3000:, 2], axis=0)).max(axis=0),
        ))  # fmt: skip
    (rate_stage, acc_stage, step_stage), (rate_filter, acc_filter, step_filter) = mismatch
    assert np.all(rate_stage < rate_filter / 100.0), (rate_stage, rate_filter)
    assert np.all(acc_stage < acc_filter / 100.0), (acc_stage, acc_filter)
    assert np.all(step_stage < step_filter / 5.0), (step_stage, step_filter)


def test_the_units_power_up_leaves_no_start_transient_in_the_heave():
    """heave-sine starts at 0.63 m/s with the unit's filter settled on it (the sensor's
    power-up). The estimator that knows it has no 16 s transient to wait for: its heave error
    over 2-20 s stays below the raw unit's (whose 100 s high-pass leads 4 % at 0.5 Hz: about
    6 mm) and below 2 mm RMS (the accelerometer's 0.001 m/s^2 white noise twice integrated
    over the wave band is a fraction of a millimetre; 2 mm leaves room for the filter's
    settling in the first seconds). Measured: 0.9 mm against the unit's 4.9 mm."""
    motion = motion_from_spec({"type": "scenario", "name": "heave-sine"})
    sensor = sensor_from_spec({"preset": "mru-high-grade", "seed": 1})
    times = np.arange(0.0, 20.0, 1.0 / 200.0)
    q = _outputs({}, sensor, motion, times)
    states, _ = sensor.measure_block(times, motion)
    raw = np.array([ship_coordinates(state)[0, 2] for state in states])
    truth = _truth(motion, times)[:, 0, 2]
    keep = times >= 2.0
    error = np.sqrt(np.mean((q[keep, 0, 2] - truth[keep]) ** 2))
    raw_error = np.sqrt(np.mean((raw[keep] - truth[keep]) ** 2))
    assert error < 0.002 and error < raw_error, (error, raw_error)


def test_the_surge_and_sway_levels_follow_the_sea_so_the_units_drift_is_not_motion():
    """roll-sine has no surge or sway, but an MRU's attitude drift leaks g into its horizontal
    accelerations and its own surge/sway swing by 0.1-0.2 m over the run (the leak's change,
    twice integrated through its 100 s high-pass). Both channels carry the leak alike, so only
    the wave model's prior tells it from motion: at the design level (0.5 m RMS) the estimate
    follows most of the swing. Measured from the wave band's accelerations (noise alone here)
    the level falls and the drift is left out: the surge/sway error over 10-30 s at most half
    the design level's (measured: about a fifth; the confidence gate off in both, this is the
    filter's own), and no level leaves ``[adapt_floor^2, 1]`` of the design's. Heave, which
    roll-sine does not have, falls to the floor (its learner reads the accelerometer's noise
    alone: no sea)."""
    motion = motion_from_spec({"type": "scenario", "name": "roll-sine"})
    sensor = sensor_from_spec({"preset": "mru-standard", "seed": 1})
    times = np.arange(0.0, 30.0, 1.0 / 100.0)
    truth = _truth(motion, times)[:, 0, :2]
    keep = times >= 10.0
    errors = {}
    for fixed in (False, True):
        spec = {"gate_time": 0.0, **({"adapt_time": 0.0} if fixed else {})}
        q = _outputs(spec, sensor, motion, times)
        errors[fixed] = np.sqrt(np.mean((q[keep, 0, :2] - truth[keep]) ** 2, axis=0))
    assert np.all(errors[False] < 0.5 * errors[True]), errors
    estimator = estimator_from_spec({}, sensor.params)
    fixed = estimator.get_state()["translation_intensity"]
    states, stamps = sensor.measure_block(times, motion)
    for t, state, stamp in zip(times, states, stamps, strict=True):
        estimator.reading(t, SensorReading(state, stamp))
    ratio = estimator.get_state()["translation_intensity"] / fixed
    assert np.all(ratio[:2, 0] < 0.1) and np.all(ratio[:2, 0] >= 0.05**2 * (1 - 1e-12)), ratio
    assert ratio[2, 0] == pytest.approx(0.05**2, rel=1e-12), ratio  # heave: at the floor
    assert np.array_equal(ratio[:, 1:], np.ones_like(ratio[:, 1:])), ratio  # (other sources)
