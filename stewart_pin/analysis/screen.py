"""A frequency-domain screen of a sea state: residual spectra, significant amplitudes, maxima.

For a ship motion that is a sum of harmonics (an irregular sea: spectrum x RAOs, or sines),
each component ``i`` at ``omega_i`` has complex coordinate amplitudes ``c_i`` (6,) and the
linear closed loop's response is ``r_i = H(omega_i) c_i`` (:meth:`ClosedLoopModel.ship_response`:
the six coordinates combined at transfer-function level, with their phases, not their
spectra). Per output DOF ``j`` the response spectrum is ``S_j(omega_i) = |r_ij|^2 / (2 d omega)``
and its moments ``m_n = sum_i omega_i^n |r_ij|^2 / 2`` (for an irregular sea:
``sum |H RAO|^2 S d omega``, the discrete spectral moments the synthesised series has). Then,
for a narrow-banded Gaussian response (offshore practice):

* significant amplitude ``2 sqrt(m0)`` (the mean of the highest third of the amplitudes);
* zero-upcrossing period ``T_z = 2 pi sqrt(m0 / m2)``;
* expected maximum over a duration ``D``: ``sqrt(m0) (sqrt(2 ln N) + 0.5772 / sqrt(2 ln N))``
  with ``N = D / T_z`` cycles.

:func:`screen` is what a campaign calls to decide which sea states need a time-domain run:
``screen(run_spec).residual_significant()`` is ``{"X": mm, ..., "Rz": deg}`` like the residual
amplitudes of ``metrics.json``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import LinearisationError
from ..ship import motion_from_spec
from ..ship.harmonic import HarmonicMotion
from ..simulation.metrics import DOF_NAMES
from ..simulation.spec import RunSpec
from .closed_loop import ClosedLoopModel, linearise
from .operating_point import OperatingPoint

__all__ = [
    "ScreenResult",
    "screen",
    "screen_model",
    "piston_speed_std",
    "OUTPUT_NAMES",
]

OUTPUT_NAMES = (
    *("residual." + d for d in ("x", "y", "z", "rx", "ry", "rz")),
    *(f"leg_error.leg{i + 1}" for i in range(6)),
    *(f"command.leg{i + 1}" for i in range(6)),
    *(f"leg_length.leg{i + 1}" for i in range(6)),
)
"""The 24 outputs of the screen (m, rad, m, mA, m)."""


@dataclass(frozen=True)
class ScreenResult:
    """What the screen predicts for one run spec.

    Attributes:
        names: The outputs (:data:`OUTPUT_NAMES`).
        significant: (24,) significant amplitudes (m, rad, m, mA).
        rms: (24,) standard deviations.
        expected_maximum: (24,) expected largest excursion over ``duration``.
        zero_crossing_period: (24,) T_z [s].
        duration: [s].
        omega: (n,) the components' frequencies [rad/s]; spectrum: (24, n) the response
            spectra [unit^2 s/rad] (nan for a single component).
        stable: Whether the linear closed loop is stable (if not, the figures mean nothing).
        speed_m0: (24,) the variances of the outputs' rates (m2 of each output).
    """

    names: tuple[str, ...]
    significant: np.ndarray
    rms: np.ndarray
    expected_maximum: np.ndarray
    zero_crossing_period: np.ndarray
    duration: float
    omega: np.ndarray
    spectrum: np.ndarray
    stable: bool
    speed_m0: np.ndarray

    def as_dict(self) -> dict[str, float]:
        """``{output name: significant amplitude}`` (SI units: m, rad, mA)."""
        return dict(zip(self.names, self.significant.tolist(), strict=True))

    def residual_significant(self) -> dict[str, float]:
        """The residual's significant amplitudes in the metrics' names and units
        (``X, Y, Z`` in mm, ``Rx, Ry, Rz`` in deg, as ``metrics.json`` has them)."""
        return _display(self.significant[:6])

    def residual_expected_maximum(self) -> dict[str, float]:
        """The residual's expected maxima over ``duration``, as :meth:`residual_significant`."""
        return _display(self.expected_maximum[:6])


def _display(values: np.ndarray) -> dict[str, float]:
    scale = np.array([1e3, 1e3, 1e3, *(3 * [180.0 / np.pi])])
    return dict(zip(DOF_NAMES, (np.asarray(values) * scale).tolist(), strict=True))


def screen_model(model: ClosedLoopModel, motion: HarmonicMotion, duration: float) -> ScreenResult:
    """The screen of ``motion`` through the linear closed loop ``model``."""
    omega = np.asarray(motion.omegas, dtype=float)
    c = motion.amplitudes * np.exp(1j * motion.phases)  # (6, n)
    H = model.ship_response(omega)  # (n, 18, 6)
    r = np.einsum("nok,kn->on", H, c)  # (24, n)
    power = np.abs(r) ** 2 / 2.0
    m0 = power.sum(axis=1)
    m2 = (power * omega**2).sum(axis=1)
    rms = np.sqrt(m0)
    with np.errstate(divide="ignore", invalid="ignore"):
        tz = np.where(m2 > 0, 2 * np.pi * np.sqrt(m0 / np.where(m2 > 0, m2, 1.0)), np.inf)
    speed_m0 = m2
    cycles = np.maximum(duration / tz, math.e)
    root = np.sqrt(2 * np.log(cycles))
    widths = getattr(motion, "d_omega", None)
    spectrum = power / widths if widths else np.full_like(power, np.nan)
    return ScreenResult(OUTPUT_NAMES, 2 * rms, rms, rms * (root + 0.5772 / root), tz,
                        float(duration), omega, spectrum, model.is_stable(),
                        speed_m0)  # fmt: skip


def piston_speed_std(result: ScreenResult) -> float:
    """The mean over the legs of the piston speeds' standard deviation [m/s] (the leg lengths'
    spectra times omega^2)."""
    legs = [i for i, name in enumerate(result.names) if name.startswith("leg_length")]
    return float(np.mean(np.sqrt(result.speed_m0[legs])))


def screen(
    run_spec: RunSpec,
    duration: float | None = None,
    friction: str | float = "equivalent",
    model: ClosedLoopModel | None = None,
    iterations: int = 3,
) -> ScreenResult:
    """Significant residual amplitudes of ``run_spec``'s sea state, from the linear closed loop.

    The loop is linearised at rest (the ship level, the motion's ``centre``). ``friction``:
    ``"equivalent"`` (default) linearises the cylinder friction for the piston speeds the sea
    itself causes (the Gaussian equivalent slope of :mod:`.operating_point` for the speeds'
    standard deviation, found by ``iterations`` fixed-point passes from the sliding slope);
    else a mode of :class:`.OperatingPoint`. Measured against the full simulator (PID,
    JONSWAP Hs 0.05 and 0.3 m): within 4 % per DOF with ``"equivalent"``; the slope at rest
    over-predicts by up to 14 % at 0.3 m, the sliding slope under-predicts by 15-25 %.
    ``duration`` defaults to the spec's metrics window (``duration - transient``).

    Raises:
        LinearisationError: the ship motion is not a sum of harmonics (sine, irregular sea,
            paper scenario); or see :func:`.closed_loop.linearise`.
    """
    motion = motion_from_spec(run_spec.ship_motion, "ship_motion")
    if not isinstance(motion, HarmonicMotion):
        raise LinearisationError(
            f"the frequency screen needs a ship motion made of harmonics (sine, irregular, "
            f"harmonic or a paper scenario), not {motion.type_name!r}"
        )
    if duration is None:
        duration = max(run_spec.duration - run_spec.transient, 1.0)
    duration = float(duration)
    if model is not None:
        return screen_model(model, motion, duration)
    centre = tuple(float(c) for c in motion.centre)
    if friction != "equivalent":
        model = linearise(run_spec, OperatingPoint(centre=centre, friction=friction))
        return screen_model(model, motion, duration)
    model = linearise(run_spec, OperatingPoint(centre=centre, friction="sliding"))
    settled = model.settled
    result = screen_model(model, motion, duration)
    for _ in range(iterations):
        sigma = piston_speed_std(result)
        if not sigma > 0.0:
            break
        point = OperatingPoint(centre=centre, friction=sigma)
        model = linearise(run_spec, point, controller=settled)
        result = screen_model(model, motion, duration)
    return result
