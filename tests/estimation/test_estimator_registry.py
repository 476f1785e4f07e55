"""The estimator registry: an estimator registered at run time is what an ``[estimator]``
table of its name builds, through the run spec; "none" is reserved; malformed entries are
refused."""

from __future__ import annotations

import pytest

from stewart_pin.errors import EstimatorSpecError, PluginError
from stewart_pin.estimation import (
    ESTIMATORS,
    WaveKalmanEstimator,
    WaveKalmanParams,
    estimator_from_spec,
    register_estimator,
)
from stewart_pin.ship import sensor_params_from_spec
from stewart_pin.simulation import RunSpec


class SlowKalman(WaveKalmanEstimator):
    """The library's filter under another name (a stand-in for a user's estimator)."""


@pytest.fixture
def slow_kalman():
    register_estimator("slow-kalman", WaveKalmanParams, SlowKalman)
    yield
    ESTIMATORS.unregister("slow-kalman")


def test_a_registered_estimator_is_built_by_its_name_and_read_by_its_params(slow_kalman):
    sensor = sensor_params_from_spec({"preset": "mru-standard"})
    built = estimator_from_spec({"name": "slow-kalman"}, sensor)
    assert isinstance(built, SlowKalman)
    spec = RunSpec.from_dict({"sensor": {"preset": "mru-standard"},
                              "estimator": {"name": "slow-kalman"}})  # fmt: skip
    assert spec.estimator == {"name": "slow-kalman"}
    with pytest.raises(EstimatorSpecError) as info:
        RunSpec.from_dict({"sensor": {"preset": "mru-standard"},
                           "estimator": {"name": "slow-kalman", "blur": 1.0}})  # fmt: skip
    assert info.value.field.startswith("estimator.")


def test_none_is_reserved_and_a_malformed_entry_is_refused():
    with pytest.raises(PluginError, match="reserved"):
        register_estimator("none", WaveKalmanParams, SlowKalman)
    with pytest.raises(PluginError, match="EstimatorEntry"):
        ESTIMATORS.register("bad", SlowKalman)
    with pytest.raises(PluginError, match="Params subclass"):
        register_estimator("bad", dict, SlowKalman)
    assert "bad" not in ESTIMATORS
