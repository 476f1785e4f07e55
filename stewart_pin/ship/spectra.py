"""Wave spectra: JONSWAP and Pierson-Moskowitz, one-sided, in angular frequency.

``S(omega)`` is in m^2 s/rad, so that ``m0 = int S d omega`` is the elevation variance and
``Hs = 4 sqrt(m0)``. Formulas as in DNV-RP-C205 (2019), section 3.5.5:

* Pierson-Moskowitz in (Hs, Tp): ``S_PM = 5/16 Hs^2 wp^4 w^-5 exp(-5/4 (wp / w)^4)``,
  ``wp = 2 pi / Tp``; its ``4 sqrt(m0)`` is exactly ``Hs``.
* JONSWAP: ``S_J = A_gamma S_PM gamma^exp(-(w - wp)^2 / (2 sigma^2 wp^2))`` with
  ``sigma = 0.07`` for ``w <= wp``, 0.09 above, and the normalising factor
  ``A_gamma = 1 - 0.287 ln(gamma)``. That factor is an approximation: ``4 sqrt(m0)`` differs from
  ``Hs`` by under 1 % for ``1 <= gamma <= 7`` (DNV's range of validity; tested).
  ``gamma = 3.3`` is the North Sea mean; ``gamma = 1`` is Pierson-Moskowitz.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from scipy.integrate import quad

from ..errors import ShipSpecError
from ..params.base import quantity
from .ship_params import ShipParams

__all__ = [
    "WaveSpectrum",
    "JonswapSpectrum",
    "PiersonMoskowitzSpectrum",
    "jonswap",
    "pierson_moskowitz",
    "spectrum_from_spec",
]


def pierson_moskowitz(omega, hs: float, tp: float) -> np.ndarray:
    """Pierson-Moskowitz spectral density [m^2 s/rad] at ``omega`` [rad/s]."""
    w = np.asarray(omega, dtype=float)
    wp = 2.0 * np.pi / tp
    out = np.zeros_like(w)
    pos = w > 0.0
    wpos = w[pos]
    out[pos] = 5.0 / 16.0 * hs**2 * wp**4 * wpos**-5 * np.exp(-1.25 * (wp / wpos) ** 4)
    return out


def jonswap(omega, hs: float, tp: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP spectral density [m^2 s/rad] at ``omega`` [rad/s] (DNV-RP-C205 3.5.5)."""
    w = np.asarray(omega, dtype=float)
    wp = 2.0 * np.pi / tp
    sigma = np.where(w <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-((w - wp) ** 2) / (2.0 * sigma**2 * wp**2))
    return (1.0 - 0.287 * math.log(gamma)) * pierson_moskowitz(w, hs, tp) * peak


@dataclass(frozen=True, eq=False)
class WaveSpectrum(ShipParams):
    """Base of the spectra: ``density(omega)``, moments, spec round trip. A spectrum is its
    own parameters (a :class:`~stewart_pin.ship.ship_params.ShipParams` dataclass: units and
    bounds declared once); its table names its ``type``, and ``WaveSpectrum.from_dict`` reads
    any spectrum's table (errors: :class:`~stewart_pin.errors.ShipSpecError` naming the key)."""

    hs: float = quantity(unit="m", doc="significant wave height H_s", min=0.0, min_exclusive=True)
    tp: float = quantity(unit="s", doc="peak period T_p", min=0.0, min_exclusive=True)

    type_name: ClassVar[str] = ""

    @classmethod
    def from_dict(cls, data: Any, prefix: str = "") -> WaveSpectrum:
        """A spectrum from its table: ``type`` picks the class (on this base) or, if given,
        must be the class's own."""
        if not isinstance(data, Mapping):
            raise ShipSpecError(
                f"expected a table describing a wave spectrum, got {type(data).__name__}", prefix
            )
        where = f"{prefix}.type" if prefix else "type"
        table = dict(data)
        kind = table.pop("type", None)
        if cls is WaveSpectrum:
            if kind is None:
                raise ShipSpecError(f"missing; one of {list(_SPECTRA)}", where)
            if not isinstance(kind, str) or kind not in _SPECTRA:
                raise ShipSpecError(f"{kind!r} is not one of {list(_SPECTRA)}", where)
            return _SPECTRA[kind].from_dict(table, prefix)
        if kind is not None and kind != cls.type_name:
            raise ShipSpecError(f"{kind!r} is not {cls.type_name!r}", where)
        return super().from_dict(table, prefix)

    def to_dict(self) -> dict[str, Any]:
        """The spectrum's table, its ``type`` first."""
        return {"type": self.type_name, **super().to_dict()}

    @property
    def peak_frequency(self) -> float:
        """Peak angular frequency ``2 pi / Tp`` [rad/s]."""
        return 2.0 * np.pi / self.tp

    def density(self, omega) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def __call__(self, omega) -> np.ndarray:
        return self.density(omega)

    def moment(self, order: int = 0, omega_min: float = 0.0, omega_max: float = np.inf) -> float:
        """Spectral moment ``int w^order S(w) dw`` over [omega_min, omega_max]."""
        wp = self.peak_frequency
        lo, hi = max(omega_min, 0.05 * wp), min(omega_max, 60.0 * wp)
        if hi <= lo:
            return 0.0
        points = [p for p in (0.9 * wp, wp, 1.1 * wp) if lo < p < hi]
        value, _ = quad(
            lambda w: w**order * float(self.density(np.array([w]))[0]),
            lo,
            hi,
            points=points or None,
            limit=200,
        )
        return value

    def significant_height(self, omega_min: float = 0.0, omega_max: float = np.inf) -> float:
        """``4 sqrt(m0)`` [m] over the band."""
        return 4.0 * math.sqrt(self.moment(0, omega_min, omega_max))

    def to_spec(self) -> dict[str, Any]:
        """The table :func:`spectrum_from_spec` reads back (SI numbers)."""
        return self.to_dict()


@dataclass(frozen=True, eq=False)
class PiersonMoskowitzSpectrum(WaveSpectrum):
    """Pierson-Moskowitz (fully developed sea) in significant height and peak period."""

    type_name: ClassVar[str] = "pierson-moskowitz"

    def density(self, omega) -> np.ndarray:
        return pierson_moskowitz(omega, self.hs, self.tp)


@dataclass(frozen=True, eq=False)
class JonswapSpectrum(WaveSpectrum):
    """JONSWAP (fetch-limited sea) in significant height, peak period and peakedness."""

    gamma: float = quantity(3.3, unit="1", doc="peak enhancement factor", min=1.0, max=20.0)
    type_name: ClassVar[str] = "jonswap"

    def density(self, omega) -> np.ndarray:
        return jonswap(omega, self.hs, self.tp, self.gamma)


_SPECTRA = {"jonswap": JonswapSpectrum, "pierson-moskowitz": PiersonMoskowitzSpectrum}


def spectrum_from_spec(spec: Mapping[str, Any], path: str = "spectrum") -> WaveSpectrum:
    """``{"type": "jonswap", "hs": "2 m", "tp": "8 s", "gamma": 3.3}`` or
    ``{"type": "pierson-moskowitz", "hs": ..., "tp": ...}``; read by the spectrum's own
    parameters (errors name ``<path>.<field>``)."""
    return WaveSpectrum.from_dict(spec, path)
