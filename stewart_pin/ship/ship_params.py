"""The parameters of the ship room's spec tables: the base whose errors are ship-spec errors,
and the keys every ship-motion source takes.

A ship-motion source's spec is a :class:`MotionParams` subclass (units, bounds and docs
declared once per field; read with ``from_dict``, written with ``to_dict``, TOML in and out);
so are the wave spectra and the RAO types' tables. Every error they raise is a
:class:`~stewart_pin.errors.ShipSpecError` (a :class:`~stewart_pin.errors.ShipMotionError` and
a :class:`~stewart_pin.errors.ParameterError`) whose ``field`` is the dotted path of the key
(``ship_motion.spectrum.hs``, ``ship_motion.components[1].amplitude``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from ..errors import ParameterError, ShipSpecError
from ..params.base import Params, array_field, option, quantity

__all__ = ["ShipParams", "MotionParams", "ship_spec_error"]

P = TypeVar("P", bound="ShipParams")


def ship_spec_error(error: ParameterError, prefix: str = "") -> ShipSpecError:
    """``error`` as a :class:`ShipSpecError`, its field under ``prefix`` (unless it is there)."""
    field = error.field
    message = str(error)
    if field and message.startswith(f"{field}: "):
        message = message[len(field) + 2 :]
    if prefix and not (field == prefix or field.startswith((f"{prefix}.", f"{prefix}["))):
        field = f"{prefix}.{field}" if field else prefix
    return ShipSpecError(message, field)


@dataclass(frozen=True, eq=False)
class ShipParams(Params):
    """A :class:`~stewart_pin.params.base.Params` whose errors are ship-spec errors."""

    def __post_init__(self) -> None:
        try:
            super().__post_init__()
        except ShipSpecError:
            raise
        except ParameterError as error:
            raise ship_spec_error(error) from None

    @classmethod
    def from_dict(cls: type[P], data: Any, prefix: str = "") -> P:
        try:
            return super().from_dict(data, prefix)
        except ShipSpecError:
            raise
        except ParameterError as error:
            raise ship_spec_error(error) from None


@dataclass(frozen=True, eq=False)
class MotionParams(ShipParams):
    """The keys of every ship-motion source's table (subclasses add theirs, keyword-only).

    ``type`` is the source's registered name (``MOTION_TYPES``); ``ramp`` and ``centre`` are
    described by :class:`~stewart_pin.ship.motion.ShipMotion`.
    """

    type: str = option(doc="the source's type, its name in MOTION_TYPES", type=str)
    ramp: float = quantity(0.0, unit="s", doc="duration of the C2 start ramp (0: none)", min=0.0)
    centre: np.ndarray = array_field(
        (0.0, 0.0, 0.0), shape=(3,), unit="m",
        doc="the point of the ship frame the coordinates describe, ship axes",
    )  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """The table, with ``ramp`` and ``centre`` last (as the sources have always written)."""
        out = super().to_dict()
        for key in ("ramp", "centre"):
            if key in out:
                out[key] = out.pop(key)
        return out
