"""Recorded ship motion: a CSV time series, interpolated by C2 cubic splines.

File layout (UTF-8 text, comma separated):

* lines starting with ``#`` and blank lines are ignored;
* the first other line is the header; the columns may come in any order and extra columns are
  ignored, but these seven are required:

  ========== ======================================================
  column     meaning
  ========== ======================================================
  time_s     time [s], strictly increasing
  x_m        x of the ship frame origin in the world [m]  (z down)
  y_m        y [m]
  z_m        z [m], positive down
  roll_deg   roll [deg]  -- or ``roll_rad`` [rad]
  pitch_deg  pitch [deg] -- or ``pitch_rad`` [rad]
  yaw_deg    yaw [deg]   -- or ``yaw_rad`` [rad]
  ========== ======================================================

  (the coordinates of the source's centre, which is the ship frame origin unless a ``centre``
  is given; angles Z-Y-X as everywhere in the library).

Angles are unwrapped in time (a yaw stepping from 359 deg to 1 deg is a 2 deg turn). Each
coordinate is a ``scipy.interpolate.CubicSpline`` (not-a-knot ends) through the samples:
it reproduces the samples exactly and is C2, so the acceleration is continuous. The source's
time ``t`` reads the recording at ``t + time_shift`` (default: the first recorded time, so
``t = 0`` is the start of the record). Outside the record, ``extrapolate = "error"`` (default)
raises :class:`~stewart_pin.errors.ShipMotionError`; ``"hold"`` keeps the end pose at rest.

Any malformed file raises :class:`~stewart_pin.errors.RecordedMotionError` naming the file, the
line and the column.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from .._atomic import atomic_write_text
from .._text import read_user_text
from ..errors import RecordedMotionError, ShipMotionError
from ..params.base import option, quantity
from .motion import DOFS, ShipMotion
from .ship_params import MotionParams

__all__ = ["RecordedMotion", "RecordedParams", "read_motion_csv", "write_motion_csv"]

_LINEAR = ("x", "y", "z")
_ANGULAR = ("roll", "pitch", "yaw")


def read_motion_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Times (n,) [s] and coordinates (n, 6) [m, rad] of a motion CSV (layout above)."""
    path = Path(path)
    text = read_user_text(path, RecordedMotionError, "motion CSV")
    rows = [
        (number, line)
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not rows:
        raise RecordedMotionError(f"{path}: no header line (expected columns time_s, x_m, ...)")
    header_line, header_text = rows[0]
    header = [h.strip() for h in _cells(path, header_line, header_text)]
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise RecordedMotionError(f"{path}:{header_line}: column {dup!r} appears twice")
    columns: list[tuple[str, int, float]] = [
        ("time_s", _column(path, header_line, header, "time_s"), 1.0)
    ]
    for dof in _LINEAR:
        name = f"{dof}_m"
        columns.append((name, _column(path, header_line, header, name), 1.0))
    for dof in _ANGULAR:
        have = [n for n in (f"{dof}_deg", f"{dof}_rad") if n in header]
        if not have:
            raise RecordedMotionError(
                f"{path}:{header_line}: missing column {dof}_deg (or {dof}_rad); the header "
                f"has {header}; required: time_s, x_m, y_m, z_m, roll_deg|roll_rad, "
                "pitch_deg|pitch_rad, yaw_deg|yaw_rad"
            )
        if len(have) == 2:
            raise RecordedMotionError(
                f"{path}:{header_line}: both {dof}_deg and {dof}_rad given; keep one"
            )
        factor = math.pi / 180.0 if have[0].endswith("_deg") else 1.0
        columns.append((have[0], header.index(have[0]), factor))
    data = np.empty((len(rows) - 1, 7))
    for r, (number, line) in enumerate(rows[1:]):
        cells = _cells(path, number, line)
        if len(cells) != len(header):
            raise RecordedMotionError(
                f"{path}:{number}: {len(cells)} fields, the header has {len(header)}"
            )
        for c, (name, index, factor) in enumerate(columns):
            cell = cells[index].strip()
            try:
                value = float(cell)
            except ValueError:
                raise RecordedMotionError(
                    f"{path}:{number}: column {name}: {cell!r} is not a number"
                ) from None
            if not math.isfinite(value):
                raise RecordedMotionError(
                    f"{path}:{number}: column {name}: non-finite value {cell!r}"
                )
            data[r, c] = value * factor
    if len(data) < 2:
        raise RecordedMotionError(f"{path}: needs at least 2 samples, has {len(data)}")
    steps = np.diff(data[:, 0])
    if np.any(steps <= 0.0):
        i = int(np.argmax(steps <= 0.0))
        raise RecordedMotionError(
            f"{path}:{rows[i + 2][0]}: column time_s: time {data[i + 1, 0]!r} does not increase "
            f"(previous sample {data[i, 0]!r} on line {rows[i + 1][0]}); time must be strictly "
            "increasing"
        )
    return data[:, 0].copy(), data[:, 1:].copy()


def _cells(path: Path, number: int, line: str) -> list[str]:
    """The comma-separated cells of one line (strict quoting: an unclosed quote is an error)."""
    try:
        return next(csv.reader([line], strict=True))
    except csv.Error as error:
        raise RecordedMotionError(f"{path}:{number}: {error}") from None


def _column(path: Path, line: int, header: list[str], name: str) -> int:
    if name not in header:
        raise RecordedMotionError(
            f"{path}:{line}: missing column {name!r}; the header has {header}; required: "
            "time_s, x_m, y_m, z_m, roll_deg|roll_rad, pitch_deg|pitch_rad, yaw_deg|yaw_rad"
        )
    return header.index(name)


def write_motion_csv(
    path: str | Path, times, coordinates, *, angles: str = "deg", comment: str = ""
) -> Path:
    """Write times (n,) [s] and coordinates (n, 6) [m, rad] in the layout above (atomic)."""
    if angles not in ("deg", "rad"):
        raise ShipMotionError(f"angles: {angles!r} is not one of ['deg', 'rad']")
    t = np.asarray(times, dtype=float).reshape(-1)
    q = np.asarray(coordinates, dtype=float).reshape(len(t), 6)
    factor = 180.0 / math.pi if angles == "deg" else 1.0
    out = io.StringIO()
    for line in comment.splitlines():
        out.write(f"# {line}\n")
    names = ["time_s", "x_m", "y_m", "z_m"] + [f"{d}_{angles}" for d in _ANGULAR]
    out.write(",".join(names) + "\n")
    for ti, qi in zip(t, q, strict=True):
        values = [ti, *qi[:3], *(qi[3:] * factor)]
        out.write(",".join(repr(float(v)) for v in values) + "\n")
    return atomic_write_text(path, out.getvalue())


@dataclass(frozen=True, eq=False, kw_only=True)
class RecordedParams(MotionParams):
    """The spec of a :class:`RecordedMotion` read from a CSV file (layout above)."""

    path: str = option(doc="the motion CSV file", type=str)
    time_shift: float | None = quantity(
        None, unit="s", doc="the recording's time at t = 0 (none: its first sample's)"
    )
    extrapolate: str = option("error", doc="outside the record: raise an error, or hold the "
                              "end pose", choices=("error", "hold"), type=str)  # fmt: skip


class RecordedMotion(ShipMotion):
    """A recorded time series of the six coordinates, C2 cubic-spline interpolated."""

    type_name = "recorded"
    Params = RecordedParams

    def __init__(
        self,
        times,
        coordinates,
        *,
        time_shift: float | None = None,
        extrapolate: str = "error",
        path: str | None = None,
        ramp: float = 0.0,
        centre: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        super().__init__(ramp=ramp, centre=centre)
        t = np.asarray(times, dtype=float).reshape(-1)
        q = np.asarray(coordinates, dtype=float)
        if q.shape != (len(t), 6):
            raise RecordedMotionError(f"coordinates must be ({len(t)}, 6), got {q.shape}")
        if len(t) < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
            raise RecordedMotionError("times must be finite, strictly increasing, >= 2 samples")
        if not np.all(np.isfinite(q)):
            raise RecordedMotionError("coordinates hold a non-finite value")
        if extrapolate not in ("error", "hold"):
            raise ShipMotionError(f"extrapolate: {extrapolate!r} is not one of ['error', 'hold']")
        q = q.copy()
        q[:, 3:] = np.unwrap(q[:, 3:], axis=0)
        self.times, self.samples = t, q
        self.time_shift = float(t[0] if time_shift is None else time_shift)
        self.extrapolate = extrapolate
        self.path = path
        self._spline = CubicSpline(t, q, axis=0, bc_type="not-a-knot")
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)

    @classmethod
    def from_csv(cls, path: str | Path, **options: Any) -> RecordedMotion:
        times, q = read_motion_csv(path)
        return cls(times, q, path=str(path), **options)

    @property
    def duration(self) -> float:
        """Length of the record [s]."""
        return float(self.times[-1] - self.times[0])

    @property
    def time_range(self) -> tuple[float, float]:
        """Source times ``t`` covered by the record [s]."""
        return (float(self.times[0] - self.time_shift), float(self.times[-1] - self.time_shift))

    def _coordinates(self, times: np.ndarray):
        tr = times + self.time_shift
        lo, hi = self.times[0], self.times[-1]
        outside = (tr < lo - 1e-12) | (tr > hi + 1e-12)
        if np.any(outside) and self.extrapolate == "error":
            bad = float(times[np.argmax(outside)])
            start, end = self.time_range
            raise ShipMotionError(
                f"recorded motion{f' {self.path}' if self.path else ''}: t = {bad} s is outside "
                f"the record [{start}, {end}] s; use extrapolate = 'hold' to hold the end pose"
            )
        tc = np.clip(tr, lo, hi)
        q, qd, qdd = self._spline(tc), self._d1(tc), self._d2(tc)
        if np.any(outside):
            qd[outside] = 0.0
            qdd[outside] = 0.0
        return q, qd, qdd

    @classmethod
    def from_params(cls, params: RecordedParams) -> RecordedMotion:
        return cls.from_csv(Path(params.path).expanduser(), time_shift=params.time_shift,
                            extrapolate=params.extrapolate, ramp=params.ramp,
                            centre=params.centre)  # fmt: skip

    def params(self) -> RecordedParams:
        if self.path is None:
            raise ShipMotionError(
                "a recorded motion built from arrays has no spec; write it "
                "with write_motion_csv and load it with from_csv"
            )
        return RecordedParams(**self.common_params(), path=self.path, time_shift=self.time_shift,
                              extrapolate=self.extrapolate)  # fmt: skip


assert DOFS == _LINEAR + _ANGULAR
