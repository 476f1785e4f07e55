"""Units accepted in parameter files, read by `pint <https://pint.readthedocs.io>`_.

A quantity in a TOML file is either a bare number, read in the field's unit (SI, or mA for the
valve currents), or a string ``"<number> <unit>"`` whose unit has the field's dimension. Any
unit pint knows, and any product, quotient or power of them, is accepted: ``"250 L/min"``,
``"280 bar"``, ``"4000 psi"``, ``"8 deg"``, ``"0.02 deg/s"``, ``"10 kn"``, ``"3 min"``,
``"1.5 h"``, ``"6 ft"``, ``"60 rpm"``, ``"20 mA"``, ``"21 t"``, ``"0.08 kHz"``,
``"9.81 m/s^2"``, ``"5 kN s/m"``, ``"1e-12 m^3/(s Pa)"``, ``"50 %"`` (powers as ``^`` or
``**``, products with a space or ``*``).

Angles are a dimension of their own here (pint, like SI, treats the radian as dimensionless;
this registry makes it a base dimension ``[angle]``), so that ``"1 Hz"`` is not silently read
as 1 rad/s in an angular-rate field, nor ``"5 deg"`` as 0.087 in a dimensionless one:
``"60 rpm"`` is 2 pi rad/s, ``"1 Hz"`` in a rad/s field is an error. Offset units
(``degC``) are refused.

A unit pint does not know, or one of another dimension, raises
:class:`~stewart_pin.errors.UnitError` naming the field, the dimension given and the dimension
the field takes.

Cost: the registry (one for the library, built on first use) takes about 0.1 s to build and
pint 0.3 s to import; each distinct (unit, field unit) pair is parsed once (a few hundred
microseconds) and cached, after which a conversion costs about a microsecond. Conversions
happen when specs are read, never in the simulation loop.
"""

from __future__ import annotations

import functools
import math
import re
from typing import Any

from ..errors import UnitError

__all__ = ["convert_to_si", "accepted_units"]

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")

# dimensions named in messages, with the spellings suggested for them (the first is the
# field's usual unit); any other dimension is named by pint's dimensionality
_NAMED: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("dimensionless", "1", ("%",)),
    ("length", "m", ("m", "mm", "cm", "ft", "in")),
    ("area", "m^2", ("m^2", "cm^2", "mm^2")),
    ("volume", "m^3", ("m^3", "L")),
    ("mass", "kg", ("kg", "t", "lb")),
    ("time", "s", ("s", "ms", "us", "min", "h")),
    ("frequency", "Hz", ("Hz", "kHz", "1/s")),
    ("angle", "rad", ("rad", "deg")),
    ("angular rate", "rad/s", ("rad/s", "deg/s", "rpm")),
    ("angular acceleration", "rad/s^2", ("rad/s^2", "deg/s^2")),
    ("speed", "m/s", ("m/s", "mm/s", "kn")),
    ("acceleration", "m/s^2", ("m/s^2", "g0")),
    ("pressure", "Pa", ("Pa", "kPa", "MPa", "bar", "psi")),
    ("force", "N", ("N", "kN", "lbf")),
    ("flow", "m^3/s", ("m^3/s", "L/min", "L/s")),
    ("leakage coefficient", "m^3/(s Pa)", ("m^3/(s Pa)", "L/(min bar)")),
    ("current", "mA", ("mA", "A")),
    ("density", "kg/m^3", ("kg/m^3", "t/m^3")),
    ("moment of inertia", "kg m^2", ("kg m^2", "t m^2")),
    ("damping", "N s/m", ("N s/m", "kN s/m")),
    ("stiffness", "N/m", ("N/m", "kN/m")),
)


@functools.cache
def unit_registry() -> Any:
    """The library's one :class:`pint.UnitRegistry` (pint's default definitions with the
    radian made a base dimension ``[angle]``), built on first use."""
    from importlib import resources

    import pint

    files = resources.files("pint")
    text = files.joinpath("default_en.txt").read_text(encoding="utf-8")
    constants = files.joinpath("constants_en.txt").read_text(encoding="utf-8")
    radian, include = "radian = [] = rad", "@import constants_en.txt"
    if text.count(radian) != 1 or text.count(include) != 1:  # pragma: no cover - a new pint
        raise RuntimeError("pint's default definitions changed: cannot make the radian a unit")
    text = text.replace(radian, "radian = [angle] = rad").replace(include, constants)
    registry = pint.UnitRegistry(None, autoconvert_offset_to_baseunit=False)
    registry.load_definitions(text.splitlines())
    return registry


def _parse_unit(text: str) -> Any:
    """The pint unit of a spelling; raises ValueError with the reason."""
    registry = unit_registry()
    text = text.strip()
    if text in ("", "1", "-"):
        return registry.dimensionless
    if text.startswith("/"):
        text = "1" + text
    try:
        unit = registry.parse_units(text)
    except Exception as error:  # noqa: BLE001 - pint's parser raises many kinds on bad text
        import pint

        if isinstance(error, pint.UndefinedUnitError):
            raise ValueError("unknown") from None
        raise ValueError(f"cannot read {text!r} as a unit") from None
    return unit


@functools.cache
def _dimensions() -> dict[Any, tuple[str, tuple[str, ...]]]:
    out = {}
    for name, unit, examples in _NAMED:
        out[_parse_unit(unit).dimensionality] = (name, examples)
    return out


def dimension_name(unit: str) -> str:
    """The name of a unit's dimension (``"pressure"`` for ``"bar"``), or pint's
    dimensionality (``"[current] * [time] / [length]"``) for the unnamed ones."""
    dimensionality = _parse_unit(unit).dimensionality
    named = _dimensions().get(dimensionality)
    return named[0] if named else str(dimensionality)


def accepted_units(si_unit: str) -> list[str]:
    """A few spellings accepted for a field whose unit is ``si_unit`` (any unit of the same
    dimension is accepted)."""
    named = _dimensions().get(_parse_unit(si_unit).dimensionality)
    examples = [e for e in (named[1] if named else ()) if e != si_unit]
    return examples if si_unit in ("", "1") else [si_unit, *examples]


def _takes(si_unit: str) -> str:
    """What a field takes, for messages: ``"a pressure in Pa (e.g. 'MPa', 'bar', 'psi')"``."""
    name = dimension_name(si_unit)
    others = [e for e in accepted_units(si_unit) if e != si_unit][:4]
    example = f" (e.g. {', '.join(repr(e) for e in others)})" if others else ""
    if name == "dimensionless":
        return f"a plain number{example}"
    if name.startswith("["):
        return f"a quantity of {name} in {si_unit}{example}"
    article = "an" if name[0] in "aeiou" else "a"
    return f"{article} {name} in {si_unit}{example}"


@functools.cache
def _factor(unit: str, si_unit: str) -> float:
    """The factor from ``unit`` to ``si_unit``; raises ValueError with the message."""
    target = _parse_unit(si_unit)
    try:
        given = _parse_unit(unit)
    except ValueError as error:
        if str(error) == "unknown":
            raise ValueError(f"unknown unit {unit!r}; this field takes {_takes(si_unit)}") from None
        raise ValueError(f"{error}; this field takes {_takes(si_unit)}") from None
    if given.dimensionality != target.dimensionality:
        named = _dimensions().get(given.dimensionality)
        what = named[0] if named else str(given.dimensionality)
        raise ValueError(f"unit {unit!r} is a unit of {what}, this field takes {_takes(si_unit)}")
    registry = unit_registry()
    if registry.Quantity(0.0, given).to(target).magnitude != 0.0:
        raise ValueError(f"unit {unit!r} has an offset (a temperature scale), not a factor")
    factor = float(registry.Quantity(1.0, given).to(target).magnitude)
    if not math.isfinite(factor) or factor == 0.0:
        raise ValueError(f"unit {unit!r} gives a factor of {factor} to {si_unit}")
    return factor


def convert_to_si(value: object, si_unit: str, field: str) -> float:
    """Read one scalar quantity, a number in ``si_unit`` or a ``"<number> <unit>"`` string,
    and return it in ``si_unit`` (the field's unit: SI, or mA for valve currents).

    Raises:
        UnitError: unknown unit, unit of another dimension, or unparsable text; the message
            names ``field``, the dimension given and the one the field takes.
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
    if " or " in si_unit:  # e.g. "m or rad": the unit is its coordinate's, not known here
        raise UnitError(
            f"cannot read {value!r} here: this field's unit depends on its coordinate "
            f"({si_unit}), which was not known when it was read; give a bare number in SI "
            "(m for x, y, z; rad for roll, pitch, yaw), or the quantity where its coordinate "
            "is given with it (dof = ..., or the rows x, y, z, roll, pitch, yaw)",
            field,
        )
    try:
        return number * _factor(unit, si_unit)
    except ValueError as error:
        raise UnitError(str(error), field) from None
