"""stewart-pin: a ship-mounted electro-hydraulic Stewart platform, modelled with Pinocchio."""

from .errors import StewartPinError

__version__ = "0.1.0"

__all__ = ["StewartPinError", "__version__"]
