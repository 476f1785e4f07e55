"""Controllers of the platform: PID, PID with velocity feedforward, adaptive robust control.

Every controller follows :class:`controllers.base.Controller`; build one from a spec with
:func:`controllers.spec.controller_from_spec`.
"""

from .adaptive_robust import (
    AdaptationParams,
    AdaptiveRobustController,
    ArcGains,
    ArcSpec,
    FrictionParams,
)
from .base import (
    DEFAULT_RATE,
    BaseController,
    Controller,
    ControllerSpecError,
    NonFiniteMeasurementError,
)
from .filters import CommandFilterParams, SecondOrderTracker, VelocityObserverParams
from .pid import PIDController, PIDGains, PIDSpec
from .spec import CONTROLLER_NAMES, controller_from_spec, load_controller
from .state import ControllerStateError

__all__ = [
    "Controller",
    "BaseController",
    "DEFAULT_RATE",
    "NonFiniteMeasurementError",
    "ControllerSpecError",
    "ControllerStateError",
    "VelocityObserverParams",
    "CommandFilterParams",
    "SecondOrderTracker",
    "PIDGains",
    "PIDSpec",
    "PIDController",
    "ArcGains",
    "AdaptationParams",
    "FrictionParams",
    "ArcSpec",
    "AdaptiveRobustController",
    "CONTROLLER_NAMES",
    "controller_from_spec",
    "load_controller",
]
