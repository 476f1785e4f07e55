"""A controller's internal state as named arrays: the schema, the copy out and the checks in.

A controller's state is everything it carries from one sample to the next (observer states,
integrators, the command filter, adaptation estimates, the held output, "started" flags). It
leaves the controller as a ``dict[str, numpy.ndarray]`` of copies (``get_state``) and comes
back through ``set_state``, which checks every field against the controller's schema (the set
of names, each field's shape and dtype, finiteness) *before* it changes anything, so a refused
state leaves the controller as it was. Optional values (a reference acceleration not yet seen)
are a value array plus a boolean ``<name>_set`` flag; the value is zero while the flag is false.

The arrays hold plain float64, bool or int64 values only, so a checkpoint stores them as data
(:mod:`stewart_pin.simulation.checkpoint`), never as code.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from stewart_pin.errors import ControllerError

__all__ = ["ControllerStateError", "StateField", "copy_state", "checked_state", "optional_field"]


class ControllerStateError(ControllerError):
    """A controller state given to ``set_state`` is malformed; ``field`` names the culprit."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message if field is None else f"state field {field!r}: {message}")
        self.field = field


_KINDS = {"float": np.dtype(np.float64), "bool": np.dtype(np.bool_), "int": np.dtype(np.int64)}


@dataclass(frozen=True)
class StateField:
    """One field of a controller state: its shape and kind (``float``, ``bool`` or ``int``)."""

    shape: tuple[int, ...]
    kind: str = "float"

    @property
    def dtype(self) -> np.dtype:
        """The exact dtype the field is stored in (float64, bool or int64)."""
        return _KINDS[self.kind]


def copy_state(values: Mapping[str, object], schema: Mapping[str, StateField]) -> dict:
    """``values`` as fresh arrays of the schema's dtypes (the ``get_state`` side)."""
    return {
        name: np.array(values[name], dtype=field.dtype).reshape(field.shape)
        for name, field in schema.items()
    }


def checked_state(
    state: object, schema: Mapping[str, StateField], owner: str
) -> dict[str, np.ndarray]:
    """``state`` checked against ``schema`` and copied (the ``set_state`` side).

    Raises:
        ControllerStateError: not a mapping, a missing or unknown name, a wrong shape or dtype,
            or a non-finite float (the message and ``field`` name it).
    """
    if not isinstance(state, Mapping):
        raise ControllerStateError(
            f"{owner}: a controller state is a mapping of names to arrays, got "
            f"{type(state).__name__}"
        )
    missing = [name for name in schema if name not in state]
    if missing:
        raise ControllerStateError(
            f"{owner}: missing (expected the fields {sorted(schema)})", missing[0]
        )
    unknown = sorted(str(name) for name in state if name not in schema)
    if unknown:
        raise ControllerStateError(
            f"{owner}: unknown field (expected the fields {sorted(schema)})", unknown[0]
        )
    out = {}
    for name, field in schema.items():
        value = state[name]
        if not isinstance(value, (np.ndarray, np.generic)):
            raise ControllerStateError(
                f"{owner}: expected a numpy array of {field.dtype} {field.shape}, got "
                f"{type(value).__name__}",
                name,
            )
        if value.dtype != field.dtype:
            raise ControllerStateError(
                f"{owner}: expected dtype {field.dtype}, got {value.dtype}", name
            )
        if value.shape != field.shape:
            raise ControllerStateError(
                f"{owner}: expected shape {field.shape}, got {value.shape}", name
            )
        if field.kind == "float" and not np.isfinite(value).all():
            raise ControllerStateError(f"{owner}: holds a non-finite value", name)
        out[name] = np.array(value, copy=True)
    for name, field in schema.items():
        if name.endswith("_set") and field.kind == "bool":
            base = name[: -len("_set")]
            if base in out and not bool(out[name]) and np.any(out[base] != 0):
                raise ControllerStateError(
                    f"{owner}: holds values while {name!r} is false (an unset value is zero)",
                    base,
                )
    return out


def optional_field(value: np.ndarray | None, size: int = 6) -> tuple[np.ndarray, bool]:
    """``(array, is_set)`` for an optional array (zeros when it is None)."""
    if value is None:
        return np.zeros(size), False
    return np.array(value, dtype=float), True
