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
rebuilds ``m``. A bad spec raises :class:`~stewart_pin.errors.ShipMotionError` naming the key.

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

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import ShipMotionError
from ..params.base import read_toml
from . import _spec
from .harmonic import HarmonicMotion, SineMotion
from .irregular import IrregularMotion
from .motion import RestMotion, ShipMotion, common_options
from .recorded import RecordedMotion
from .scenarios import PaperScenario

__all__ = ["motion_from_spec", "motion_from_toml", "MOTION_TYPES"]


def _rest(spec: Mapping[str, Any], path: str) -> RestMotion:
    _spec.check_keys(spec, ("type", "ramp", "centre"), path)
    return RestMotion(**common_options(spec, path))


MOTION_TYPES = {
    "rest": _rest,
    "scenario": PaperScenario.from_spec,
    "sine": SineMotion.from_spec,
    "irregular": IrregularMotion.from_spec,
    "recorded": RecordedMotion.from_spec,
    "harmonic": HarmonicMotion.from_spec,
}


def motion_from_spec(spec: Mapping[str, Any] | ShipMotion, path: str = "") -> ShipMotion:
    """The ship-motion source a spec describes (a :class:`ShipMotion` passes through)."""
    if isinstance(spec, ShipMotion):
        return spec
    spec = _spec.as_mapping(spec, path, "a ship-motion source")
    kind = _spec.choice(spec, "type", tuple(MOTION_TYPES), path)
    try:
        return MOTION_TYPES[kind](spec, path)
    except ShipMotionError:
        raise
    except (TypeError, ValueError) as error:  # anything unforeseen still names the spec
        raise _spec.fail(path, f"invalid {kind} spec: {error}") from None


def motion_from_toml(file: str | Path, table: str | None = "ship_motion") -> ShipMotion:
    """A source from a TOML file's ``[table]`` (or the whole file with ``table=None``)."""
    data = read_toml(file)
    if table is not None:
        if table not in data:
            raise ShipMotionError(f"{file}: no [{table}] table")
        data = data[table]
    return motion_from_spec(data, table or "")
