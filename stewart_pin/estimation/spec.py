"""The registry of ship-motion estimators and the reading of an ``[estimator]`` table."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from ..errors import EstimatorSpecError, ParameterError
from ..params import Params
from ..ship.sensor import MotionSensorParams
from .base import ShipMotionEstimator
from .kalman import WaveKalmanEstimator, WaveKalmanParams

__all__ = ["ESTIMATORS", "estimator_from_spec", "estimator_params_from_spec"]

ESTIMATORS: dict[str, tuple[type[Params], Callable[[Any, MotionSensorParams], Any]]] = {
    "kalman": (WaveKalmanParams, WaveKalmanEstimator),
}
"""Every estimator: ``name -> (params class, factory(params, sensor_params))``."""

_OFF = "none"


def estimator_params_from_spec(spec: Mapping[str, Any] | None, path: str = "estimator"):
    """``(name, params)`` of an ``[estimator]`` table (``name`` "none": ``(none, None)``)."""
    data = dict(spec or {})
    if not isinstance(spec or {}, Mapping):
        raise EstimatorSpecError(f"expected a table, got {type(spec).__name__}", path)
    name = data.pop("name", "kalman")
    if name == _OFF:
        if data:
            raise EstimatorSpecError(
                f"the estimator is off: no tuning keys allowed, got {sorted(data)}", path
            )
        return _OFF, None
    if name not in ESTIMATORS:
        raise EstimatorSpecError(
            f"unknown estimator {name!r}; known: {sorted([*ESTIMATORS, _OFF])}", f"{path}.name"
        )
    kind, _ = ESTIMATORS[name]
    try:
        return name, kind.from_dict(data, path)
    except ParameterError as error:
        field = error.field if error.field.startswith(path) else f"{path}.{error.field}"
        raise EstimatorSpecError(str(error).split(": ", 1)[-1], field) from None


def estimator_from_spec(
    spec: Mapping[str, Any] | None, sensor: MotionSensorParams, path: str = "estimator"
) -> ShipMotionEstimator | None:
    """The estimator of an ``[estimator]`` table for ``sensor``; None for a perfect sensor
    (bypassed) or ``name = "none"``. Raises :class:`~stewart_pin.errors.EstimatorSpecError`
    naming the field."""
    name, params = estimator_params_from_spec(spec, path)
    if params is None or sensor.is_perfect:
        return None
    _, factory = ESTIMATORS[name]
    try:
        return factory(params, sensor)
    except ParameterError as error:
        raise EstimatorSpecError(str(error).split(": ", 1)[-1], error.field or path) from None
