"""The Kalman filter's compiled block (``readings_block``) against its NumPy ``reading`` one
sample at a time: the estimates, the flags and the state after the block.

The bound: the kernel runs the NumPy code's steps with the products summed in another order
(plain loops against BLAS, the rate matrix inverted in closed form against LAPACK's solve),
so each operation differs by an ulp or so (1e-16 relative) and the filter's recursion is
stable (its update contracts an error). Over 3000 samples the estimates and the states agreed
to 1e-14 of each array's largest value (the covariances' 300 and the states' 10 in their own
units included). Bound: 1e-11 of each array's largest value: a thousand times that, and a
million times below any real difference of arithmetic (a wrong gain, a dropped term: 1e-5 and
more).
"""

from __future__ import annotations

import numpy as np
import pytest
from estimation_cases import IRREGULAR_SEA

from stewart_pin.errors import EstimatorSpecError
from stewart_pin.estimation import estimator_from_spec
from stewart_pin.ship import motion_from_spec, sensor_from_spec
from stewart_pin.simulation.faults import SensorReading
from stewart_pin.states import ShipSamples

RTOL = 1e-11

SEA = IRREGULAR_SEA
HARMONIC = {"type": "scenario", "name": "roll-sine"}
# white noise on every channel, 100 Hz, 5 ms latency (the explicit-noise form)
EXPLICIT = {
    "sample_rate": 100.0, "latency": 0.005, "seed": 2, "angle_noise": 2e-4,
    "angular_rate_noise": 1e-3, "position_noise": 0.01, "velocity_noise": 0.01,
    "acceleration_noise": 0.02, "angular_acceleration_noise": 0.02,
}  # fmt: skip


def _readings(motion_spec, sensor_spec, duration=3.0):
    motion, sensor = motion_from_spec(motion_spec), sensor_from_spec(sensor_spec)
    times = np.arange(0.0, duration, 1e-3)
    return sensor, times, sensor.measure_block_arrays(times, motion)


def _with_faults(samples: ShipSamples) -> ShipSamples:
    """A NaN rotation (the estimator's own check), a sample the sensor flags, and a frozen
    stretch (the same values under new stamps) inside the blocks."""
    rotations, positions = samples.rotations.copy(), samples.positions.copy()
    twists, accelerations = samples.twists.copy(), samples.accelerations.copy()
    nan = samples.nan.copy()
    rotations[samples.stamps == samples.stamps[1203], 0, 0] = np.nan  # (every instant of it)
    nan[1650] = True
    for rows in (rotations, positions, twists, accelerations):
        rows[2100:2300] = rows[2100]
    return ShipSamples(rotations, positions, twists, accelerations, samples.stamps, nan)


def _late_faults(samples: ShipSamples, start: int) -> ShipSamples:
    """From sample ``start`` on: a dropout (30 ms of the last reading held, its stamp with it:
    no new message), a NaN rotation (every instant of one stamp), a sample the sensor flags
    and a frozen stretch (200 ms of the same values under new stamps), 0.4 s apart."""
    arrays = [array.copy() for array in samples]
    rotations, nan, stamps = arrays[0], arrays[5], arrays[4]
    for rows in arrays[:5]:
        rows[start : start + 30] = rows[start - 1]
    rotations[stamps == stamps[start + 403], 0, 0] = np.nan
    nan[start + 850] = True
    for rows in arrays[:4]:
        rows[start + 1300 : start + 1500] = rows[start + 1300]
    return ShipSamples(*arrays)


def _per_sample(estimator, times, samples):
    out = []
    for i, t in enumerate(times.tolist()):
        given = SensorReading(samples.state(i), float(samples.stamps[i]), nan=bool(samples.nan[i]))
        out.append(estimator.reading(t, given))
    arrays = [np.array([r.ship.arrays()[k] for r in out]) for k in range(4)]
    return arrays, np.array([r.nan for r in out]), np.array([r.stamp for r in out])


def _close(actual, expected, what):
    """Equal NaN patterns (unset times, a stage never started), the rest within RTOL of the
    array's largest entry."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    assert np.array_equal(np.isnan(actual), np.isnan(expected)), what
    known = ~np.isnan(expected)
    scale = np.abs(expected[known]).max(initial=0.0)
    difference = np.abs(actual[known] - expected[known]).max(initial=0.0)
    assert difference <= RTOL * scale, (what, difference, scale)


@pytest.mark.parametrize(
    "motion, sensor, estimator, duration, gated",
    [
        (HARMONIC, {"preset": "mru-high-grade", "seed": 3}, {}, 3.0, ()),
        (SEA, {"preset": "mru-standard", "seed": 5}, {}, 3.0, ()),
        (SEA, EXPLICIT, {}, 3.0, ()),
        (HARMONIC, EXPLICIT, {"output_bandwidth": "0 Hz"}, 3.0, ()),
        (SEA, {"preset": "mru-high-grade", "seed": 3}, {"predict": False, "adapt_time": "0 s"},
         3.0, ()),
        # the confidence gate judged (after min(10 s, gate_time / 2) of samples) and acting
        # (``gated``: the coordinates whose gain is below 0.9 at the end): on roll-sine heave,
        # which the unit's learned sea judges, pitch and yaw (gains 1 / 1 / 0.04 / 1 / 0.05 /
        # 0.004 at 8 s); without the adaptation surge and sway by the rotations' rule
        (HARMONIC, {"preset": "mru-standard", "seed": 3}, {"gate_time": "4 s"}, 8.0, (2, 4, 5)),
        (SEA, EXPLICIT, {"adapt_time": "0 s", "gate_time": "4 s", "output_bandwidth": "0 Hz"},
         3.0, (0, 1)),
        # the heave bank's weights off the middle centre (its peak measured once a middle
        # period of samples is in: 5.9 s of weight, by 6.6 s with the 30 s memory, for the
        # default 8 models; 4.7 s by 5.1 s for the bank of 4) and a bank of other size and
        # damping
        (SEA, {"preset": "mru-high-grade", "seed": 3}, {}, 14.0, ()),
        (SEA, {"preset": "mru-basic", "seed": 3}, {"heave_bank": 4, "bank_damping": 0.3},
         14.0, ()),
    ],
    ids=["harmonic high-grade", "irregular standard", "irregular explicit",
         "no output stage", "no prediction or adaptation", "gate judged",
         "gate judged, no adaptation or output stage", "heave bank weighed",
         "heave bank of 4"],
)  # fmt: skip
def test_the_compiled_block_gives_the_per_sample_estimates_and_state(
    motion, sensor, estimator, duration, gated
):
    """Blocks of 700, 1300 and the rest of the controller samples (1 kHz) of a sensor's
    readings over ``duration`` [s], with a
    non-finite sample, a flagged one and a frozen stretch inside: the same estimates, flags
    (the raw sample passed on where rejected) and state after each block (the heave sea
    learned and the confidence gate's statistics included)."""
    sensor_model, times, samples = _readings(motion, sensor, duration)
    samples = _with_faults(samples)
    reference = estimator_from_spec(estimator, sensor_model.params)
    compiled = estimator_from_spec(estimator, sensor_model.params)
    start = 0
    for end in (700, 2000, len(times)):
        block = slice(start, end)
        part = ShipSamples(*(array[block] for array in samples))
        estimated, expected_nan = _block_as_per_sample(reference, compiled, times[block], part)
        start = end
    assert compiled.rejected_samples == reference.rejected_samples >= 2
    assert np.all(reference.confidence[list(gated)] < 0.9), reference.confidence
    assert estimated.nan.sum() == 0 and expected_nan.sum() == 0  # (the last block: none)


def _block_as_per_sample(reference, compiled, times, part):
    """One block of readings ``part`` at ``times``: through ``reference`` one sample at a
    time and through ``compiled``'s block, the same flags and stamps exactly, the estimates
    and both estimators' states within the module's bound (:func:`_close`). Returns the
    block's estimates and the per-sample path's flags."""
    expected, expected_nan, expected_stamps = _per_sample(reference, times, part)
    estimated = compiled.readings_block(times, part)
    np.testing.assert_array_equal(estimated.nan, expected_nan)
    np.testing.assert_array_equal(estimated.stamps, expected_stamps)
    for name, actual, wanted in zip(estimated._fields[:4], estimated[:4], expected,
                                    strict=True):  # fmt: skip
        _close(actual, wanted, name)
    state, wanted_state = compiled.get_state(), reference.get_state()
    assert set(state) == set(wanted_state)
    for name, value in wanted_state.items():
        _close(state[name], value, name)
    return estimated, expected_nan


@pytest.mark.parametrize(
    "sensor, estimator",
    [
        ({"preset": "mru-high-grade", "seed": 3}, {"heave_bank": 15}),
        ({"preset": "mru-basic", "seed": 3}, {"heave_bank": 4, "bank_damping": 0.3}),
    ],
    ids=["bank of 15, high-grade", "bank of 4, basic"],
)  # fmt: skip
def test_after_the_bank_has_weighed_the_sea_its_faults_run_compiled_as_per_sample(sensor,
                                                                                 estimator):
    """The irregular sea (Tp 8 s) for 12.5 s: a first block to 9 s, past the bank's first
    weighing (a middle-centre period of samples in: 7.1 s of weight by about 8.1 s for 15
    models, 4.7 s by 5.1 s for 4), where the weights have left the middle centre (asserted: at
    least 0.2 of the weight moved, the weights' total variation from the middle-centred ones;
    measured 0.74 and 0.61, the largest weight on 0.118 and 0.093 Hz against the middle
    0.141 and 0.215); then blocks with a dropout (the held reading, no new stamp), a
    NaN sample, a flagged one and a frozen stretch inside, across block boundaries. Each
    block's estimates, flags and state (the bank's models, weights, peak sums and
    intensities) as the per-sample path's, within the module's bound (1e-11 of each array's
    largest value: not bit for bit, the kernel sums in another order)."""
    sensor_model, times, samples = _readings(SEA, sensor, 12.5)
    samples = _late_faults(samples, 9200)
    reference = estimator_from_spec(estimator, sensor_model.params)
    compiled = estimator_from_spec(estimator, sensor_model.params)
    fresh = estimator_from_spec(estimator, sensor_model.params)
    start = 0
    for end in (9000, 10300, 11000, len(times)):
        block = slice(start, end)
        part = ShipSamples(*(array[block] for array in samples))
        estimated, expected_nan = _block_as_per_sample(reference, compiled, times[block], part)
        if start == 0:  # (the weights moved off the middle centre before any fault)
            moved = compiled.heave_models.weights
            middle = fresh.heave_models.weights
            assert 0.5 * np.abs(moved - middle).sum() > 0.2, (moved, middle)
        start = end
    assert compiled.rejected_samples == reference.rejected_samples >= 2
    assert not np.array_equal(compiled.heave_models.weights, moved)  # (weighed on, through)


def test_a_rejected_sample_goes_on_raw_and_never_enters_the_state():
    """A NaN sample inside a block: flagged, its raw values passed on, and the state after the
    block the same as with the sample left out altogether (it is the only one of its stamp)."""
    sensor, times, samples = _readings(HARMONIC, EXPLICIT, duration=1.0)
    bad = 505  # (100 Hz: the sample shown at 0.500-0.509 s is first used at 0.505)
    stamps = samples.stamps
    same = np.flatnonzero(stamps == stamps[bad])
    rotations = samples.rotations.copy()
    rotations[same, 1, 1] = np.nan
    with_nan = ShipSamples(rotations, *samples[1:])
    left_out = np.ones(len(times), dtype=bool)
    left_out[same] = False
    a = estimator_from_spec({}, sensor.params)
    b = estimator_from_spec({}, sensor.params)
    out = a.readings_block(times, with_nan)
    b.readings_block(times[left_out], ShipSamples(*(x[left_out] for x in samples)))
    assert out.nan[same].all() and out.nan.sum() == len(same)
    assert np.isnan(out.rotations[same, 1, 1]).all()
    assert a.rejected_samples == len(same)
    state_a, state_b = a.get_state(), b.get_state()
    for name in state_a:
        if name != "rejected":
            np.testing.assert_array_equal(state_a[name], state_b[name], err_msg=name)


def test_an_estimator_without_a_block_method_runs_its_readings_one_at_a_time():
    """The base class's default ``readings_block`` (what a plugin estimator gets): the
    per-sample ``reading`` called in order, bit for bit."""
    from stewart_pin.estimation import ShipMotionEstimator

    sensor, times, samples = _readings(HARMONIC, EXPLICIT, duration=0.5)
    inner = estimator_from_spec({}, sensor.params)

    class Plugin(ShipMotionEstimator):
        name = "plugin"

        def reading(self, t, reading):
            return inner.reading(t, reading)

        def reset(self):
            inner.reset()

        def get_state(self):
            return inner.get_state()

        def set_state(self, state):
            inner.set_state(state)

    out = Plugin().readings_block(times, samples)
    expected, nan, _ = _per_sample(estimator_from_spec({}, sensor.params), times, samples)
    for actual, wanted in zip(out[:4], expected, strict=True):
        np.testing.assert_array_equal(actual, wanted)
    np.testing.assert_array_equal(out.nan, nan)


def test_a_controller_too_slow_for_the_output_stage_is_refused_by_the_block_too():
    """Read at 10 Hz (period 0.1 s, the 2 Hz stage wants at most 1/(8 pi 2 Hz) s): the block
    raises the per-sample path's error, naming ``estimator.output_bandwidth`` and the largest
    bandwidth allowed; at 25 Hz (period 0.04 s, 0.04 * 4 pi = 0.503 > 0.5) too, and at
    26 Hz it passes. A block that starts after a first sample (the stage started, its period
    still unchecked) is checked at its first sample."""
    sensor, _, _ = _readings(HARMONIC, EXPLICIT, duration=0.01)
    motion = motion_from_spec(HARMONIC)
    for rate, refused in ((10.0, True), (25.0, True), (26.0, False)):
        times = np.arange(0.0, 1.0, 1.0 / rate)
        samples = sensor.measure_block_arrays(times, motion)
        messages = []
        for split in (len(times), 1):
            estimator = estimator_from_spec({}, sensor.params)
            first = ShipSamples(*(array[:split] for array in samples))
            rest = ShipSamples(*(array[split:] for array in samples))
            if not refused:
                estimator.readings_block(times[:split], first)
                estimator.readings_block(times[split:], rest)
                continue
            with pytest.raises(EstimatorSpecError) as caught:
                estimator.readings_block(times[:split], first)
                estimator.readings_block(times[split:], rest)
            assert caught.value.field == "estimator.output_bandwidth"
            messages.append(str(caught.value))
        if refused:
            reference = estimator_from_spec({}, sensor.params)
            with pytest.raises(EstimatorSpecError) as caught:
                _per_sample(reference, times, samples)
            assert messages == [str(caught.value)] * 2, (messages, str(caught.value))
