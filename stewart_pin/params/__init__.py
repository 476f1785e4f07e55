"""Parameters: frozen dataclasses with units, read from and written to TOML."""

from .base import Params, array_field, option, quantity, read_toml
from .platform import GeometryParams, LegParams, PayloadParams, PlatformParams, circular_hinges
from .units import accepted_units, convert_to_si

__all__ = [
    "Params",
    "quantity",
    "array_field",
    "option",
    "read_toml",
    "GeometryParams",
    "PayloadParams",
    "LegParams",
    "PlatformParams",
    "circular_hinges",
    "accepted_units",
    "convert_to_si",
]
