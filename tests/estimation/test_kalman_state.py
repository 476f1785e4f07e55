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
