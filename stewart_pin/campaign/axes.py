"""Axes of a campaign: dotted paths into a run spec's dict form, and their values in SI.

A path names a key of :meth:`RunSpec.to_dict() <stewart_pin.simulation.RunSpec.to_dict>`,
its tables separated by dots (``"ship_motion.spectrum.hs"``, ``"plant_payload.mass"``,
``"controller.name"``); a whole number indexes an array of tables (``"faults.0.time"``).
Missing tables on the way are created (``"controller.gains.kp"``); whether the key is allowed
there is for the run spec to say when the case is built.

A value goes into the run spec as given (``"90 deg"``, ``0.5``, ``"pid"``): the run spec's own
parsers read its unit for the field. For the summary table a quantity is also converted to SI
(:func:`si_value`): ``"90 deg"`` -> 1.5708 (rad), ``"1 m"`` -> 1.0; a bare number is already
SI; a string that is not a quantity (a controller's name) stays a string.
"""

from __future__ import annotations

import copy
import math
from typing import Any

from ..errors import ParameterError, StewartPinError
from ..params.units import convert_to_si

__all__ = [
    "set_path",
    "si_value",
    "SI_UNITS",
]

SI_UNITS = (
    "m", "s", "rad", "kg", "Pa", "Hz", "rad/s", "m^2", "m^3", "m^3/s", "mA", "kg m^2", "N",
    "m/s", "m/s^2", "1",
)  # fmt: skip
"""The SI units a quantity string of an axis may convert to (tried in turn)."""


def _parts(path: str, where: str) -> list[str]:
    if not isinstance(path, str) or not path or any(not part for part in path.split(".")):
        raise ParameterError(f"{path!r} is not a dotted path (e.g. 'ship_motion.heading')", where)
    return path.split(".")


def set_path(data: dict[str, Any], path: str, value: Any, where: str) -> dict[str, Any]:
    """A deep copy of ``data`` with ``value`` at the dotted ``path`` (ParameterError naming
    ``where`` when the path runs through something that is not a table or an array)."""
    out = copy.deepcopy(data)
    parts = _parts(path, where)
    node: Any = out
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        above = ".".join(parts[:depth]) or "the run spec"
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ParameterError(
                    f"{above} is an array of {len(node)}; {part!r} is not an index in it", where
                )
            index = int(part)
            if last:
                node[index] = copy.deepcopy(value)
            else:
                node = node[index]
            continue
        if not isinstance(node, dict):
            raise ParameterError(
                f"{above} is a value, not a table: {path!r} cannot go in it", where
            )
        if last:
            node[part] = copy.deepcopy(value)
        else:
            node = node.setdefault(part, {})
    return out


def get_path(data: dict[str, Any], path: str, default: Any = None) -> Any:
    """The value at the dotted ``path`` of ``data``, or ``default``."""
    node: Any = data
    for part in path.split("."):
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return default
    return node


def si_value(value: Any, where: str) -> float | int | str | bool:
    """``value`` in SI for the summary: numbers as they are, quantity strings converted,
    other strings unchanged (ParameterError for a non-finite number or a table)."""
    if isinstance(value, bool) or isinstance(value, int):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ParameterError(f"{value!r} is not a finite number", where)
        return value
    if isinstance(value, str):
        head = value.strip().split(" ", 1)
        try:
            float(head[0])
        except ValueError:
            return value  # a name, not a quantity
        if len(head) == 1:
            raise ParameterError(
                f"{value!r}: a quantity string needs a unit (\"0.5 m\"); give a bare number "
                "for SI", where
            )
        for unit in SI_UNITS:
            try:
                return float(convert_to_si(value, unit, where))
            except StewartPinError:
                continue
        raise ParameterError(f"{value!r}: unknown unit", where)
    raise ParameterError(
        f"an axis value is a number or a string, got {type(value).__name__}", where
    )
