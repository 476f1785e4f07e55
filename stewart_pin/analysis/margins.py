"""Stability margins of the loop broken at the valve commands.

* Per leg: the loop of leg ``i`` broken at its valve command, the five other legs closed;
  classical gain and phase margins of that SISO loop (``control.stability_margins``).
* The multivariable loop: the balanced disk margin of ``L = -G`` (``control.disk_margins``,
  skew 0), and the *uniform gain margin*: the range of one factor ``k`` multiplying all six
  commands' deviations (the feedback gains of a PID) over which the loop stays stable, with
  the mode that goes unstable at each end.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

__all__ = ["LegMargin", "Margins", "margins", "gain_scaled_poles"]


@dataclass(frozen=True)
class LegMargin:
    """Classical margins of one leg's loop.

    Attributes:
        gain_margin: Factor (inf: none). phase_margin: [deg] (inf: no crossover).
        phase_crossover, gain_crossover: Frequencies [Hz] (nan: none).
    """

    gain_margin: float
    phase_margin: float
    phase_crossover: float
    gain_crossover: float


@dataclass(frozen=True)
class Margins:
    """Margins of a closed loop (see the module docstring).

    Attributes:
        legs: Six :class:`LegMargin`.
        disk_margin: alpha of the balanced disk margin; disk_gain_margin (factor) and
            disk_phase_margin [deg] from it.
        gain_range: (k_low, k_high) the uniform factors at which the loop loses stability
            (0 or inf when none was found in 1e-3 ... 1e3).
        critical_frequency: Frequency [Hz] of the pole that crosses at k_high.
    """

    legs: tuple[LegMargin, ...]
    disk_margin: float
    disk_gain_margin: float
    disk_phase_margin: float
    gain_range: tuple[float, float]
    critical_frequency: float


def _loop_parts(model):
    L = model.loop
    return np.asarray(L.A), np.asarray(L.B), -np.asarray(L.C)  # G = (A, B, C): u_in -> u_out


def gain_scaled_poles(model, k: float) -> np.ndarray:
    """The discrete closed-loop poles with the commands' deviations scaled by ``k``."""
    A, B, C = _loop_parts(model)
    return np.linalg.eigvals(A + k * B @ C)


def _stable(model, k: float) -> bool:
    return bool(np.all(np.abs(gain_scaled_poles(model, k)) < 1.0))


def _crossing(model, inside: float, outside: float) -> float:
    for _ in range(60):
        mid = np.sqrt(inside * outside)
        if _stable(model, mid):
            inside = mid
        else:
            outside = mid
    return float(np.sqrt(inside * outside))


def _uniform_range(model) -> tuple[float, float, float]:
    if not _stable(model, 1.0):
        return 0.0, 0.0, float("nan")
    k_low = 0.0 if _stable(model, 1e-3) else _crossing(model, 1.0, 1e-3)
    k_high = np.inf if _stable(model, 1e3) else _crossing(model, 1.0, 1e3)
    freq = float("nan")
    if np.isfinite(k_high):
        z = gain_scaled_poles(model, k_high * 1.0001)
        worst = z[np.argmax(np.abs(z))]
        freq = float(abs(np.angle(worst)) / model.period / (2 * np.pi))
    return k_low, float(k_high), freq


def margins(model, omega: np.ndarray | None = None) -> Margins:
    """The margins of a :class:`~.closed_loop.ClosedLoopModel` (``omega`` [rad/s]: the grid of
    the disk margin, default 0.1 rad/s to the Nyquist frequency)."""
    A, B, C = _loop_parts(model)
    T = model.period
    if omega is None:
        omega = np.logspace(-1, np.log10(0.999 * np.pi / T), 600)
    legs = []
    for i in range(6):
        others = [j for j in range(6) if j != i]
        A_i = A + B[:, others] @ C[others, :]
        L_i = control.ss(A_i, B[:, [i]], -C[[i], :], np.zeros((1, 1)), dt=T)
        gm, pm, _, w_phase, w_gain, _ = control.stability_margins(L_i)
        legs.append(LegMargin(float(gm), float(pm), float(w_phase) / (2 * np.pi),
                              float(w_gain) / (2 * np.pi)))  # fmt: skip
    dm, dgm, dpm = control.disk_margins(model.loop, omega, skew=0.0)
    k_low, k_high, freq = _uniform_range(model)
    return Margins(tuple(legs), float(dm), float(dgm), float(dpm), (k_low, k_high), freq)
