"""How still the payload stayed: residual motion, tracking errors, usage figures.

Residual motion is the deviation of the platform's pose in the inertial frame from where it
should stay (``pose_platform_in_world`` of the reference): X, Y, Z in mm (world axes) and
Rx, Ry, Rz in deg (the roll, pitch, yaw of ``R_desired^T R``). The ship motion "at the
platform" is the same deviation for a platform locked to the ship at its neutral pose: what
there would be to compensate. The compensation ratio per DOF is ``1 - residual / ship motion``
(amplitudes; NaN where the ship does not move in that DOF).

Amplitude is the largest absolute value over the window after the start-up transient; RMS is
taken over the same window. Figures over the whole run (transient included) are reported too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DOF_NAMES", "Metrics", "compute_metrics", "DOF_UNITS"]

DOF_NAMES = ("X", "Y", "Z", "Rx", "Ry", "Rz")
DOF_UNITS = ("mm", "mm", "mm", "deg", "deg", "deg")


@dataclass(frozen=True)
class Metrics:
    """The figures of one run (plain values, JSON-ready through :meth:`to_dict`)."""

    window_start: float
    residual_amplitude: dict[str, float]
    residual_rms: dict[str, float]
    residual_amplitude_with_transient: dict[str, float]
    ship_motion_amplitude: dict[str, float]
    compensation_ratio: dict[str, float]
    leg_error_amplitude_mm: list[float]
    leg_error_rms_mm: list[float]
    valve_usage: list[float]
    stroke_usage: list[float]
    peak_pressure_mpa: float
    min_pressure_mpa: float
    max_loop_residual_m: float

    def to_dict(self) -> dict:
        return {
            "window_start_s": self.window_start,
            "units": dict(zip(DOF_NAMES, DOF_UNITS, strict=True)),
            "residual_amplitude": self.residual_amplitude,
            "residual_rms": self.residual_rms,
            "residual_amplitude_with_transient": self.residual_amplitude_with_transient,
            "ship_motion_amplitude": self.ship_motion_amplitude,
            "compensation_ratio": self.compensation_ratio,
            "leg_error_amplitude_mm": self.leg_error_amplitude_mm,
            "leg_error_rms_mm": self.leg_error_rms_mm,
            "valve_usage": self.valve_usage,
            "stroke_usage": self.stroke_usage,
            "peak_pressure_MPa": self.peak_pressure_mpa,
            "min_pressure_MPa": self.min_pressure_mpa,
            "max_loop_residual_m": self.max_loop_residual_m,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Metrics:
        return cls(
            window_start=data["window_start_s"],
            residual_amplitude=data["residual_amplitude"],
            residual_rms=data["residual_rms"],
            residual_amplitude_with_transient=data["residual_amplitude_with_transient"],
            ship_motion_amplitude=data["ship_motion_amplitude"],
            compensation_ratio=data["compensation_ratio"],
            leg_error_amplitude_mm=data["leg_error_amplitude_mm"],
            leg_error_rms_mm=data["leg_error_rms_mm"],
            valve_usage=data["valve_usage"],
            stroke_usage=data["stroke_usage"],
            peak_pressure_mpa=data["peak_pressure_MPa"],
            min_pressure_mpa=data["min_pressure_MPa"],
            max_loop_residual_m=data["max_loop_residual_m"],
        )


def _to_display(residual: np.ndarray) -> np.ndarray:
    """(n, 6) residual in m and rad -> mm and deg."""
    out = np.array(residual, dtype=float)
    out[:, :3] *= 1e3
    out[:, 3:] = np.degrees(out[:, 3:])
    return out


def compute_metrics(
    series: dict[str, np.ndarray],
    window_start: float,
    rated_current: float,
    stroke: tuple[float, float],
) -> Metrics:
    """Metrics from the recorded series (see :mod:`stewart_pin.simulation.results` for names)."""
    time = series["time"]
    window = time >= window_start
    if not window.any():
        window = np.ones_like(time, dtype=bool)
    residual = _to_display(series["residual"])
    ship = _to_display(series["ship_at_platform"])
    leg_error = (series["leg_lengths"] - series["leg_lengths_desired"]) * 1e3
    amp = np.abs(residual[window]).max(axis=0)
    rms = np.sqrt(np.mean(residual[window] ** 2, axis=0))
    amp_all = np.abs(residual).max(axis=0)
    ship_amp = np.abs(ship[window]).max(axis=0)
    ratio = np.where(ship_amp > 1e-9, 1.0 - amp / np.where(ship_amp > 1e-9, ship_amp, 1.0), np.nan)
    currents = series["currents"]
    lengths = series["leg_lengths"]
    lo, hi = stroke
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    pressures = series["pressures"]
    loop = series.get("loop_residual")
    return Metrics(
        window_start=float(window_start),
        residual_amplitude=dict(zip(DOF_NAMES, amp.tolist(), strict=True)),
        residual_rms=dict(zip(DOF_NAMES, rms.tolist(), strict=True)),
        residual_amplitude_with_transient=dict(zip(DOF_NAMES, amp_all.tolist(), strict=True)),
        ship_motion_amplitude=dict(zip(DOF_NAMES, ship_amp.tolist(), strict=True)),
        compensation_ratio=dict(zip(DOF_NAMES, ratio.tolist(), strict=True)),
        leg_error_amplitude_mm=np.abs(leg_error[window]).max(axis=0).tolist(),
        leg_error_rms_mm=np.sqrt(np.mean(leg_error[window] ** 2, axis=0)).tolist(),
        valve_usage=(np.abs(currents).max(axis=0) / rated_current).tolist(),
        stroke_usage=(np.abs(lengths - centre).max(axis=0) / half).tolist(),
        peak_pressure_mpa=float(pressures.max() / 1e6),
        min_pressure_mpa=float(pressures.min() / 1e6),
        max_loop_residual_m=float(np.max(loop)) if loop is not None and loop.size else 0.0,
    )
