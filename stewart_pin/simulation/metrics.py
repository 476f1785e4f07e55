"""How still the payload stayed: residual motion, tracking errors, usage figures.

Residual motion is the deviation of the platform's pose in the inertial frame from where it
should stay (``pose_platform_in_world`` of the reference): X, Y, Z in mm (world axes) and
Rx, Ry, Rz in deg (the roll, pitch, yaw of ``R_desired^T R``). The ship motion "at the
platform" is the same deviation for a platform locked to the ship at its neutral pose: what
there would be to compensate. The compensation ratio per DOF is ``1 - residual / ship motion``
(amplitudes; NaN where the ship does not move in that DOF).

Amplitude is the largest absolute value over the window after the start-up transient; RMS is
taken over the same window. Figures over the whole run (transient included) are reported too.

With an imperfect motion sensor the residual has two parts (``sensing`` in ``metrics.json``):
the *tracking* part, the platform against the reference it was given, and the *sensing*
part, that reference against the one a perfect sensor would give (what no controller can
remove); the same split of the leg errors; the estimator's own error per DOF (the ship
pose the reference was built from against the true one); and its confidence gate per DOF
(the gain by which the estimator shrinks each coordinate of its output when the filter is
not confident, :attr:`~stewart_pin.estimation.WaveKalmanEstimator.confidence`; series
``estimator_confidence``): its mean and least value over the window, and the fraction of the
window's samples it spent below :data:`CONFIDENCE_LEVEL` (0.99: the gate acting;
``estimator_confidence_mean``, ``_min``, ``_below_fraction``). A perfect sensor's sensing
part is zero; the gate is reported for a run whose estimator has one (``gate``, the
simulator's to say: the series holds gains of 1 where there is none, a perfect sensor's, whose
metrics are as before).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ResultsError

__all__ = [
    "CONFIDENCE_LEVEL",
    "DOF_NAMES",
    "DOF_UNITS",
    "Metrics",
    "MetricsAccumulator",
    "compute_metrics",
    "metrics_template",
]

DOF_NAMES = ("X", "Y", "Z", "Rx", "Ry", "Rz")
DOF_UNITS = ("mm", "mm", "mm", "deg", "deg", "deg")
CONFIDENCE_LEVEL = 0.99
"""A confidence gain below this is the gate acting (``_below_fraction``)."""
_CONFIDENCE_KEYS = ("estimator_confidence_mean", "estimator_confidence_min",
                    "estimator_confidence_below_fraction")  # fmt: skip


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
    sensing: dict[str, Any] | None = None

    def to_dict(self) -> dict:
        out = {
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
        if self.sensing is not None:
            out["sensing"] = self.sensing
        return out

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
            sensing=data.get("sensing"),
        )


def _to_display(residual: np.ndarray) -> np.ndarray:
    """(n, 6) residual in m and rad -> mm and deg."""
    out = np.array(residual, dtype=float)
    out[:, :3] *= 1e3
    out[:, 3:] = np.degrees(out[:, 3:])
    return out


def _peak(values: np.ndarray) -> np.ndarray:
    """Per column, the largest absolute value of an (n, k) block (n >= 1)."""
    return np.abs(values).max(axis=0)


class MetricsAccumulator:
    """The one implementation of the metrics, fed blocks of samples in time order.

    A long run's series never has to be in memory at once: the results directory's metrics are
    read back from ``series.h5`` in blocks (:func:`~stewart_pin.simulation.results.
    metrics_from_file`), and :func:`compute_metrics` feeds the whole in-memory series as one
    block. The maxima are exact; the RMS values are sums of squares over the blocks divided by
    the sample count (block boundaries change them at rounding level only).

    ``window_start`` [s] begins the window after the start-up transient (all samples when no
    sample reaches it), ``rated_current`` [mA] scales the valve usage and ``stroke`` (lmin,
    lmax) [m] the stroke usage (0 at mid-stroke, 1 at either end); ``gate``: the run's
    estimator has a confidence gate (its ``estimator_confidence`` series reported).
    """

    def __init__(
        self, window_start: float, rated_current: float, stroke: tuple[float, float],
        gate: bool = False,
    ) -> None:  # fmt: skip
        self.window_start = float(window_start)
        self.gate = bool(gate)
        self.rated_current = rated_current
        lo, hi = stroke
        self._centre, self._half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        self._parts: dict[str, dict[str, Any]] = {"window": self._empty(), "all": self._empty()}
        self._valve = np.zeros(6)
        self._stroke = np.zeros(6)
        self._pmax, self._pmin = -np.inf, np.inf
        self._loop = 0.0
        self._count = 0
        self._split = {
            key: {name: {"n": 0, "amp": np.zeros(6), "sq": np.zeros(6)} for name in _SPLIT}
            for key in ("window", "all")
        }
        self._confidence = {
            key: {"n": 0, "sum": np.zeros(6), "min": np.full(6, np.inf), "below": np.zeros(6)}
            for key in ("window", "all")
        }

    @staticmethod
    def _empty() -> dict[str, Any]:
        return {"n": 0, "amp": np.zeros(6), "sq": np.zeros(6), "ship": np.zeros(6),
                "leg": np.zeros(6), "leg_sq": np.zeros(6)}  # fmt: skip

    def add(self, block: dict[str, np.ndarray]) -> None:
        """Take in one block of samples (the series of :data:`~stewart_pin.simulation.results.
        SERIES`, SI units, the same number of rows each)."""
        time = np.asarray(block["time"], dtype=float)
        if time.size == 0:
            return
        self._count += time.size
        residual = _to_display(block["residual"])
        ship = _to_display(block["ship_at_platform"])
        leg_error = (np.asarray(block["leg_lengths"]) - block["leg_lengths_desired"]) * 1e3
        window = time >= self.window_start
        for key, mask in (("window", window), ("all", slice(None))):
            part = self._parts[key]
            r, s, e = residual[mask], ship[mask], leg_error[mask]
            if r.shape[0] == 0:
                continue
            part["n"] += r.shape[0]
            part["amp"] = np.maximum(part["amp"], _peak(r))
            part["sq"] += np.sum(r**2, axis=0)
            part["ship"] = np.maximum(part["ship"], _peak(s))
            part["leg"] = np.maximum(part["leg"], _peak(e))
            part["leg_sq"] += np.sum(e**2, axis=0)
        self._valve = np.maximum(self._valve, _peak(np.asarray(block["currents"])))
        self._stroke = np.maximum(
            self._stroke, _peak(np.asarray(block["leg_lengths"]) - self._centre)
        )
        pressures = np.asarray(block["pressures"])
        self._pmax = max(self._pmax, float(pressures.max()))
        self._pmin = min(self._pmin, float(pressures.min()))
        loop = block.get("loop_residual")
        if loop is not None and len(loop):
            self._loop = max(self._loop, float(np.max(loop)))
        if all(key in block for key in _SPLIT_SERIES):
            parts = _split_parts(block)
            for key, mask in (("window", window), ("all", slice(None))):
                for name, values in parts.items():
                    part, chosen = self._split[key][name], values[mask]
                    if chosen.shape[0]:
                        part["n"] += chosen.shape[0]
                        part["amp"] = np.maximum(part["amp"], _peak(chosen))
                        part["sq"] += np.sum(chosen**2, axis=0)
        gains = block.get("estimator_confidence") if self.gate else None
        if gains is not None:
            gains = np.asarray(gains, dtype=float)
            for key, mask in (("window", window), ("all", slice(None))):
                part, chosen = self._confidence[key], gains[mask]
                if chosen.shape[0]:
                    part["n"] += chosen.shape[0]
                    part["sum"] += chosen.sum(axis=0)
                    part["min"] = np.minimum(part["min"], chosen.min(axis=0))
                    part["below"] += np.count_nonzero(chosen < CONFIDENCE_LEVEL, axis=0)

    def result(self) -> Metrics:
        """The figures of every sample added so far."""
        if self._count == 0:
            raise ResultsError("no sample to compute metrics from")
        part = self._parts["window"] if self._parts["window"]["n"] else self._parts["all"]
        n = part["n"]
        amp, ship_amp = part["amp"], part["ship"]
        ratio = np.where(
            ship_amp > 1e-9, 1.0 - amp / np.where(ship_amp > 1e-9, ship_amp, 1.0), np.nan
        )

        def named(values):
            return dict(zip(DOF_NAMES, np.asarray(values).tolist(), strict=True))

        return Metrics(
            window_start=self.window_start,
            residual_amplitude=named(amp),
            residual_rms=named(np.sqrt(part["sq"] / n)),
            residual_amplitude_with_transient=named(self._parts["all"]["amp"]),
            ship_motion_amplitude=named(ship_amp),
            compensation_ratio=named(ratio),
            leg_error_amplitude_mm=part["leg"].tolist(),
            leg_error_rms_mm=np.sqrt(part["leg_sq"] / n).tolist(),
            valve_usage=(self._valve / self.rated_current).tolist(),
            stroke_usage=(self._stroke / self._half).tolist(),
            peak_pressure_mpa=self._pmax / 1e6,
            min_pressure_mpa=self._pmin / 1e6,
            max_loop_residual_m=self._loop,
            sensing=self._sensing(),
        )

    def _sensing(self) -> dict[str, Any] | None:
        """The residual's split (see :func:`_split_parts`); None for a series without it."""
        key = "window" if self._parts["window"]["n"] else "all"
        split = self._split[key]
        if not split["residual_tracking"]["n"]:
            return None
        out = sensing_block(
            {name: (part["amp"], np.sqrt(part["sq"] / part["n"])) for name, part in split.items()}
        )
        gate = self._confidence[key]
        if gate["n"]:
            out.update(confidence_block(gate["sum"] / gate["n"], gate["min"],
                                        gate["below"] / gate["n"]))  # fmt: skip
        return out


def confidence_block(mean, least, below) -> dict[str, dict[str, float]]:
    """The confidence gate's entries of the ``sensing`` block, per DOF: its mean, its least
    value and the fraction of samples below :data:`CONFIDENCE_LEVEL`."""
    return {
        key: dict(zip(DOF_NAMES, np.asarray(values, dtype=float).tolist(), strict=True))
        for key, values in zip(_CONFIDENCE_KEYS, (mean, least, below), strict=True)
    }


def sensing_block(parts: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, Any]:
    """The ``sensing`` block of ``metrics.json`` from each part's (amplitude, RMS): per leg in
    mm for the leg parts, per DOF (mm, deg) for the others."""
    out: dict[str, Any] = {}
    for name, (amp, rms) in parts.items():
        if name.startswith("leg"):
            out[f"{name}_amplitude_mm"] = np.asarray(amp).tolist()
            out[f"{name}_rms_mm"] = np.asarray(rms).tolist()
        else:
            out[f"{name}_amplitude"] = dict(zip(DOF_NAMES, np.asarray(amp).tolist(), strict=True))
            out[f"{name}_rms"] = dict(zip(DOF_NAMES, np.asarray(rms).tolist(), strict=True))
    return out


def metrics_template() -> Metrics:
    """A :class:`Metrics` of zeros with every field, the ``sensing`` block (the confidence
    gate's entries too) included: the names
    and groups ``metrics.json`` can hold (for tables with fixed columns)."""
    dof = dict.fromkeys(DOF_NAMES, 0.0)
    legs = [0.0] * 6
    zeros = (np.zeros(6), np.zeros(6))
    sensing = sensing_block(dict.fromkeys(_SPLIT, zeros))
    sensing.update(confidence_block(np.zeros(6), np.zeros(6), np.zeros(6)))
    return Metrics(0.0, dof, dof, dof, dof, dof, legs, legs, legs, legs, 0.0, 0.0, 0.0,
                   sensing=sensing)  # fmt: skip


_SPLIT_SERIES = ("residual_sensing", "residual_tracking", "leg_lengths_reference", "ship_measured")
_SPLIT = (
    "residual_tracking",
    "residual_sensing",
    "leg_error_tracking",
    "leg_error_sensing",
    "estimate_error",
)


def _split_parts(block: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The parts of a block's residual, in mm and deg: the *tracking* part (the platform
    against the reference it was given), the *sensing* part (that reference against the one
    a perfect sensor gives: the platform's target), the same for the leg lengths (legs against
    the given reference's, and those against the true reference's), and the estimator's own
    error (the ship pose the reference was built from against the true one; angles wrapped)."""
    reference = np.asarray(block["leg_lengths_reference"], dtype=float)
    estimate = np.asarray(block["ship_measured"], dtype=float) - block["ship_pose"]
    estimate[:, 3:] = (estimate[:, 3:] + np.pi) % (2.0 * np.pi) - np.pi
    return {
        "residual_tracking": _to_display(block["residual_tracking"]),
        "residual_sensing": _to_display(block["residual_sensing"]),
        "leg_error_tracking": (np.asarray(block["leg_lengths"]) - reference) * 1e3,
        "leg_error_sensing": (reference - block["leg_lengths_desired"]) * 1e3,
        "estimate_error": _to_display(estimate),
    }


def compute_metrics(
    series: dict[str, np.ndarray],
    window_start: float,
    rated_current: float,
    stroke: tuple[float, float],
    gate: bool = False,
) -> Metrics:
    """Metrics of an in-memory series (see :mod:`stewart_pin.simulation.results` for the
    names): the whole series fed to one :class:`MetricsAccumulator` as a single block."""
    accumulator = MetricsAccumulator(window_start, rated_current, stroke, gate)
    accumulator.add(series)
    return accumulator.result()
