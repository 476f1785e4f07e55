"""The heave bank: fixed heave models over the wave band, weighted about the sea's peak that
the unit's own heave and heave rate show, their mixture the heave estimate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stewart_pin.errors import EstimatorSpecError
from stewart_pin.estimation import estimator_from_spec, ship_coordinates
from stewart_pin.ship import motion_from_spec, sensor_from_spec
from stewart_pin.simulation.faults import SensorReading


def _heave_run(frequency: float, spec: dict, duration: float = 40.0):
    """A heave sine of 0.1 m at ``frequency`` [Hz] through the high-grade MRU (its heave
    from its accelerometers through its 100 s high-pass) and the estimator ``spec``: the
    estimator after the run and the output's heave error RMS [m] over the last 20 s."""
    motion = motion_from_spec(
        {"type": "sine", "dof": "z", "amplitude": "0.1 m", "frequency": f"{frequency} Hz"}
    )
    sensor = sensor_from_spec({"preset": "mru-high-grade", "seed": 4})
    times = np.arange(0.0, duration, 1.0 / sensor.params.sample_rate)
    states, stamps = sensor.measure_block(times, motion)
    estimator = estimator_from_spec(spec, sensor.params)
    heave = np.array([
        ship_coordinates(estimator.reading(t, SensorReading(state, stamp)).ship)[0, 2]
        for t, state, stamp in zip(times, states, stamps, strict=True)
    ])  # fmt: skip
    late = times >= duration - 20.0
    error = heave[late] - motion.sample(times[late]).coordinates[:, 2]
    return estimator, float(np.sqrt(np.mean(error**2)))


@pytest.mark.parametrize("frequency", [0.082, 0.24])
def test_on_a_heave_sine_the_bank_weighs_the_nearest_model_and_beats_the_broad_model(frequency):
    """A sine's rate has ``w^2`` times its variance through the bank's high-pass, so the
    measured peak is near the sine's frequency (within 5 %: measured -0.9 % at 0.082 Hz and
    +3.3 % at 0.24 Hz, the window's edges and the stated noise subtracted) and the largest
    weight goes to the centre nearest it in log frequency (8 centres over 0.04-0.5 Hz,
    pinned here, ratio 1.43: the nearest gets most of a Gaussian 0.5 spacings wide when the
    frequency is near a centre, as both sines are, 0.082 and 0.243 Hz; midway between two
    centres they share it: 0.57 on 0.082 Hz for a 0.07 Hz sine, and a 0.2 Hz sine, 1.4 %
    below the midway 0.203 Hz but measured 3 % high, went to the upper centre, 0.53 on
    0.243 Hz; measured here 0.78 on the nearest for both sines, 0.74 and 0.77 for the 0.07
    and 0.2 Hz sines of the 15-model bank the tests had before). The narrow
    models there hold the sine's band, which the single broad model (0.1 Hz, damping 0.7)
    spreads over 4-25 s: the heave error falls (measured 0.082 Hz: 3.76 against 6.42 mm RMS;
    0.24 Hz: 1.57 against 4.97 mm); held to less than 0.7 of the broad model's."""
    bank, bank_error = _heave_run(frequency, {"heave_bank": 8})
    _, broad_error = _heave_run(frequency, {"heave_bank": 0})
    models = bank.heave_models
    assert abs(math.log(models.peak / frequency)) < 0.05, models.peak
    nearest = int(np.argmin(np.abs(np.log(models.centres / frequency))))
    assert int(np.argmax(models.weights)) == nearest, (models.centres, models.weights)
    assert models.weights[nearest] > 0.5
    assert bank_error < 0.7 * broad_error, (bank_error, broad_error)


def test_the_mixture_is_the_weighted_mean_and_its_variance_adds_the_spread_of_the_means():
    """What :meth:`coordinates` gives for heave at the last sample's instant (no prediction)
    is the weighted mean of the models' heave, and its variance the weighted variances plus
    the weighted spread of the models' means about it (a mixture's variance; without the
    spread the mixture is overconfident wherever the models disagree). To rounding (1e-12 of
    the values)."""
    bank, _ = _heave_run(0.1, {"predict": False}, duration=15.0)
    models = bank.heave_models
    assert models.weights.sum() == pytest.approx(1.0, rel=1e-12)
    mean = float(models.weights @ models.heave)
    spread = float(models.weights @ (models.variance + (models.heave - mean) ** 2))
    assert float(models.weights @ (models.heave - mean) ** 2) > 0.0  # (the models differ)
    coordinates, covariance = bank.coordinates(0.0)  # (predict off: the filter's own instant)
    assert coordinates[0, 2] == pytest.approx(mean, rel=1e-12, abs=1e-15)
    assert covariance[2, 0, 0] == pytest.approx(spread, rel=1e-12)


def test_a_bank_over_no_band_is_refused_naming_the_field():
    """The bank's highest centre ``1 / shortest_period`` must lie above the band's centre."""
    sensor = sensor_from_spec({"preset": "mru-high-grade"})
    with pytest.raises(EstimatorSpecError, match="shortest_period"):
        estimator_from_spec({"shortest_period": "12 s"}, sensor.params)
