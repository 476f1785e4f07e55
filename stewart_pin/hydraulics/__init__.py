"""Hydraulic actuators: servo valves and asymmetric cylinders, the plant and the design model."""

from .design_model import DesignModel
from .params import LPM, HydraulicParams
from .plant import HydraulicPlant, piston_position, regularised_sqrt, static_pressures
from .report import derived_figures, describe

__all__ = [
    "HydraulicParams",
    "HydraulicPlant",
    "DesignModel",
    "static_pressures",
    "piston_position",
    "regularised_sqrt",
    "LPM",
    "describe",
    "derived_figures",
]
