"""Units accepted in parameter files.

A quantity in a TOML file is either a bare number, read in the field's SI unit, or a string
``"<number> <unit>"`` (``"250 L/min"``, ``"28 MPa"``, ``"8 deg"``) whose unit must have the
field's dimension. The table below is the whole list; anything else raises
:class:`~stewart_pin.errors.UnitError` naming the field and the spellings it accepts.
"""

from __future__ import annotations

import math
import re

from ..errors import UnitError

__all__ = ["UNITS", "convert_to_si"]

# unit spelling -> (factor to SI, SI unit it converts to)
UNITS: dict[str, tuple[float, str]] = {
    # length
    "m": (1.0, "m"),
    "cm": (1e-2, "m"),
    "mm": (1e-3, "m"),
    # area
    "m^2": (1.0, "m^2"),
    "cm^2": (1e-4, "m^2"),
    "mm^2": (1e-6, "m^2"),
    # volume
    "m^3": (1.0, "m^3"),
    "L": (1e-3, "m^3"),
    # mass
    "kg": (1.0, "kg"),
    "t": (1e3, "kg"),
    # inertia
    "kg m^2": (1.0, "kg m^2"),
    # pressure
    "Pa": (1.0, "Pa"),
    "kPa": (1e3, "Pa"),
    "MPa": (1e6, "Pa"),
    "GPa": (1e9, "Pa"),
    "bar": (1e5, "Pa"),
    # flow
    "m^3/s": (1.0, "m^3/s"),
    "L/min": (1e-3 / 60.0, "m^3/s"),
    "L/s": (1e-3, "m^3/s"),
    # leakage coefficient
    "m^3/(s Pa)": (1.0, "m^3/(s Pa)"),
    # current (the valve current is kept in mA, see hydraulics)
    "mA": (1.0, "mA"),
    "A": (1e3, "mA"),
    # time, frequency
    "s": (1.0, "s"),
    "ms": (1e-3, "s"),
    "us": (1e-6, "s"),
    "Hz": (1.0, "Hz"),
    "kHz": (1e3, "Hz"),
    "rad/s": (1.0, "rad/s"),
    # angle
    "rad": (1.0, "rad"),
    "deg": (math.pi / 180.0, "rad"),
    # speed, acceleration
    "m/s": (1.0, "m/s"),
    "mm/s": (1e-3, "m/s"),
    "m/s^2": (1.0, "m/s^2"),
    # force, density
    "N": (1.0, "N"),
    "kN": (1e3, "N"),
    "N s/m": (1.0, "N s/m"),
    "N/m": (1.0, "N/m"),
    "kN/m": (1e3, "N/m"),
    "rad/s^2": (1.0, "rad/s^2"),
    "kg/m^3": (1.0, "kg/m^3"),
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def accepted_units(si_unit: str) -> list[str]:
    """Spellings accepted for a field whose SI unit is ``si_unit``."""
    return [name for name, (_, si) in UNITS.items() if si == si_unit]


def convert_to_si(value: object, si_unit: str, field: str) -> float:
    """Read one scalar quantity, a number in ``si_unit`` or a ``"<number> <unit>"`` string.

    Raises:
        UnitError: unknown unit, unit of another dimension, or unparsable text.
    """
    if isinstance(value, bool):
        raise UnitError(f"expected a number in {si_unit}, got a boolean", field)
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise UnitError(
            f"expected a number in {si_unit} or a string like '1.0 {si_unit}', "
            f"got {type(value).__name__}",
            field,
        )
    match = _QUANTITY.match(value)
    if match is None:
        raise UnitError(f"cannot read {value!r} as '<number> <unit>'", field)
    number, unit = float(match.group(1)), match.group(2)
    if unit == "":
        return number
    allowed = accepted_units(si_unit)
    if unit not in UNITS:
        raise UnitError(f"unknown unit {unit!r}; this field accepts {allowed}", field)
    factor, target = UNITS[unit]
    if target != si_unit:
        raise UnitError(
            f"unit {unit!r} is a {target} unit, this field is in {si_unit}; accepted: {allowed}",
            field,
        )
    return number * factor
