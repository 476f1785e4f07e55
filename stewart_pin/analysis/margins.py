"""Stability margins of the loop broken at the valve commands.

* Per leg: the loop of leg ``i`` broken at its valve command, the five other legs closed;
  classical gain and phase margins of that SISO loop (``control.stability_margins`` on its
  frequency response).
* The multivariable loop: the balanced disk margin of ``L = -G`` (skew 0: ``alpha = 1 / max_w
  mu(S - I/2)`` with ``S = (I + L)^-1`` and mu's upper bound for six independent complex
  disks, slycot's ``ab13md``, as ``control.disk_margins`` computes it), and the *uniform gain
  margin*: the range of one factor ``k`` multiplying all six commands' deviations (the feedback
  gains of a PID) over which the loop stays stable, from the closed loop's eigenvalues.

The frequency responses are evaluated here, ``C (zI - A)^-1 B`` by a linear solve per
frequency: python-control's own evaluation of these 66-84-state discrete loops (which have
poles at ``z ~ 1``: the legs drift under a held current) was off by up to 12 at 3 Hz, and its
disk margins with it (0.019 and 0.215 for two identical loops).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

__all__ = [
    "LegMargin",
    "Margins",
    "margins",
]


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


def loop_response(model, omega: np.ndarray) -> np.ndarray:
    """(n, 6, 6) complex ``L(e^{j omega T})`` of the loop broken at the valves."""
    A, B, C = _loop_parts(model)
    eye = np.eye(A.shape[0])
    out = np.empty((len(omega), 6, 6), dtype=complex)
    for i, w in enumerate(omega):
        out[i] = -C @ np.linalg.solve(np.exp(1j * w * model.period) * eye - A, B)
    return out


def _disk(response: np.ndarray) -> tuple[float, float, float]:
    from slycot import ab13md

    alphas = []
    for L in response:
        M = np.linalg.inv(np.eye(6) + L) - 0.5 * np.eye(6)
        mu = ab13md(M, np.ones(6, dtype=int), 2 * np.ones(6, dtype=int))[0]
        alphas.append(1.0 / mu)
    alpha = float(min(alphas))
    if alpha >= 2.0:
        return alpha, float("inf"), 90.0
    gamma_max = (1 + alpha / 2) / (1 - alpha / 2)
    gamma_min = 1.0 / gamma_max
    cos_phase = (1 + gamma_min * gamma_max) / (gamma_min + gamma_max)
    return alpha, gamma_max, float(np.degrees(np.arccos(min(cos_phase, 1.0))))


def margins(model, omega: np.ndarray | None = None) -> Margins:
    """The margins of a :class:`~.closed_loop.ClosedLoopModel` (``omega`` [rad/s]: the grid of
    the frequency responses, default 0.01 Hz to the Nyquist frequency)."""
    A, B, C = _loop_parts(model)
    T = model.period
    if omega is None:
        omega = 2 * np.pi * np.logspace(-2, np.log10(0.499 / T), 500)
    response = loop_response(model, omega)
    legs = []
    eye = np.eye(A.shape[0])
    for i in range(6):
        others = [j for j in range(6) if j != i]
        A_i = A + B[:, others] @ C[others, :]
        L_i = np.array([
            -(C[[i], :] @ np.linalg.solve(np.exp(1j * w * T) * eye - A_i, B[:, [i]]))[0, 0]
            for w in omega
        ])  # fmt: skip
        gm, pm, _, w_phase, w_gain, _ = control.stability_margins(
            (np.abs(L_i), np.degrees(np.unwrap(np.angle(L_i))), omega)
        )
        legs.append(LegMargin(float(gm), float(pm), float(w_phase) / (2 * np.pi),
                              float(w_gain) / (2 * np.pi)))  # fmt: skip
    dm, dgm, dpm = _disk(response)
    k_low, k_high, freq = _uniform_range(model)
    return Margins(tuple(legs), dm, dgm, dpm, (k_low, k_high), freq)
