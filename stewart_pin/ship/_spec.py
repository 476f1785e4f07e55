"""Small helpers to read the dict / TOML spec of the motion sensor (the ship-motion sources
read theirs with their ``Params``; these go when the sensor's does too).

Every reader raises :class:`~stewart_pin.errors.ShipMotionError` whose message starts with the
dotted key path (``"spectrum.hs: ..."``) and says what is allowed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ShipMotionError, UnitError
from ..params.units import convert_to_si

_MISSING = object()


def join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def fail(path: str, message: str) -> ShipMotionError:
    return ShipMotionError(f"{path}: {message}" if path else message)


def as_mapping(spec: Any, path: str, what: str) -> Mapping[str, Any]:
    if not isinstance(spec, Mapping):
        raise fail(path, f"expected a table describing {what}, got {type(spec).__name__}")
    return spec


def check_keys(spec: Mapping[str, Any], allowed: Sequence[str], path: str) -> None:
    unknown = sorted(set(spec) - set(allowed))
    if unknown:
        raise fail(join(path, str(unknown[0])), f"unknown key; allowed keys: {sorted(allowed)}")


def quantity(
    spec: Mapping[str, Any],
    key: str,
    unit: str,
    path: str,
    default: Any = _MISSING,
    *,
    min: float | None = None,  # noqa: A002
    positive: bool = False,
) -> float:
    """A scalar in SI ``unit`` (a number, or a ``"<number> <unit>"`` string)."""
    field = join(path, key)
    if key not in spec:
        if default is _MISSING:
            raise fail(field, f"missing; a quantity in {unit}")
        return default
    value = to_si(spec[key], unit, field)
    if positive and not value > 0.0:
        raise fail(field, f"must be > 0 {unit}, got {value}")
    if min is not None and value < min:
        raise fail(field, f"must be >= {min} {unit}, got {value}")
    return value


def to_si(raw: Any, unit: str, field: str) -> float:
    try:
        value = convert_to_si(raw, unit, field)
    except UnitError as error:
        raise ShipMotionError(str(error)) from None
    if not math.isfinite(value):
        raise fail(field, f"must be finite, got {value}")
    return value


def vector3(spec: Mapping[str, Any], key: str, unit: str, path: str, default=(0.0, 0.0, 0.0)):
    field = join(path, key)
    if key not in spec:
        return np.array(default, dtype=float)
    raw = spec[key]
    if isinstance(raw, (str, bytes)) or not isinstance(raw, Sequence) or len(raw) != 3:
        raise fail(field, f"expected a list of 3 quantities in {unit}, got {raw!r}")
    return np.array([to_si(v, unit, f"{field}[{i}]") for i, v in enumerate(raw)], dtype=float)


def integer(spec: Mapping[str, Any], key: str, path: str, default=_MISSING, *, min: int = 0):  # noqa: A002
    field = join(path, key)
    if key not in spec:
        if default is _MISSING:
            raise fail(field, "missing; an integer")
        return default
    value = spec[key]
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise fail(field, f"expected an integer, got {value!r}")
    if value < min:
        raise fail(field, f"must be >= {min}, got {value}")
    return int(value)
