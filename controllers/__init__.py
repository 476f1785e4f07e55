"""Controllers of the platform: PID, PID with velocity feedforward, adaptive robust control.

Every controller follows :class:`controllers.base.Controller` and is registered by name in
:data:`controllers.registry.CONTROLLERS` (the lines below, and plugins); build one from a spec
with :func:`controllers.spec.controller_from_spec`.
"""

import stewart_pin  # noqa: F401  (first: it sets numba's cache directory, stewart_pin.kernel_cache)

from .adaptive_robust import (
    AdaptationParams,
    AdaptiveRobustController,
    ArcGains,
    ArcSpec,
    FrictionParams,
    build_adaptive_robust,
)
from .base import (
    DEFAULT_RATE,
    BaseController,
    Controller,
    ControllerSpecError,
    NonFiniteMeasurementError,
)
from .filters import CommandFilterParams, SecondOrderTracker, VelocityObserverParams
from .pid import PIDController, PIDGains, PIDSpec, build_pid
from .registry import CONTROLLERS, ControllerContext, ControllerEntry, register_controller
from .spec import controller_from_spec, load_controller, parse_spec
from .state import ControllerStateError

# the library's controllers: one line each
register_controller("pid", PIDSpec, build_pid, "PID of Eq. 49 with Table 2's gains (the paper's "
                    "baseline, a PI loop)")  # fmt: skip
register_controller("pid-ff", PIDSpec, build_pid, "the PID with the valve-model velocity "
                    "feedforward")  # fmt: skip
register_controller("adaptive-robust", ArcSpec, build_adaptive_robust, "the paper's backstepping "
                    "+ sliding-mode + I&I adaptive robust controller")  # fmt: skip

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
    "CONTROLLERS",
    "ControllerContext",
    "ControllerEntry",
    "register_controller",
    "controller_from_spec",
    "load_controller",
    "parse_spec",
]
