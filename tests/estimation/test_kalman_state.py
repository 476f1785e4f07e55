"""The Kalman estimator's saved state is checked before any of it is restored (a checkpoint
holds it): names, shapes, finite states, symmetric covariances."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_pin.errors import EstimatorSpecError
from stewart_pin.estimation import estimator_from_spec
from stewart_pin.ship import sensor_params_from_spec


@pytest.fixture
def estimator():
    return estimator_from_spec({}, sensor_params_from_spec({"preset": "mru-standard"}))


@pytest.mark.parametrize(
    "change, field",
    [
        (lambda s: s.pop("times"), "estimator"),
        (lambda s: s.update(extra=np.zeros(1)), "estimator"),
        (lambda s: s.update(times=np.zeros(3)), "estimator.times"),
        (lambda s: s["rotation_state"].__setitem__((0,) * s["rotation_state"].ndim, np.nan),
         "estimator.rotation_state"),
        (lambda s: s.update(translation_covariance=s["translation_covariance"]
                            + np.triu(np.ones_like(s["translation_covariance"]), 1)),
         "estimator.translation_covariance"),
        (lambda s: s.update(rejected=np.array([-1])), "estimator.rejected"),
        # the output stage started (a finite time) with no output: NaN would reach the valves
        (lambda s: s.update(output_time=np.array([1.0])), "estimator.output"),
        (lambda s: s["wave_level"].__setitem__((0, 0), -1.0), "estimator.wave_level"),
        (lambda s: s["heave_sea"].__setitem__(2, -1.0), "estimator.heave_sea"),
        (lambda s: s["heave_sea"].__setitem__(12, 0.0), "estimator.heave_sea"),  # (a frequency)
        (lambda s: s["gate"].__setitem__((3, 2), 1.5), "estimator.gate"),  # (a gain above 1)
        (lambda s: s.update(gate=np.zeros((3, 6))), "estimator.gate"),
        # the heave bank's fields
        (lambda s: s.update(heave_bank_state=s["heave_bank_state"][:-1]),
         "estimator.heave_bank_state"),
        (lambda s: s["heave_bank_state"].__setitem__((0, 0), np.inf),
         "estimator.heave_bank_state"),
        (lambda s: s.update(heave_bank_covariance=s["heave_bank_covariance"]
                            + np.triu(np.ones_like(s["heave_bank_covariance"][0]), 1)),
         "estimator.heave_bank_covariance"),
        (lambda s: s["heave_bank_peak"].__setitem__(5, -1.0), "estimator.heave_bank_peak"),
        (lambda s: s["heave_bank_peak"].__setitem__(7, 0.0), "estimator.heave_bank_peak"),
        (lambda s: s["heave_bank_peak"].__setitem__(8, s["heave_bank_peak"][8] + 0.1),
         "estimator.heave_bank_peak"),  # (weights not summing to 1)
        (lambda s: s.update(heave_bank_intensity=s["heave_bank_intensity"][:, :1]),
         "estimator.heave_bank_intensity"),
        (lambda s: s["heave_bank_intensity"].__setitem__((3, 0), np.nan),
         "estimator.heave_bank_intensity"),
        (lambda s: s["heave_bank_intensity"].__setitem__((3, 0), 0.0),
         "estimator.heave_bank_intensity"),  # (a model without process noise)
    ],
)  # fmt: skip
def test_a_bad_state_is_refused_naming_its_field_and_nothing_changes(estimator, change, field):
    good = estimator.get_state()
    bad = {k: v.copy() for k, v in good.items()}
    change(bad)
    with pytest.raises(EstimatorSpecError) as info:
        estimator.set_state(bad)
    assert info.value.field == field
    after = estimator.get_state()
    assert all(np.array_equal(after[k], good[k], equal_nan=True) for k in good)


def test_a_sample_stamped_before_the_last_one_never_moves_the_filter_backward(estimator):
    """A latency spike delivers a sample older than the last one: the filter keeps its state
    (a prediction over a negative interval would make its covariance indefinite)."""
    from stewart_pin.ship import motion_from_spec
    from stewart_pin.simulation.faults import SensorReading

    motion = motion_from_spec({"type": "scenario", "name": "roll-sine"})
    for k in range(1, 401):  # 2 s at 200 Hz
        t = k / 200.0
        estimator.reading(t, SensorReading(motion.state(t), t))
    before = estimator.get_state()
    estimator.reading(2.005, SensorReading(motion.state(1.5), 1.5))  # stamped 0.5 s back
    after = estimator.get_state()
    for name in ("translation_state", "translation_covariance", "rotation_covariance"):
        assert np.array_equal(after[name], before[name]), name
    for name in ("translation_covariance", "rotation_covariance"):
        p = after[name].reshape(-1, *after[name].shape[-2:])
        assert min(np.linalg.eigvalsh(m).min() for m in p) > 0.0


def test_a_state_without_the_heave_bank_is_refused_saying_how_to_restore_it(estimator):
    """A state of an estimator without the bank (an older version's checkpoint) is refused,
    the message saying that ``heave_bank = 0`` restores it; with that setting it is taken."""
    single = estimator_from_spec({"heave_bank": 0},
                                 sensor_params_from_spec({"preset": "mru-standard"}))  # fmt: skip
    old = single.get_state()
    with pytest.raises(EstimatorSpecError, match="heave_bank = 0") as info:
        estimator.set_state(old)
    assert info.value.field == "estimator"
    again = estimator_from_spec({"heave_bank": 0},
                                sensor_params_from_spec({"preset": "mru-standard"}))  # fmt: skip
    again.set_state(old)


def test_a_bank_of_one_model_is_refused_naming_the_field():
    from stewart_pin.errors import ParameterError

    with pytest.raises(ParameterError) as info:
        estimator_from_spec({"heave_bank": 1}, sensor_params_from_spec({"preset": "mru-standard"}))
    assert "heave_bank" in str(info.value.field) or "heave_bank" in str(info.value)


def _mid_run(duration: float = 12.0):
    """An estimator (the high-grade unit, the heave bank) after ``duration`` [s] of the
    irregular test sea at 1 kHz (a compiled block), and the rest of the readings (the next
    0.05 s: 10 more samples of the unit's 200 Hz) with their times."""
    from estimation_cases import IRREGULAR_SEA

    from stewart_pin.ship import motion_from_spec, sensor_from_spec
    from stewart_pin.states import ShipSamples

    motion = motion_from_spec(IRREGULAR_SEA)
    sensor = sensor_from_spec({"preset": "mru-high-grade", "seed": 3})
    times = np.arange(0.0, duration + 0.05, 1e-3)
    samples = sensor.measure_block_arrays(times, motion)
    split = int(round(duration * 1e3))
    estimator = estimator_from_spec({}, sensor.params)
    estimator.readings_block(times[:split], ShipSamples(*(a[:split] for a in samples)))
    return estimator, sensor, times[split:], ShipSamples(*(a[split:] for a in samples))


def test_a_restored_estimator_predicts_the_heave_covariance_of_the_uninterrupted_one():
    """The heave bank's models' noise intensities follow the learned sea's level; an
    estimator restored mid-run must predict with them, not with the design level, until its
    next sample sets them again. ``coordinates(t)`` moves every model's covariance over
    ``t - tau`` with those intensities: its mean and covariance bit for bit equal to the
    uninterrupted estimator's (the same arithmetic on the same arrays), 2 ms after the last
    sample (before the next update) and after each of the next ten samples. Not vacuous:
    the learned level here is below the design's (asserted), so the design intensities would
    give another covariance."""
    from stewart_pin.simulation.faults import SensorReading

    whole, sensor, times, rest = _mid_run()
    state = whole.get_state()
    scale = state["translation_intensity"][2, 0] / estimator_from_spec(
        {}, sensor.params).get_state()["translation_intensity"][2, 0]  # fmt: skip
    assert scale < 0.5, scale  # (the learned heave level off the design's)
    restored = estimator_from_spec({}, sensor.params)
    restored.set_state(state)
    t_last = float(state["times"][0])
    for t in (t_last + 0.002, t_last + 0.01):
        (a, pa), (b, pb) = whole.coordinates(t), restored.coordinates(t)
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(pa, pb)
    for i, t in enumerate(times.tolist()):
        reading = SensorReading(rest.state(i), float(rest.stamps[i]))
        np.testing.assert_array_equal(whole.reading(t, reading).ship.arrays()[1],
                                      restored.reading(t, reading).ship.arrays()[1])
        for at in (t, t + 0.003):
            (a, pa), (b, pb) = whole.coordinates(at), restored.coordinates(at)
            np.testing.assert_array_equal(a, b)
            np.testing.assert_array_equal(pa, pb)
    for name, value in whole.get_state().items():
        np.testing.assert_array_equal(restored.get_state()[name], value, err_msg=name)


def test_a_state_saved_without_the_bank_intensities_is_restored_with_the_ones_it_had():
    """A state of the version before the bank's intensities were saved (the field missing,
    all else there) is taken with them derived from the saved heave level (the documented
    default of ``set_state``): they are what the bank's last sample set, so the restored
    estimator's ``coordinates(t)`` and its saved intensities equal the uninterrupted one's bit
    for bit."""
    whole, _, _, _ = _mid_run(9.0)
    state = whole.get_state()
    old = {k: v for k, v in state.items() if k != "heave_bank_intensity"}
    restored = estimator_from_spec({}, whole.sensor)
    restored.set_state(old)
    np.testing.assert_array_equal(restored.get_state()["heave_bank_intensity"],
                                  state["heave_bank_intensity"])  # fmt: skip
    t = float(state["times"][0]) + 0.004
    for got, wanted in zip(restored.coordinates(t), whole.coordinates(t), strict=True):
        np.testing.assert_array_equal(got, wanted)


def test_a_state_of_another_bank_size_is_refused_naming_the_size_that_restores_it(estimator):
    """A state of a 15-model bank (the default before the seventh session) given to the
    default 8-model estimator is refused naming ``heave_bank = 15``, which restores it."""
    params = sensor_params_from_spec({"preset": "mru-standard"})
    fifteen = estimator_from_spec({"heave_bank": 15}, params)
    eight = estimator_from_spec({"heave_bank": 8}, params)
    with pytest.raises(EstimatorSpecError, match="heave_bank = 15") as info:
        eight.set_state(fifteen.get_state())
    assert info.value.field == "estimator.heave_bank"
    estimator_from_spec({"heave_bank": 15}, params).set_state(fifteen.get_state())
