"""Irregular seas: seeded random-phase synthesis of the six-DOF ship motion.

Long-crested waves from one heading ``beta``, zero forward speed (encounter frequency = wave
frequency). The band ``[omega_min, omega_max]`` is cut into ``n`` equal bins of width
``d omega``; component ``i`` sits at the bin's midpoint ``omega_i`` with the elevation amplitude
``a_i = sqrt(2 S(omega_i) d omega)`` and a phase ``eps_i`` drawn uniformly in [0, 2 pi) by
``numpy.random.default_rng(seed)``. Coordinate ``k`` is then

    q_k(t) = sum_i a_i |H_k(omega_i)| cos(omega_i t + eps_i + arg H_k(omega_i))

(:class:`~stewart_pin.ship.harmonic.HarmonicMotion`, analytic derivatives). Its variance over a
long record is ``sum_i a_i^2 |H_k|^2 / 2 = sum_i |H_k|^2 S d omega``, the discrete ``m0`` of
``|H|^2 S``. The series repeats after ``2 pi / d omega`` seconds.

The six coordinates are those of the RAO reference point; ``centre`` says where that point is
in the ship frame, and the ship frame's motion follows by exact rigid-body transfer (see
:mod:`stewart_pin.ship.motion`). To synthesise the motion *of* another hull point in the
frequency domain instead, move the RAOs with ``rao.at_point`` (linear transfer).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ShipMotionError
from . import _spec
from .harmonic import HarmonicMotion
from .motion import common_options
from .rao import RAO, rao_from_spec
from .spectra import WaveSpectrum, spectrum_from_spec

__all__ = ["IrregularMotion", "frequency_bins"]


def frequency_bins(omega_min: float, omega_max: float, n: int) -> tuple[np.ndarray, float]:
    """Midpoints of ``n`` equal bins over ``[omega_min, omega_max]`` and the bin width."""
    if not (0.0 < omega_min < omega_max and np.isfinite(omega_max)):
        raise ShipMotionError(
            f"frequency band: need 0 < omega_min < omega_max, got [{omega_min}, {omega_max}]"
        )
    if n < 1:
        raise ShipMotionError(f"components: need at least 1, got {n}")
    dw = (omega_max - omega_min) / n
    return omega_min + dw * (np.arange(n) + 0.5), dw


class IrregularMotion(HarmonicMotion):
    """Ship motion in an irregular sea: spectrum x RAOs, seeded random phases.

    Args:
        spectrum: The wave spectrum.
        rao: The vessel's RAOs.
        heading: Wave heading [rad] (0 following, pi/2 waves to starboard, pi head seas).
        seed: Seed of the random phases (``numpy.random.default_rng``).
        components: Number of frequency components.
        omega_min, omega_max: Band [rad/s]; default ``[0.5, 5] * 2 pi / Tp``.
        ramp, centre: See :class:`~stewart_pin.ship.motion.ShipMotion`.
    """

    type_name = "irregular"

    def __init__(
        self,
        spectrum: WaveSpectrum,
        rao: RAO,
        *,
        heading: float = np.pi,
        seed: int = 0,
        components: int = 200,
        omega_min: float | None = None,
        omega_max: float | None = None,
        ramp: float = 0.0,
        centre: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        wp = spectrum.peak_frequency
        self.spectrum, self.rao = spectrum, rao
        self.heading, self.seed, self.n_components = float(heading), int(seed), int(components)
        self.omega_min = 0.5 * wp if omega_min is None else float(omega_min)
        self.omega_max = 5.0 * wp if omega_max is None else float(omega_max)
        omegas, dw = frequency_bins(self.omega_min, self.omega_max, self.n_components)
        self.d_omega = dw
        self.wave_amplitudes = np.sqrt(2.0 * spectrum.density(omegas) * dw)
        self.wave_phases = np.random.default_rng(self.seed).uniform(0.0, 2.0 * np.pi, len(omegas))
        H = rao.response(omegas, self.heading)
        self.transfer = H
        amplitudes = self.wave_amplitudes[None, :] * np.abs(H)
        phases = self.wave_phases[None, :] + np.angle(H)
        super().__init__(amplitudes, omegas, phases, ramp=ramp, centre=centre)

    def wave_elevation(self, times) -> np.ndarray:
        """Wave elevation (positive up) at the RAO reference point [m]."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        return np.cos(t[:, None] * self.omegas + self.wave_phases) @ self.wave_amplitudes

    def response_spectrum(self, omega) -> np.ndarray:
        """(6, n) ``|H_k(omega)|^2 S(omega)`` of the coordinates [unit^2 s/rad]."""
        H = self.rao.response(omega, self.heading)
        return np.abs(H) ** 2 * self.spectrum.density(omega)[None, :]

    def _spec_body(self) -> dict[str, Any]:
        return {
            "spectrum": self.spectrum.to_spec(),
            "rao": self.rao.to_spec(),
            "heading": self.heading,
            "seed": self.seed,
            "components": self.n_components,
            "omega_min": self.omega_min,
            "omega_max": self.omega_max,
        }

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any], path: str = "") -> IrregularMotion:
        keys = (
            "type",
            "spectrum",
            "rao",
            "heading",
            "seed",
            "components",
            "omega_min",
            "omega_max",
            "ramp",
            "centre",
        )
        _spec.check_keys(spec, keys, path)
        if "spectrum" not in spec:
            raise _spec.fail(
                _spec.join(path, "spectrum"),
                "missing; a table with type 'jonswap' or 'pierson-moskowitz'",
            )
        if "rao" not in spec:
            raise _spec.fail(
                _spec.join(path, "rao"),
                "missing; a table with type 'mss', 'closed-form' or 'elevation'",
            )
        return cls(
            spectrum_from_spec(spec["spectrum"], _spec.join(path, "spectrum")),
            rao_from_spec(spec["rao"], _spec.join(path, "rao")),
            heading=_spec.quantity(spec, "heading", "rad", path, np.pi),
            seed=_spec.integer(spec, "seed", path, 0),
            components=_spec.integer(spec, "components", path, 200, min=1),
            omega_min=_spec.quantity(spec, "omega_min", "rad/s", path, None, positive=True),
            omega_max=_spec.quantity(spec, "omega_max", "rad/s", path, None, positive=True),
            **common_options(spec, path),
        )
