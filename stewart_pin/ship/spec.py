"""Build any ship-motion source from a small dict / TOML table.

=============== ================================================================================
``type``        keys (units as ``"<number> <unit>"`` strings or bare SI numbers)
=============== ================================================================================
``rest``        (none): the ship at rest
``scenario``    ``name`` (roll-sine, heave-sine, heave-spectrum, roll-spectrum), ``seed``
``sine``        ``dof``, ``amplitude``, ``frequency`` [Hz], ``phase``; or ``components = [...]``
``irregular``   ``spectrum`` (table), ``rao`` (table), ``heading``, ``seed``, ``components``,
                ``omega_min``, ``omega_max`` [rad/s]
``recorded``    ``path`` (CSV, see :mod:`stewart_pin.ship.recorded`), ``time_shift``,
                ``extrapolate`` (error, hold)
``harmonic``    ``omegas``, ``amplitudes`` (6 x n), ``phases`` (6 x n), SI numbers
=============== ================================================================================

Every type also takes ``ramp`` (C2 start ramp duration, default 0 s) and ``centre`` (the point of
the ship frame the coordinates describe, default ``[0, 0, 0]`` m). ``motion_from_spec(m.to_spec())``
rebuilds ``m``. Each type's table is read by its source's ``Params`` (a
:class:`~stewart_pin.ship.ship_params.MotionParams` dataclass: units, bounds and docs declared
once); a bad spec raises :class:`~stewart_pin.errors.ShipSpecError` (a
:class:`~stewart_pin.errors.ShipMotionError`) naming the dotted key (``ship_motion.spectrum.hs``).

The types are the names of :data:`MOTION_TYPES`, a :class:`~stewart_pin.registry.Registry` of
:class:`~stewart_pin.ship.motion.ShipMotion` classes. A new source is one class (its
``type_name``, its ``Params``, ``_coordinates``, ``from_params`` and ``params``) and one
:func:`register_motion` call; an installed package adds one through the
``stewart_pin.ship_motions`` entry-point group, whose object is the class::

    [project.entry-points."stewart_pin.ship_motions"]
    my-sea = "my_package.sea:MySeaMotion"

Example TOML::

    [ship_motion]
    type = "irregular"
    heading = "150 deg"
    seed = 7
    spectrum = { type = "jonswap", hs = "2.5 m", tp = "9 s", gamma = 3.3 }
    rao = { type = "mss" }    # the MSS supply vessel shipped with the package; or path = "..."
    centre = [5.0, 0.0, 4.0]
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import ParameterError, PluginError, ShipMotionError, ShipSpecError
from ..params.base import read_toml
from ..registry import Registry
from .harmonic import HarmonicMotion, SineMotion
from .irregular import IrregularMotion
from .motion import RestMotion, ShipMotion
from .recorded import RecordedMotion
from .scenarios import PaperScenario
from .ship_params import MotionParams

__all__ = ["motion_from_spec", "motion_from_toml", "MOTION_TYPES", "register_motion"]


def _function(cls: type, name: str) -> Any:
    """The function behind a class's method (a classmethod's too)."""
    method = getattr(cls, name)
    return getattr(method, "__func__", method)


def _check(name: str, value: Any) -> type[ShipMotion]:
    if not (isinstance(value, type) and issubclass(value, ShipMotion)):
        raise PluginError(f"ship-motion source {name!r}: expected a ShipMotion subclass, got "
                          f"{value!r}")  # fmt: skip
    if getattr(value, "__abstractmethods__", None):
        raise PluginError(f"ship-motion source {name!r}: {value.__name__} leaves "
                          f"{sorted(value.__abstractmethods__)} abstract")  # fmt: skip
    if value.type_name != name:
        raise PluginError(f"ship-motion source {name!r}: its type_name is {value.type_name!r}")
    if not (isinstance(value.Params, type) and issubclass(value.Params, MotionParams)):
        raise PluginError(f"ship-motion source {name!r}: its Params must be a MotionParams "
                          "subclass")  # fmt: skip
    if value.random and "seed" not in {f.name for f in dataclasses.fields(value.Params)}:
        raise PluginError(f"ship-motion source {name!r}: {value.__name__} is random but its "
                          "Params has no seed field")  # fmt: skip
    for method in ("from_params", "params"):
        if _function(value, method) is _function(ShipMotion, method):
            raise PluginError(f"ship-motion source {name!r}: {value.__name__} does not "
                              f"implement {method}")  # fmt: skip
    return value


MOTION_TYPES: Registry[type[ShipMotion]] = Registry(
    "ship-motion source", "stewart_pin.ship_motions", _check
)
"""Every ship-motion source type: the library's, those registered at run time, and plugins."""


def register_motion(cls: type[ShipMotion], *, replace: bool = False) -> type[ShipMotion]:
    """Register a source class under its ``type_name``; usable as a class decorator.

    Raises:
        PluginError: the name is taken (unless ``replace``) or the class is malformed.
    """
    return MOTION_TYPES.register(cls.type_name, cls, replace=replace)


# the library's sources: one line each
for _source in (RestMotion, PaperScenario, SineMotion, IrregularMotion, RecordedMotion,
                HarmonicMotion):  # fmt: skip
    register_motion(_source)
del _source


def motion_from_spec(spec: Mapping[str, Any] | ShipMotion, path: str = "") -> ShipMotion:
    """The ship-motion source a spec describes (a :class:`ShipMotion` passes through); errors
    name ``path.<key>``."""
    if isinstance(spec, ShipMotion):
        return spec
    if not isinstance(spec, Mapping):
        raise ShipSpecError(
            f"expected a table describing a ship-motion source, got {type(spec).__name__}", path
        )
    where = f"{path}.type" if path else "type"
    kind = spec.get("type")
    if kind is None:
        raise ShipSpecError(f"missing; one of {list(MOTION_TYPES.names())}", where)
    try:
        if not isinstance(kind, str):
            raise KeyError(kind)
        cls = MOTION_TYPES.get(kind)
    except KeyError:
        raise ShipSpecError(MOTION_TYPES.unknown(kind), where) from None
    try:
        return cls.from_spec(spec, path)
    except (ShipMotionError, ParameterError):
        raise
    except (TypeError, ValueError) as error:  # anything unforeseen still names the spec
        raise ShipSpecError(f"invalid {kind} spec: {error}", path) from None


def motion_from_toml(file: str | Path, table: str | None = "ship_motion") -> ShipMotion:
    """A source from a TOML file's ``[table]`` (or the whole file with ``table=None``)."""
    data = read_toml(file)
    if table is not None:
        if table not in data:
            raise ShipMotionError(f"{file}: no [{table}] table")
        data = data[table]
    return motion_from_spec(data, table or "")
