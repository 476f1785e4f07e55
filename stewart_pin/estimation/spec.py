"""The registry of ship-motion estimators and the reading of an ``[estimator]`` table.

A new estimator is one file (its ``Params`` and a :class:`~.base.ShipMotionEstimator`) and one
``register_estimator(name, params_class, factory)`` line; an installed package adds one through
the ``stewart_pin.estimators`` entry-point group, whose object is an :class:`EstimatorEntry`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

from ..errors import EstimatorSpecError, ParameterError, PluginError
from ..params import Params
from ..registry import Registry
from ..ship.sensor import MotionSensorParams
from .base import ShipMotionEstimator
from .kalman import WaveKalmanEstimator, WaveKalmanParams

__all__ = [
    "ESTIMATORS",
    "EstimatorEntry",
    "estimator_from_spec",
    "estimator_params_from_spec",
    "register_estimator",
]


class EstimatorEntry(NamedTuple):
    """One registered estimator: its parameters and ``factory(params, sensor_params)``."""

    params_class: type[Params]
    factory: Callable[[Any, MotionSensorParams], ShipMotionEstimator]


def _check(name: str, value: Any) -> EstimatorEntry:
    if not isinstance(value, EstimatorEntry):
        raise PluginError(f"estimator {name!r}: expected an EstimatorEntry, got {value!r}")
    if not (isinstance(value.params_class, type) and issubclass(value.params_class, Params)):
        raise PluginError(f"estimator {name!r}: its params_class must be a Params subclass")
    if not callable(value.factory):
        raise PluginError(f"estimator {name!r}: its factory is not callable")
    return value


ESTIMATORS: Registry[EstimatorEntry] = Registry("estimator", "stewart_pin.estimators", _check)
"""Every estimator: ``name -> EstimatorEntry(params class, factory(params, sensor_params))``."""


def register_estimator(
    name: str, params_class: type[Params], factory, *, replace: bool = False
) -> EstimatorEntry:
    """Register an estimator under ``name`` (``"none"`` is reserved: the raw readings)."""
    if name == _OFF:
        raise PluginError(f"{_OFF!r} is reserved (the estimator off)")
    return ESTIMATORS.register(name, EstimatorEntry(params_class, factory), replace=replace)

_OFF = "none"

register_estimator("kalman", WaveKalmanParams, WaveKalmanEstimator)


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
    try:
        kind = ESTIMATORS.get(name).params_class  # (PluginError: a plugin that failed to load)
    except (KeyError, TypeError):
        raise EstimatorSpecError(
            f"unknown estimator {name!r}; known: {sorted([*ESTIMATORS.names(), _OFF])}",
            f"{path}.name",
        ) from None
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
    factory = ESTIMATORS.get(name).factory
    try:
        return factory(params, sensor)
    except ParameterError as error:
        raise EstimatorSpecError(str(error).split(": ", 1)[-1], error.field or path) from None
