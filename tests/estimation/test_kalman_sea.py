"""The estimator learns the sea it is in (heave's peak frequency and level, from the unit's
vertical accelerations) and gates each coordinate by its confidence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from estimation_cases import IRREGULAR_SEA

from stewart_pin.errors import EstimatorSpecError
from stewart_pin.estimation import estimator_from_spec, ship_coordinates
from stewart_pin.ship import motion_from_spec, sensor_from_spec
from stewart_pin.simulation.faults import SensorReading

RATE = 100.0

SEA = IRREGULAR_SEA


def _sensor(scale: float = 1.0, seed: int = 2):
    """White noise on every channel (explicit form), as test_kalman.py's."""
    return sensor_from_spec({
        "sample_rate": RATE, "latency": 0.005, "seed": seed,
        "angle_noise": scale * 2e-4, "angular_rate_noise": scale * 1e-3,
        "position_noise": scale * 0.01, "velocity_noise": scale * 0.01,
        "acceleration_noise": scale * 0.02, "angular_acceleration_noise": scale * 0.02,
    })  # fmt: skip


def _truth(motion, instants):
    samples = motion.sample(np.asarray(instants))
    return np.stack(
        [samples.coordinates, samples.coordinate_rates, samples.coordinate_accelerations], axis=1
    )


def _run(motion, sensor, duration, spec=None):
    """The learned band (n, 2), the gate's gains (n, 6) and the output's coordinates
    (n, 3, 6) at each sample."""
    estimator = estimator_from_spec(spec or {}, sensor.params)
    times = np.arange(0.0, duration, 1.0 / RATE)
    states, stamps = sensor.measure_block(times, motion)
    bands, gains, outputs = [], [], []
    for t, state, stamp in zip(times, states, stamps, strict=True):
        ship = estimator.reading(t, SensorReading(state, stamp)).ship
        bands.append(estimator.sea_band)
        gains.append(estimator.confidence)
        outputs.append(ship_coordinates(ship))
    return times, np.array(bands), np.array(gains), np.array(outputs)


def test_the_learned_band_follows_a_heave_sine_off_the_design_band():
    """A heave sine at 0.07 Hz (14 s), 0.1 m, against the design band's 0.1 Hz (10 s).
    Through any linear filter a sine's derivative has exactly ``w^2`` times its variance, so
    the learner's ``var(y') / var(y)`` is the sine's ``w^2`` but for the accelerometer's noise
    (subtracted; its jerk is as large as the sine's here) and the pull toward the design band
    by a sea the size of the noise in ``y`` (2 % of this one's); its level is the RMS
    (0.0707 m) through the learner's low-pass (gain 1.000 at 0.07 Hz). Over 30-60 s (past the
    first of the 30 s memory) the frequency within 10 % (the variances are windowed over two
    periods: a ripple that partly cancels in the ratio; measured 0.065-0.076 Hz) and the
    level within -25 % / +30 % (the frequency's ripple squared, and the fast memory over half
    a design period reads a part of a period and the larger is taken; measured -16 / +18 %).
    A level computed as ``var(y)^(1/2) / w`` (one power short) would read 0.44 of it."""
    motion = motion_from_spec(
        {"type": "sine", "dof": "z", "amplitude": "0.1 m", "frequency": "0.07 Hz"}
    )
    times, bands, _, _ = _run(motion, _sensor(1.0), 60.0)
    late = times >= 30.0
    assert np.all(np.abs(bands[late, 0] / 0.07 - 1.0) < 0.10), bands[late, 0]
    level = bands[late, 1] / (0.1 / math.sqrt(2.0))
    assert np.all((level > 0.75) & (level < 1.3)), (level.min(), level.max())


def test_the_learned_band_follows_an_irregular_sea_and_its_model_level_with_it():
    """The irregular sea (JONSWAP Tp 8 s, Hs 2 m, closed-form RAO) against the 10 s design
    band: ``(m6 / m4)^(1/2)`` of the heave lies at or above the spectrum's peak (its
    high-frequency side weighs more in the higher moment), so the learned frequency over
    30-60 s lies within [0.9, 1.25] of the 0.125 Hz peak (measured 0.114-0.135) and away from
    the design's 0.1 Hz on average; the level ``m4^(1/2) / w^2`` is the narrow-band relation,
    which under-reads a spread sea: within [0.4, 1.5] of the true heave RMS (measured
    0.54-1.29). The heave model's intensity is that level times ``heave_margin`` (within the
    design's bounds), so it falls well below the 0.5 m design's."""
    motion = motion_from_spec(SEA)
    times, bands, _, _ = _run(motion, _sensor(1.0), 60.0)
    late = times >= 30.0
    peak = 1.0 / 8.0
    assert np.all((bands[late, 0] > 0.9 * peak) & (bands[late, 0] < 1.25 * peak))
    assert abs(bands[late, 0].mean() - peak) < abs(bands[late, 0].mean() - 0.1)
    rms = _truth(motion, times[times >= 10.0])[:, 0, 2].std()
    level = bands[late, 1] / rms
    assert np.all((level > 0.4) & (level < 1.5)), (level.min(), level.max())
    estimator = estimator_from_spec({}, _sensor(1.0).params)
    design = estimator.get_state()["translation_intensity"][2, 0]
    estimator_run = estimator_from_spec({}, _sensor(1.0).params)
    states, stamps = _sensor(1.0).measure_block(times, motion)
    for t, state, stamp in zip(times, states, stamps, strict=True):
        estimator_run.reading(t, SensorReading(state, stamp))
    frequency, learned = estimator_run.sea_band
    ratio = estimator_run.get_state()["translation_intensity"][2, 0] / design
    margin = estimator_run.params.heave_margin
    assert ratio == pytest.approx(min((margin * learned / 0.5) ** 2, 1.0), rel=1e-9)


def test_the_gate_shrinks_a_heave_estimate_that_is_mostly_error_and_leaves_roll_alone():
    """roll-sine has no heave at the ship frame; the mru-standard unit's heave is its drift
    and noise (the estimate's heave error about 5 mm RMS, all of it error). The learner
    measures no sea in the vertical accelerations, so the heave gain falls toward 0 and the
    output's heave error over 20-40 s is at most half the ungated filter's (measured: a
    tenth). Roll, 8 deg against a 0.004 deg error, is well observed: its gain stays exactly 1
    (the gain is capped at 1, so nothing rescales a good estimate) and the roll output is the
    ungated one to rounding."""
    motion = motion_from_spec({"type": "scenario", "name": "roll-sine"})
    sensor = sensor_from_spec({"preset": "mru-standard", "seed": 1})
    times, _, gains, gated = _run(motion, sensor, 40.0)
    _, _, _, plain = _run(motion, sensor, 40.0, {"gate_time": 0.0})
    late = times >= 20.0
    truth = _truth(motion, times[late])[:, 0, :]
    error = {
        name: np.sqrt(np.mean((q[late, 0] - truth) ** 2, axis=0))
        for name, q in (("gated", gated), ("plain", plain))
    }
    assert gains[-1, 2] < 0.2, gains[-1]
    assert error["gated"][2] < 0.5 * error["plain"][2], error
    assert np.all(gains[:, 3] == 1.0), gains[:, 3].min()
    np.testing.assert_allclose(gated[late, :, 3], plain[late, :, 3], rtol=0, atol=1e-12)


def test_the_gate_leaves_a_real_sea_heave_alone():
    """The irregular sea heaves 0.14 m RMS against a filter error of millimetres: the heave
    gain stays above 0.95 throughout (measured: 0.993 at the least)."""
    times, _, gains, _ = _run(motion_from_spec(SEA), _sensor(1.0), 40.0)
    assert np.all(gains[:, 2] > 0.95), gains[:, 2].min()


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"heave_margin": 0.5}, "estimator.heave_margin"),
        ({"gate_time": "-1 s"}, "estimator.gate_time"),
    ],
)
def test_bad_new_fields_name_themselves(spec, field):
    with pytest.raises(EstimatorSpecError) as caught:
        estimator_from_spec(spec, _sensor(1.0).params)
    assert caught.value.field == field, str(caught.value)


def test_a_controller_too_slow_for_the_output_stage_is_refused_naming_the_field():
    """The stage at 2 Hz moves exactly only when ``period 2 pi 2 Hz <= 0.5``, a controller of
    at least 25 Hz; read at 10 Hz (period 0.1 s) the first period says so: the error names
    ``estimator.output_bandwidth`` and the largest bandwidth allowed (0.796 Hz). With the
    stage off (0) the same readings pass."""
    motion = motion_from_spec({"type": "scenario", "name": "roll-sine"})
    sensor = _sensor(1.0)
    times = np.arange(0.0, 1.0, 0.1)
    states, stamps = sensor.measure_block(times, motion)
    estimator = estimator_from_spec({}, sensor.params)
    with pytest.raises(EstimatorSpecError) as caught:
        for t, state, stamp in zip(times, states, stamps, strict=True):
            estimator.reading(t, SensorReading(state, stamp))
    assert caught.value.field == "estimator.output_bandwidth"
    assert "0.7958" in str(caught.value), str(caught.value)
    off = estimator_from_spec({"output_bandwidth": 0.0}, sensor.params)
    for t, state, stamp in zip(times, states, stamps, strict=True):
        off.reading(t, SensorReading(state, stamp))
