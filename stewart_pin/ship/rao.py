"""Vessel motion RAOs (response amplitude operators): tables, the MSS loader, closed forms.

Conventions (those of the MSS supply-vessel data, confirmed from the data itself, see below):

* A regular wave of amplitude ``a`` and phase ``eps`` has the elevation (positive **up**)
  ``zeta(t) = a cos(omega t + eps)`` at the RAO reference point. Coordinate ``k`` responds as
  ``q_k(t) = a |H_k| cos(omega t + eps + arg H_k)``: a complex ``H_k = |H_k| exp(i phase)``,
  a phase *lead* is positive.
* Coordinates: surge, sway, heave (m per m of wave amplitude), roll, pitch, yaw (rad per m),
  in ship axes x forward, y starboard, z **down** (so a ship riding long waves has
  ``H_heave -> -1``), roll positive starboard down, pitch positive bow up.
* Heading ``beta``: the direction the waves travel *to*, measured from the bow towards
  starboard: 0 following seas, 90 deg waves running to starboard (coming from port),
  180 deg head seas. Waves and ship headings ``beta`` and ``-beta`` are mirror images: surge,
  heave and pitch are equal, sway, roll and yaw change sign (phase + pi).

What the MSS data shows (``tests/ship/test_rao.py`` checks each): heave phase is pi at low
frequency for every heading (z down); at 0 deg surge and pitch lag the elevation by pi/2 with
``|pitch| -> k = omega^2 / g``, the long-wave slope, as for waves running to +x; at 90 deg sway
lags by pi/2 and roll leads by pi/2, as for waves running to +y; the beam-sea roll phase
*decreases* through the resonance near 0.66 rad/s, which fixes the ``cos(omega t + phase)``
sign; amplitudes at ``beta`` and ``360 - beta`` are equal and the sway/roll/yaw phases differ
by pi.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..errors import ShipMotionError, ShipSpecError
from ..params.base import array_field, integer, option, quantity
from .ship_params import ShipParams

__all__ = [
    "RAO",
    "MotionRAO",
    "ElevationRAO",
    "ClosedFormRAO",
    "RAOAtPoint",
    "RAOSpec",
    "MssRAOSpec",
    "ClosedFormRAOSpec",
    "ElevationRAOSpec",
    "load_mss_rao",
    "transfer_to_point",
    "rao_from_spec",
    "supply_vessel_path",
]

G = 9.81


def transfer_to_point(response: np.ndarray, point) -> np.ndarray:
    """Linear rigid-body transfer of complex responses (6, n) to ``point`` [m], ship axes,
    relative to the reference point: ``u(r) = u + theta x r``; rotations unchanged."""
    r = np.asarray(point, dtype=float)
    out = np.array(response, dtype=complex, copy=True)
    rot = response[3:6]
    out[0] += rot[1] * r[2] - rot[2] * r[1]
    out[1] += rot[2] * r[0] - rot[0] * r[2]
    out[2] += rot[0] * r[1] - rot[1] * r[0]
    return out


class RAO:
    """Base of the RAOs: :meth:`response` gives complex ``H`` (6, n) at ``omega`` (n,)."""

    type_name = ""

    def response(self, omega, heading: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def at_point(self, point) -> RAOAtPoint:
        """The RAOs of the hull point ``point`` [m] (ship axes, from the reference point)."""
        return RAOAtPoint(self, tuple(float(v) for v in point))

    def to_spec(self) -> dict[str, Any]:  # pragma: no cover - abstract
        raise NotImplementedError


@dataclass(frozen=True)
class RAOAtPoint(RAO):
    """Another RAO moved to a hull point by :func:`transfer_to_point`."""

    base: RAO
    point: tuple[float, float, float]

    def response(self, omega, heading: float) -> np.ndarray:
        return transfer_to_point(self.base.response(omega, heading), self.point)

    def to_spec(self) -> dict[str, Any]:
        return {**self.base.to_spec(), "point": list(self.point)}


@dataclass(frozen=True)
class ElevationRAO(RAO):
    """The ship follows the water surface in heave only: ``H_heave = -1`` (z down), others 0.

    The simplest one-DOF transfer; its heave series is minus the wave elevation."""

    type_name = "elevation"

    def response(self, omega, heading: float) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        out = np.zeros((6, len(w)), dtype=complex)
        out[2] = -1.0
        return out

    def to_spec(self) -> dict[str, Any]:
        return {"type": self.type_name}


@dataclass(frozen=True, eq=False)
class MotionRAO(RAO):
    """Tabulated RAOs: ``values[k, i, j]`` complex at ``omegas[i]`` [rad/s], ``headings[j]``
    [rad].

    :meth:`response` interpolates linearly in frequency the amplitude and the phase (unwrapped
    along frequency), and linearly in heading (periodic, the phase difference taken in
    (-pi, pi]). Below the lowest tabulated frequency the lowest row is held; above the highest
    the response is zero.
    """

    omegas: np.ndarray
    headings: np.ndarray
    values: np.ndarray
    source: str = ""
    info: dict = field(default_factory=dict)
    type_name = "table"

    def __post_init__(self) -> None:
        w = np.asarray(self.omegas, dtype=float)
        h = np.mod(np.asarray(self.headings, dtype=float), 2.0 * np.pi)
        v = np.asarray(self.values, dtype=complex)
        if w.ndim != 1 or np.any(np.diff(w) <= 0.0) or w[0] <= 0.0:
            raise ShipMotionError("rao.omegas: must be positive and strictly increasing")
        if v.shape != (6, len(w), len(h)):
            raise ShipMotionError(
                f"rao.values: expected shape (6, {len(w)}, {len(h)}), got {v.shape}"
            )
        if not np.all(np.isfinite(v)):
            raise ShipMotionError("rao.values: hold a non-finite value")
        order = np.argsort(h)
        object.__setattr__(self, "omegas", w)
        object.__setattr__(self, "headings", h[order])
        object.__setattr__(self, "values", v[:, :, order])
        object.__setattr__(self, "_amp", np.abs(self.values))
        object.__setattr__(self, "_phase", np.unwrap(np.angle(self.values), axis=1))

    def _heading_slice(self, heading: float) -> tuple[np.ndarray, np.ndarray]:
        """Amplitude and phase (6, n_omega) at one heading, interpolated."""
        h = self.headings
        beta = float(np.mod(heading, 2.0 * np.pi))
        if len(h) == 1:
            return self._amp[:, :, 0], self._phase[:, :, 0]
        j1 = int(np.searchsorted(h, beta, side="right")) % len(h)
        j0 = (j1 - 1) % len(h)
        span = np.mod(h[j1] - h[j0], 2.0 * np.pi) or 2.0 * np.pi
        s = np.mod(beta - h[j0], 2.0 * np.pi) / span
        amp = (1.0 - s) * self._amp[:, :, j0] + s * self._amp[:, :, j1]
        p0, p1 = self._phase[:, :, j0], self._phase[:, :, j1]
        dp = np.angle(np.exp(1j * (p1 - p0)))
        return amp, p0 + s * dp

    def response(self, omega, heading: float) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        amp, phase = self._heading_slice(heading)
        out = np.zeros((6, len(w)), dtype=complex)
        for k in range(6):
            a = np.interp(w, self.omegas, amp[k], right=0.0)
            p = np.interp(w, self.omegas, phase[k])
            out[k] = a * np.exp(1j * p)
        return out

    def to_spec(self) -> dict[str, Any]:
        if self.source:
            return dict(self.info.get("spec", {"type": "mss", "path": self.source}))
        raise ShipMotionError("a tabulated RAO built in memory has no spec; load it from a file")


def supply_vessel_path() -> Path:
    """The MSS supply vessel's file shipped with the package (``stewart_pin/data/
    mss_supply_vessel/supply.mat``: the MSS toolbox's data, Fossen and Perez, MIT licence,
    ``LICENSE`` beside it); ``rao = { type = "mss" }`` with no ``path`` reads it."""
    return Path(__file__).resolve().parents[1] / "data" / "mss_supply_vessel" / "supply.mat"


def load_mss_rao(path: str | Path | None = None, speed_index: int = 0) -> MotionRAO:
    """Motion RAOs of an MSS vessel file (``vessel.motionRAO``, e.g. the supply vessel).

    Reads ``path`` with :func:`scipy.io.loadmat`; None reads the supply vessel shipped with
    the package (:func:`supply_vessel_path`), and the RAO's spec then names no path (a run
    spec that uses it stays valid on any machine). ``info`` holds the vessel's main
    dimensions (``vessel.main``) as plain floats.
    """
    from scipy.io import loadmat

    packaged = path is None
    path = supply_vessel_path() if packaged else Path(path)
    if not path.is_file():
        why = "no such file" if not path.exists() else "not a regular file"
        raise ShipMotionError(f"rao.path: cannot read MSS file {path}: {why}")
    try:
        data = loadmat(str(path), squeeze_me=True, struct_as_record=False)
    except OSError as error:
        raise ShipMotionError(f"rao.path: cannot read MSS file {path}: {error}") from None
    except Exception as error:  # noqa: BLE001 - scipy raises IndexError, MatReadError, ...
        reason = str(error).strip().splitlines()[0] if str(error).strip() else ""
        raise ShipMotionError(
            f"rao.path: {path} is not a readable MATLAB (v4-v7) file: "
            f"{type(error).__name__}{': ' + reason if reason else ''}"
        ) from None
    if "vessel" not in data:
        raise ShipMotionError(f"rao.path: {path} has no 'vessel' struct (not an MSS vessel file)")
    vessel = data["vessel"]
    try:
        rao = vessel.motionRAO
        omegas = np.asarray(rao.w, dtype=float).reshape(-1)
        headings = np.asarray(vessel.headings, dtype=float).reshape(-1)
        amp = [np.asarray(rao.amp[k], dtype=float) for k in range(6)]
        phase = [np.asarray(rao.phase[k], dtype=float) for k in range(6)]
    except (AttributeError, IndexError, KeyError, TypeError, ValueError) as error:
        raise ShipMotionError(f"rao.path: {path} lacks vessel.motionRAO data: {error}") from None
    values = np.empty((6, len(omegas), len(headings)), dtype=complex)
    for k in range(6):
        a, p = amp[k], phase[k]
        if a.ndim == 3:
            if not 0 <= speed_index < a.shape[2]:
                raise ShipMotionError(f"rao.speed_index: {speed_index} outside 0..{a.shape[2] - 1}")
            a, p = a[:, :, speed_index], p[:, :, speed_index] if p.ndim == 3 else p
        expected = (len(omegas), len(headings))
        if a.shape != expected or p.shape != expected:
            raise ShipMotionError(
                f"rao.path: {path}: vessel.motionRAO amp{{{k + 1}}} and phase{{{k + 1}}} have "
                f"shapes {a.shape} and {p.shape}, expected (frequencies, headings) = {expected}"
            )
        values[k] = a * np.exp(1j * p)
    spec: dict[str, Any] = {"type": "mss", "speed_index": speed_index}
    if not packaged:
        spec["path"] = str(path)
    info: dict[str, Any] = {"spec": spec}
    main = getattr(vessel, "main", None)
    if main is not None:
        for name in getattr(main, "_fieldnames", []):
            value = getattr(main, name)
            if isinstance(value, str):
                info[name] = value
            else:
                try:
                    arr = np.asarray(value, dtype=float)
                except (TypeError, ValueError):  # a nested struct or text: not a dimension
                    continue
                info[name] = float(arr) if arr.ndim == 0 else arr.tolist()
    return MotionRAO(omegas, headings, values, source=str(path), info=info)


def _slope_average(x: np.ndarray) -> np.ndarray:
    """``3 (sin x - x cos x) / x^3``: the mean wave slope over a waterline of half-width
    ``x / k``, 1 for long waves (series below 1e-3)."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 1e-3
    xs = np.where(small, 1.0, x)
    exact = 3.0 * (np.sin(xs) - xs * np.cos(xs)) / xs**3
    return np.where(small, 1.0 - x**2 / 10.0, exact)


def _sinc(x: np.ndarray) -> np.ndarray:
    return np.sinc(np.asarray(x) / np.pi)


@dataclass(frozen=True)
class ClosedFormRAO(RAO):
    """Heave, pitch and roll RAOs of a vessel from its main dimensions, at zero speed.

    Heave and pitch: Jensen, Mansour & Olsen, "Estimation of ship motions using closed-form
    expressions", Ocean Engineering 31 (2004) 61-85: a homogeneously loaded box of length L,
    draught T and breadth ``C_B B``, uncoupled heave and pitch, with (``k = omega^2 / g``,
    ``k_e = k |cos beta|``, ``kappa = exp(-k_e T)``)

        A = 2 sin(k C_B B / 2) exp(-k T),   f = sqrt((1 - k T)^2 + (A^2 / (k C_B B))^2)
        F = kappa f sin(k_e L / 2) / (k_e L / 2)
        G = kappa f k_e 3 (sin s - s cos s) / s^3,   s = k_e L / 2
        eta = 1 / (1 - 2 k T + i A^2 / (k C_B B))          (complex: the paper's |eta| with
                                                             the oscillator's phase)
        H_heave = -eta F  (z down),   H_pitch = -i sign(cos beta) eta G

    Roll (a one-DOF damped oscillator, not Jensen's roll model): natural frequency
    ``omega_4 = sqrt(g GM_T) / r_44`` (or ``2 pi / roll_period``), damping ratio ``zeta_4``,
    excited by the long-wave slope averaged over the waterline breadth:

        H_roll = i k sin(beta) S(k |sin beta| B / 2) / (1 - (w/w4)^2 + 2 i zeta_4 w/w4)

    with ``S(x) = 3 (sin x - x cos x) / x^3``. Surge, sway and yaw are zero.

    Limits: zero forward speed (the paper's Froude-number terms drop out), a box-like hull
    (L/B about 3-8, B/T 2-5, C_B 0.5-0.9 in the paper's checks), linear waves, no coupling.
    The roll is only as good as ``zeta_4`` (viscous, amplitude dependent; 0.05-0.15 for a hull
    with bilge keels is typical; fitting the MSS supply vessel's beam-sea peak needs about 0.4)
    and ``r_44`` (0.35-0.45 B including added inertia; default 0.4 B). The roll excitation
    ignores diffraction and the draught's pressure decay, so it overestimates short waves.
    """

    length: float
    beam: float
    draft: float
    block_coefficient: float
    gm: float
    roll_radius_of_gyration: float | None = None
    roll_period: float | None = None
    roll_damping_ratio: float = 0.1
    type_name = "closed-form"

    def __post_init__(self) -> None:
        ClosedFormRAOSpec(  # the bounds are declared once, in the spec
            type=ClosedFormRAOSpec.type_name,
            **{f.name: getattr(self, f.name) for f in dataclasses.fields(self)},
        )

    @property
    def roll_natural_frequency(self) -> float:
        """``omega_4`` [rad/s]."""
        if self.roll_period is not None:
            return 2.0 * np.pi / self.roll_period
        radius = self.roll_radius_of_gyration or 0.4 * self.beam
        return math.sqrt(G * self.gm) / radius

    @property
    def heave_natural_frequency(self) -> float:
        """``sqrt(g / (2 T))`` [rad/s], Jensen et al.'s heave/pitch resonance."""
        return math.sqrt(G / (2.0 * self.draft))

    def response(self, omega, heading: float) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        k = np.maximum(w**2 / G, 1e-12)
        cb, sb = math.cos(heading), math.sin(heading)
        L, T, b_eff = self.length, self.draft, self.block_coefficient * self.beam
        ke = k * abs(cb)
        kappa = np.exp(-ke * T)
        A = 2.0 * np.sin(k * b_eff / 2.0) * np.exp(-k * T)
        f = np.sqrt((1.0 - k * T) ** 2 + (A**2 / (k * b_eff)) ** 2)
        s = ke * L / 2.0
        F = kappa * f * _sinc(s)
        Gp = kappa * f * ke * _slope_average(s)
        eta = 1.0 / (1.0 - 2.0 * k * T + 1j * A**2 / (k * b_eff))
        out = np.zeros((6, len(w)), dtype=complex)
        out[2] = -eta * F
        out[4] = -1j * math.copysign(1.0, cb) * eta * Gp
        r = w / self.roll_natural_frequency
        zeta = self.roll_damping_ratio
        excitation = k * sb * _slope_average(k * abs(sb) * self.beam / 2.0)
        out[3] = 1j * excitation / (1.0 - r**2 + 2j * zeta * r)
        return out

    def to_spec(self) -> dict[str, Any]:
        out = {
            "type": self.type_name,
            "length": self.length,
            "beam": self.beam,
            "draft": self.draft,
            "block_coefficient": self.block_coefficient,
            "gm": self.gm,
            "roll_damping_ratio": self.roll_damping_ratio,
        }
        if self.roll_radius_of_gyration is not None:
            out["roll_radius_of_gyration"] = self.roll_radius_of_gyration
        if self.roll_period is not None:
            out["roll_period"] = self.roll_period
        return out


# ---------------------------------------------------------------------- the specs
@dataclass(frozen=True, eq=False, kw_only=True)
class RAOSpec(ShipParams):
    """The keys of every ``rao`` table; a subclass per RAO type adds its own and builds the RAO.

    ``RAOSpec.from_dict`` reads any RAO type's table (its ``type`` picks the class).
    """

    type: str = option(doc="the RAO type", type=str)
    point: np.ndarray | None = array_field(
        None, shape=(3,), unit="m",
        doc="the hull point the RAOs are moved to (linear transfer), ship axes, from the "
        "reference point; none: the reference point",
    )  # fmt: skip

    type_name: ClassVar[str] = ""

    @classmethod
    def from_dict(cls, data: Any, prefix: str = "") -> RAOSpec:
        """A RAO type's table (on this base, ``type`` picks the class)."""
        if cls is not RAOSpec:
            return super().from_dict(data, prefix)
        if not isinstance(data, Mapping):
            raise ShipSpecError(
                f"expected a table describing vessel RAOs, got {type(data).__name__}", prefix
            )
        kind = data.get("type")
        where = f"{prefix}.type" if prefix else "type"
        if kind is None:
            raise ShipSpecError(f"missing; one of {list(_RAO_SPECS)}", where)
        if not isinstance(kind, str) or kind not in _RAO_SPECS:
            raise ShipSpecError(f"{kind!r} is not one of {list(_RAO_SPECS)}", where)
        return _RAO_SPECS[kind].from_dict(data, prefix)

    def validate(self) -> None:
        if self.type != self.type_name:
            raise ShipSpecError(f"{self.type!r} is not {self.type_name!r}", "type")

    def build(self) -> RAO:
        """The RAO this table describes, moved to ``point`` if one is given."""
        rao = self._build()
        return rao if self.point is None else rao.at_point(self.point)

    def _build(self) -> RAO:  # pragma: no cover - abstract
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """The table, ``point`` last (as :meth:`RAOAtPoint.to_spec` writes it)."""
        out = super().to_dict()
        if "point" in out:
            out["point"] = out.pop("point")
        return out


@dataclass(frozen=True, eq=False, kw_only=True)
class MssRAOSpec(RAOSpec):
    """``{type = "mss", path = ..., speed_index = 0}``: an MSS vessel file's motion RAOs
    (:func:`load_mss_rao`; no ``path``: the supply vessel shipped with the package)."""

    path: str | None = option(None, doc="the MSS vessel file (.mat); none: the supply vessel",
                              type=str)  # fmt: skip
    speed_index: int = integer(0, doc="the forward-speed column of a table that has several",
                               min=0)  # fmt: skip
    type_name: ClassVar[str] = "mss"

    def _build(self) -> MotionRAO:
        file = None if self.path is None else Path(self.path).expanduser()
        return load_mss_rao(file, self.speed_index)


@dataclass(frozen=True, eq=False, kw_only=True)
class ClosedFormRAOSpec(RAOSpec):
    """``{type = "closed-form", length = ..., ...}``: :class:`ClosedFormRAO`'s parameters."""

    length: float = quantity(unit="m", doc="length between perpendiculars L", min=0.0,
                             min_exclusive=True)  # fmt: skip
    beam: float = quantity(unit="m", doc="breadth B", min=0.0, min_exclusive=True)
    draft: float = quantity(unit="m", doc="draught T", min=0.0, min_exclusive=True)
    block_coefficient: float = quantity(unit="1", doc="block coefficient C_B", min=0.0,
                                        min_exclusive=True, max=1.0)  # fmt: skip
    gm: float = quantity(unit="m", doc="transverse metacentric height GM_T", min=0.0,
                         min_exclusive=True)  # fmt: skip
    roll_radius_of_gyration: float | None = quantity(
        None, unit="m", doc="roll radius of gyration r_44, added inertia included (none: 0.4 B)",
        min=0.0, min_exclusive=True,
    )  # fmt: skip
    roll_period: float | None = quantity(
        None, unit="s", doc="natural roll period (instead of r_44)", min=0.0, min_exclusive=True
    )
    roll_damping_ratio: float = quantity(0.1, unit="1", doc="roll damping ratio zeta_4",
                                         min=0.0, min_exclusive=True)  # fmt: skip
    type_name: ClassVar[str] = "closed-form"

    def validate(self) -> None:
        super().validate()
        if self.roll_radius_of_gyration is not None and self.roll_period is not None:
            raise ShipSpecError("give roll_radius_of_gyration or roll_period, not both",
                                "roll_period")  # fmt: skip

    def _build(self) -> ClosedFormRAO:
        names = [f.name for f in dataclasses.fields(ClosedFormRAO)]
        return ClosedFormRAO(**{name: getattr(self, name) for name in names})


@dataclass(frozen=True, eq=False, kw_only=True)
class ElevationRAOSpec(RAOSpec):
    """``{type = "elevation"}``: :class:`ElevationRAO` (no parameters)."""

    type_name: ClassVar[str] = "elevation"

    def _build(self) -> ElevationRAO:
        return ElevationRAO()


_RAO_SPECS: dict[str, type[RAOSpec]] = {
    spec.type_name: spec for spec in (MssRAOSpec, ClosedFormRAOSpec, ElevationRAOSpec)
}


def rao_from_spec(spec: Mapping[str, Any], path: str = "rao") -> RAO:
    """``{"type": "mss", "path": ..., "speed_index": 0}`` (no ``path``: the supply vessel
    shipped with the package),
    ``{"type": "closed-form", "length": "82.8 m", "beam": ..., "draft": ...,
    "block_coefficient": 0.65, "gm": "2.1 m", "roll_radius_of_gyration": ... |
    "roll_period": ..., "roll_damping_ratio": 0.1}`` or ``{"type": "elevation"}``; any of them
    with ``"point": [x, y, z]`` (m) moves the RAOs to that hull point (linear transfer). Read by
    the type's :class:`RAOSpec` (errors name ``<path>.<key>``)."""
    return RAOSpec.from_dict(spec, path).build()
