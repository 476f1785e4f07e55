"""stewart-pin: a ship-mounted electro-hydraulic Stewart platform, modelled with Pinocchio."""

from .kernel_cache import configure_kernel_cache

configure_kernel_cache()  # before any kernel module is imported (see stewart_pin.kernel_cache)

from .errors import StewartPinError  # noqa: E402

__version__ = "0.1.0"

__all__ = ["StewartPinError", "__version__"]
