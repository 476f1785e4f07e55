"""Frozen parameter dataclasses that read and write themselves as TOML.

Every physical number of the library lives in exactly one frozen dataclass derived from
:class:`Params`. Each field is declared with :func:`quantity` (a scalar with an SI unit), or
:func:`array_field` (an array with an SI unit, its shape fixed or of any length on an axis), or
:func:`integer`, or :func:`option` (anything else: strings, booleans, a nested parameter group,
or an array of tables, a field typed ``tuple[SomeParams, ...]``). The declaration carries the
unit and the allowed range, so that validation, TOML reading and writing, and the documentation
printed by the command line all come from one place.

Reading (:meth:`Params.from_dict`, :meth:`Params.from_toml`) rejects unknown keys and missing
keys (unless the field has a default), converts ``"<number> <unit>"`` strings, and raises
:class:`~stewart_pin.errors.ParameterError` naming the dotted field path. Writing
(:meth:`Params.to_toml`) is atomic.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import tomli_w

try:  # Python 3.11+
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser from PyPI
    import tomli as tomllib  # type: ignore[no-redef]

from .._atomic import atomic_write_text
from .._text import read_user_text
from ..errors import ConfigFileError, ParameterError
from .units import convert_to_si

__all__ = [
    "Params", "quantity", "array_field", "option", "integer", "MISSING", "read_toml", "unit_label",
]  # fmt: skip

MISSING = dataclasses.MISSING
_TYPE_WORDS = {bool: "true or false", str: "a string"}
P = TypeVar("P", bound="Params")


def quantity(
    default: float | Any = MISSING,
    *,
    unit: str,
    doc: str,
    min: float | None = None,  # noqa: A002
    max: float | None = None,  # noqa: A002
    min_exclusive: bool = False,
    max_exclusive: bool = False,
    allow_inf: bool = False,
) -> Any:
    """A scalar physical quantity in ``unit`` (SI, or mA for valve currents).

    A default of None makes the field optional (None: not given; the owner says what that
    means); ``allow_inf`` admits +-infinity (``inf`` in TOML) within the bounds.
    """
    meta = {
        "kind": "quantity",
        "unit": unit,
        "doc": doc,
        "min": min,
        "max": max,
        "min_exclusive": min_exclusive,
        "max_exclusive": max_exclusive,
        "allow_inf": allow_inf,
    }
    return dataclasses.field(default=default, metadata=meta)


def array_field(
    default: Any = MISSING,
    *,
    shape: tuple[int | None, ...],
    unit: str,
    doc: str,
    allow_empty: bool = False,
) -> Any:
    """A float array (stored as a read-only ``numpy.ndarray``) in ``unit`` of the given shape;
    a None in ``shape`` takes any length on that axis (``(6, None)``: six rows of any length),
    at least one unless ``allow_empty`` (an empty array is then a valid value)."""
    meta = {"kind": "array", "unit": unit, "doc": doc, "shape": shape, "allow_empty": allow_empty}
    if default is MISSING or default is None:  # None: an optional array, not given
        return dataclasses.field(default=default, metadata=meta)
    default_array = np.asarray(default, dtype=float)
    return dataclasses.field(default_factory=lambda: default_array.copy(), metadata=meta)


def option(
    default: Any = MISSING, *, doc: str, choices: tuple | None = None, type: type | None = None  # noqa: A002
) -> Any:
    """A non-numeric field (string, boolean) or a nested :class:`Params` group.

    ``choices`` lists the values allowed; ``type`` (``bool``, ``str``) the one type allowed
    (a bool is not taken for an int, nor an int for a bool).
    """
    meta = {"kind": "option", "doc": doc, "choices": choices, "type": type}
    if isinstance(default, Params):
        value = default
        return dataclasses.field(default_factory=lambda: value, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def integer(
    default: int | Any = MISSING,
    *,
    doc: str,
    min: int | None = None,  # noqa: A002
    max: int | None = None,  # noqa: A002
) -> Any:
    """A whole number (a count, an index) within ``[min, max]``; None as default: optional.
    It has no unit (none is printed in messages, ``--help`` or the documentation)."""
    meta = {"kind": "integer", "doc": doc, "min": min, "max": max, "unit": ""}
    return dataclasses.field(default=default, metadata=meta)


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _shape_matches(shape: tuple[int, ...], expected: tuple[int | None, ...]) -> bool:
    return len(shape) == len(expected) and all(
        e is None or s == e for s, e in zip(shape, expected, strict=True)
    )


def _shape_text(expected: tuple[int | None, ...]) -> str:
    """``(6, n)`` for ``(6, None)``."""
    names = iter("nmkl")
    parts = [str(e) if e is not None else next(names) for e in expected]
    return f"({parts[0]},)" if len(parts) == 1 else f"({', '.join(parts)})"


def unit_label(unit: str | None) -> str:
    """A unit as printed in messages and documentation: "" for none and for the
    dimensionless "1" (a count or a ratio needs no unit after it)."""
    return "" if unit in (None, "", "1") else unit


def _check_not_empty(f: dataclasses.Field, shape: tuple[int, ...], path: str) -> None:
    """A free axis (None in the declared shape) of length 0 refused, unless the field allows
    an empty array."""
    expected = f.metadata["shape"]
    if f.metadata.get("allow_empty") or all(
        e is not None or n > 0 for n, e in zip(shape, expected, strict=True)
    ):
        return
    raise ParameterError(
        f"expected shape {_shape_text(expected)} with at least one entry on its free axis, "
        f"got {shape} (empty)",
        path,
    )


def _params_items(hint: Any) -> type[Params] | None:
    """The item class of a ``tuple[SomeParams, ...]`` field (an array of tables), else None."""
    if typing.get_origin(hint) is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            item = args[0]
            if isinstance(item, type) and issubclass(item, Params):
                return item
    return None


def _missing_message(f: dataclasses.Field) -> str:
    """``missing; <doc> [unit]`` (or ``; one of [...]`` for a field with choices)."""
    doc = f.metadata.get("doc", "")
    unit = unit_label(f.metadata.get("unit"))
    choices = f.metadata.get("choices")
    if unit:
        return f"missing; {doc} [{unit}]"
    if choices:
        return f"missing; {doc}, one of {list(choices)}"
    return f"missing; {doc}"


class Params:
    """Base of every parameter dataclass (subclasses are ``@dataclass(frozen=True)``)."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            kind = f.metadata.get("kind")
            value = getattr(self, f.name)
            if value is None and f.default is None and kind in (
                "quantity", "integer", "array", "option",
            ):  # fmt: skip
                continue  # an optional field not given
            if kind == "quantity":
                self._check_quantity(f, value)
            elif kind == "integer":
                self._check_integer(f, value)
            elif kind == "array":
                try:
                    array = np.array(value, dtype=float)
                except (TypeError, ValueError) as error:  # ragged lists, text
                    shape = _shape_text(f.metadata["shape"])
                    raise ParameterError(
                        f"expected an array of shape {shape} in {f.metadata['unit']}: {error}",
                        f.name,
                    ) from None
                if not _shape_matches(array.shape, f.metadata["shape"]):
                    raise ParameterError(
                        f"expected shape {_shape_text(f.metadata['shape'])}, got {array.shape}",
                        f.name,
                    )
                _check_not_empty(f, array.shape, f.name)
                if not np.all(np.isfinite(array)):
                    raise ParameterError("holds a non-finite value", f.name)
                array.flags.writeable = False
                object.__setattr__(self, f.name, array)
            elif kind == "option":
                choices = f.metadata.get("choices")
                expected = f.metadata.get("type")
                if expected is not None and type(value) is not expected:
                    raise ParameterError(
                        f"expected {_TYPE_WORDS.get(expected, expected.__name__)}, got "
                        f"{value!r}", f.name
                    )  # fmt: skip
                if choices is not None and (
                    value not in choices or isinstance(value, bool) != isinstance(choices[0], bool)
                ):
                    raise ParameterError(f"{value!r} is not one of {list(choices)}", f.name)
        self.validate()

    @staticmethod
    def _check_quantity(f: dataclasses.Field, value: Any) -> None:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
            unit = unit_label(f.metadata["unit"])
            raise ParameterError(
                f"expected a {'number in ' + unit if unit else 'plain number'}, got "
                f"{type(value).__name__}", f.name
            )  # fmt: skip
        if math.isnan(value) or (math.isinf(value) and not f.metadata.get("allow_inf")):
            raise ParameterError(f"must be finite, got {value}", f.name)
        lo, hi = f.metadata["min"], f.metadata["max"]
        unit = unit_label(f.metadata["unit"])
        if lo is not None:
            bad = value <= lo if f.metadata["min_exclusive"] else value < lo
            if bad:
                op = ">" if f.metadata["min_exclusive"] else ">="
                bound = f"{op} {lo} {unit}".rstrip()
                raise ParameterError(f"must be {bound}, got {value}", f.name)
        if hi is not None:
            bad = value >= hi if f.metadata["max_exclusive"] else value > hi
            if bad:
                op = "<" if f.metadata["max_exclusive"] else "<="
                bound = f"{op} {hi} {unit}".rstrip()
                raise ParameterError(f"must be {bound}, got {value}", f.name)

    @staticmethod
    def _check_integer(f: dataclasses.Field, value: Any) -> None:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ParameterError(f"expected a whole number, got {value!r}", f.name)
        lo, hi = f.metadata["min"], f.metadata["max"]
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            span = f"[{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]"
            raise ParameterError(f"must be a whole number in {span}, got {value}", f.name)

    def validate(self) -> None:
        """Cross-field checks; subclasses raise :class:`ParameterError` naming the field."""

    # ------------------------------------------------------------------ dict / TOML
    def to_dict(self) -> dict[str, Any]:
        """A plain, TOML-ready dictionary (numbers in SI units, arrays as nested lists)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, Params):
                out[f.name] = value.to_dict()
            elif isinstance(value, tuple) and value and isinstance(value[0], Params):
                out[f.name] = [item.to_dict() for item in value]
            elif isinstance(value, np.ndarray):
                out[f.name] = value.tolist()
            elif value is None:
                continue
            elif isinstance(value, tuple):
                out[f.name] = list(value)
            else:
                out[f.name] = value
        return out

    @classmethod
    def from_dict(cls: type[P], data: Any, prefix: str = "") -> P:
        """Build from a dictionary as read from TOML; raises :class:`ParameterError`."""
        if not isinstance(data, dict):
            raise ParameterError(
                f"expected a table of {cls.__name__} fields, got {type(data).__name__}", prefix
            )
        data = cls._preprocess(dict(data), prefix)
        fields = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - set(fields))
        if unknown:
            raise ParameterError(
                f"unknown key(s) {unknown}; allowed: {sorted(fields)}",
                _join(prefix, unknown[0]),
            )
        hints = typing.get_type_hints(cls)
        kwargs: dict[str, Any] = {}
        for name, f in fields.items():
            path = _join(prefix, name)
            if name not in data:
                if f.default is MISSING and f.default_factory is MISSING:
                    raise ParameterError(_missing_message(f), path)
                continue
            kwargs[name] = cls._read_value(f, hints.get(name), data[name], path)
        try:
            return cls(**kwargs)
        except ParameterError as error:
            if prefix and error.field and not error.field.startswith(prefix):
                raise type(error)(
                    str(error).split(": ", 1)[-1], _join(prefix, error.field)
                ) from None
            raise

    @classmethod
    def _preprocess(cls, data: dict[str, Any], prefix: str) -> dict[str, Any]:
        """Hook for subclasses that accept an alternative form of their table."""
        return data

    @staticmethod
    def _read_value(f: dataclasses.Field, hint: Any, raw: Any, path: str) -> Any:
        kind = f.metadata.get("kind")
        if kind == "quantity":
            return convert_to_si(raw, f.metadata["unit"], path)
        if kind == "array":
            shape = _shape_text(f.metadata["shape"])
            try:
                cells = np.array(raw, dtype=object)
            except Exception as error:  # noqa: BLE001 - numpy's many complaints on odd input
                raise ParameterError(f"expected an array of shape {shape}: {error}", path) from None
            if not _shape_matches(cells.shape, f.metadata["shape"]):
                raise ParameterError(f"expected shape {shape}, got {cells.shape}", path)
            _check_not_empty(f, cells.shape, path)
            array = np.empty(cells.shape)
            for index in np.ndindex(cells.shape):  # each cell named in an error: "centre[1]"
                where = path + "".join(f"[{i}]" for i in index)
                array[index] = convert_to_si(cells[index], f.metadata["unit"], where)
            return array
        if isinstance(hint, type) and issubclass(hint, Params):
            return raw if isinstance(raw, hint) else hint.from_dict(raw, path)
        item = _params_items(hint)
        if item is not None:  # an array of tables
            if isinstance(raw, (str, bytes, dict)) or not isinstance(raw, (list, tuple)):
                raise ParameterError(
                    f"expected an array of tables ({item.__name__}), got {type(raw).__name__}",
                    path,
                )
            return tuple(
                one if isinstance(one, item) else item.from_dict(one, f"{path}[{i}]")
                for i, one in enumerate(raw)
            )
        return raw

    @classmethod
    def from_toml(cls: type[P], path: str | Path, table: str | None = None) -> P:
        """Read from a TOML file (optionally one of its tables)."""
        data = read_toml(path)
        if table is not None:
            if table not in data:
                raise ParameterError(f"no [{table}] table in {path}", table)
            data = data[table]
        return cls.from_dict(data, table or "")

    def to_toml(self, path: str | Path) -> Path:
        """Write atomically as TOML; returns the path."""
        return atomic_write_text(path, tomli_w.dumps(self.to_dict()))

    def to_toml_string(self) -> str:
        """The TOML text of these parameters."""
        return tomli_w.dumps(self.to_dict())

    def replace(self: P, **changes: Any) -> P:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def describe(cls) -> list[tuple[str, str, str]]:
        """(field, unit, description) for every field, for documentation and ``--help``
        (the unit "" for an integer, an option or a nested group)."""
        return [
            (f.name, f.metadata.get("unit", ""), f.metadata.get("doc", ""))
            for f in dataclasses.fields(cls)
        ]

    def __eq__(self, other: object) -> bool:
        if type(self) is not type(other):
            return NotImplemented
        for f in dataclasses.fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray):
                if not np.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True

    def __hash__(self) -> int:
        return hash(self.to_toml_string())


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file (UTF-8); raises :class:`ConfigFileError` with the file and the reason:
    unreadable, binary, not UTF-8, or the parser's message."""
    path = Path(path)
    text = read_user_text(path, ConfigFileError, "TOML file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigFileError(f"{path} is not valid TOML: {error}") from None
