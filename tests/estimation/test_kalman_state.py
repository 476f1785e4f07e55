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
