"""Linear analysis of the closed loop: linearisation at an operating point, poles and modes
named in platform DOF, margins of the loop broken at the valves, the ship-motion-to-residual
frequency response, and a frequency-domain screen of sea states.

Above the simulation's parts (it builds runs through :mod:`stewart_pin.runner` to settle a
controller); the loop never imports it. Uses python-control (``control``) for the models.
"""

from .closed_loop import ClosedLoopModel, linearise, settled_controller
from .margins import LegMargin, Margins, margins
from .modes import DOF_NAMES, Mode, least_damped, modes
from .operating_point import OperatingPoint
from .screen import OUTPUT_NAMES, ScreenResult, screen, screen_model

__all__ = [
    "ClosedLoopModel",
    "DOF_NAMES",
    "LegMargin",
    "Margins",
    "Mode",
    "OUTPUT_NAMES",
    "OperatingPoint",
    "ScreenResult",
    "least_damped",
    "linearise",
    "margins",
    "modes",
    "screen",
    "screen_model",
    "settled_controller",
]
