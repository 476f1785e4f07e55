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

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, ShipMotionError
from ..params.base import integer, option, quantity
from .harmonic import HarmonicMotion
from .rao import RAO, RAOSpec
from .ship_params import MotionParams
from .spectra import WaveSpectrum

__all__ = ["IrregularMotion", "IrregularParams", "frequency_bins"]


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


@dataclass(frozen=True, eq=False, kw_only=True)
class IrregularParams(MotionParams):
    """The spec of an :class:`IrregularMotion` (see its arguments)."""

    spectrum: WaveSpectrum = option(
        doc="the wave spectrum, a table with type 'jonswap' or 'pierson-moskowitz'"
    )
    rao: RAOSpec = option(doc="the vessel's RAOs, a table with type 'mss', 'closed-form' or "
                              "'elevation'")  # fmt: skip
    heading: float = quantity(
        np.pi, unit="rad", doc="wave heading (0 following, pi/2 waves to starboard, pi head seas)"
    )
    seed: int = integer(0, doc="seed of the random phases", min=0)
    components: int = integer(200, doc="number of frequency components", min=1)
    omega_min: float | None = quantity(
        None, unit="rad/s", doc="lower end of the band (none: 0.5 * 2 pi / Tp)", min=0.0,
        min_exclusive=True,
    )  # fmt: skip
    omega_max: float | None = quantity(
        None, unit="rad/s", doc="upper end of the band (none: 5 * 2 pi / Tp)", min=0.0,
        min_exclusive=True,
    )  # fmt: skip

    def band(self) -> tuple[float, float]:
        """The band [rad/s], defaults resolved."""
        wp = self.spectrum.peak_frequency
        lo = 0.5 * wp if self.omega_min is None else float(self.omega_min)
        hi = 5.0 * wp if self.omega_max is None else float(self.omega_max)
        return lo, hi

    def validate(self) -> None:
        lo, hi = self.band()
        if not lo < hi:
            which = "omega_max" if self.omega_max is not None else "omega_min"
            raise ParameterError(
                f"the band needs omega_min < omega_max, got [{lo}, {hi}] rad/s", which
            )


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
    Params = IrregularParams
    random = True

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

    @classmethod
    def from_params(cls, params: IrregularParams) -> IrregularMotion:
        return cls(params.spectrum, params.rao.build(), heading=params.heading, seed=params.seed,
                   components=params.components, omega_min=params.omega_min,
                   omega_max=params.omega_max, ramp=params.ramp, centre=params.centre)  # fmt: skip

    def params(self) -> IrregularParams:
        return IrregularParams(
            **self.common_params(), spectrum=self.spectrum,
            rao=RAOSpec.from_dict(self.rao.to_spec()), heading=self.heading, seed=self.seed,
            components=self.n_components, omega_min=self.omega_min, omega_max=self.omega_max,
        )  # fmt: skip
