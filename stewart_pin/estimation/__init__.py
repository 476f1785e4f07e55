"""Ship-motion estimation: between the motion sensor and the reference.

One registry, :data:`ESTIMATORS` (``name -> EstimatorEntry(params class, factory)``, plugins
through the ``stewart_pin.estimators`` entry points), one file per estimator, one small base
class (:mod:`.base`). A run spec's ``[estimator]`` table names one and tunes it::

    [estimator]
    name = "kalman"          # the default; "none" passes the sensor's readings on raw
    band_frequency = "0.1 Hz"

:func:`estimator_from_spec` builds it for a sensor: it is on by default whenever the sensor is
not perfect, and a perfect sensor never gets one (its readings are the truth, bit for bit).
"""

from .base import EstimatedReading, ShipMotionEstimator
from .kalman import WaveKalmanEstimator, WaveKalmanParams, ship_coordinates
from .spec import (
    ESTIMATORS,
    EstimatorEntry,
    estimator_from_spec,
    estimator_params_from_spec,
    register_estimator,
)

__all__ = [
    "ESTIMATORS",
    "EstimatorEntry",
    "EstimatedReading",
    "ShipMotionEstimator",
    "WaveKalmanEstimator",
    "WaveKalmanParams",
    "estimator_from_spec",
    "estimator_params_from_spec",
    "register_estimator",
    "ship_coordinates",
]
