"""What an MRU's accelerometer noise allows: the smallest heave error any estimator can reach
on the head sea (``benchmarks/_cases.py``), the non-causal Wiener bound with the sea's own
spectrum known, per preset.

    python benchmarks/bench_heave_bound.py

The unit's heave (and the estimator's) comes from its accelerometers twice integrated: their
white noise (one-sided PSD ``2 sigma^2 / f_s``; in the vertical the attitude noise leaks
no gravity to first order) is, as a heave, ``S_n(w) = S_a / w^4``. With the sea's heave
spectrum ``S_p`` known exactly and the whole record at hand, the least error is
``int S_p S_n / (S_p + S_n) df``. A real-time estimator is causal: it sees the past only.
Its least error with the same spectrum known is the causal Wiener filter's, computed here by
spectral factorisation (Kolmogorov's cepstral method on a 4 Hz grid): the acceleration
readings' spectrum ``S_y = w^4 S_p + S_a`` factored into ``|G|^2`` with ``G`` minimum-phase,
the heave's projection on the innovations ``c = IFFT(S_py / conj(G))`` (``S_py = -w^2 S_p``)
kept at lags >= 0, and the error ``var(p) - sum c_j^2``. Checked against the steady-state
Kalman filter of the estimator's own wave model (its Riccati covariance: 10.92 mm for the
0.125 Hz, damping 0.2, 0.05 m model at 1e-6 (m/s^2)^2 s; this computation gives 10.91 mm).
A causal filter that knows only a design sea, or learns the sea as it goes, does worse still.
The heave RMS is that of the ship frame (the platform's base) over 1200 s, sampled at 20 Hz.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _cases import HEAD_SEA  # noqa: E402

from stewart_pin.ship import SENSOR_PRESETS, MotionSensorParams, motion_from_spec  # noqa: E402


def causal_bound(frequencies, spectrum, density, rate=4.0, n=2**16) -> float:
    """The causal Wiener filter's heave error RMS [m]: heave of one-sided spectrum
    ``spectrum`` [m^2/Hz] at ``frequencies`` [Hz], estimated from accelerations with white
    noise of one-sided density ``density`` [(m/s^2)^2/Hz] (module docstring)."""
    f = np.abs(np.fft.fftfreq(n, 1.0 / rate))
    s_p = np.interp(f, frequencies, spectrum, right=0.0) * 0.5 * rate  # (two-sided, per bin)
    w = 2.0 * math.pi * f
    s_y = w**4 * s_p + 0.5 * density * rate
    cepstrum = np.fft.ifft(np.log(s_y)).real
    fold = np.zeros(n)
    fold[0], fold[n // 2] = 0.5 * cepstrum[0], 0.5 * cepstrum[n // 2]
    fold[1 : n // 2] = cepstrum[1 : n // 2]
    g = np.exp(np.fft.fft(fold))  # (minimum phase, |g|^2 = s_y)
    c = np.fft.ifft(-(w**2) * s_p / np.conj(g))
    variance = float(np.sum(s_p)) / n
    return math.sqrt(max(variance - float(np.sum(np.abs(c[: n // 2]) ** 2)), 0.0))


def main() -> int:
    motion = motion_from_spec({**HEAD_SEA, "ramp": "0 s"})
    rate, duration = 20.0, 1200.0
    times = np.arange(0.0, duration, 1.0 / rate)
    heave = motion.sample(times).coordinates[:, 2]
    heave = heave - heave.mean()
    n = heave.size
    frequencies = np.fft.rfftfreq(n, 1.0 / rate)
    df = frequencies[1]
    periodogram = 2.0 * np.abs(np.fft.rfft(heave)) ** 2 / (n * rate)
    spectrum = np.convolve(periodogram, np.ones(9) / 9.0, mode="same")  # (a fair estimate)
    omega = 2.0 * math.pi * np.maximum(frequencies, df)
    rms = float(heave.std())
    print(f"head sea, heave RMS at the ship frame {rms * 1e3:.1f} mm")
    for name in sorted(SENSOR_PRESETS):
        p = MotionSensorParams.from_dict({"preset": name})
        density = 2.0 * p.acceleration_noise**2  # (the vertical: no gravity leak)
        noise = density / p.sample_rate / omega**4
        bound = math.sqrt(float(np.sum(spectrum * noise / (spectrum + noise)) * df))
        causal = causal_bound(frequencies, spectrum, density / p.sample_rate)
        print(
            f"{name}: accelerometer {p.acceleration_noise:g} m/s^2 per sample at "
            f"{p.sample_rate:g} Hz: heave error >= {bound * 1e3:.2f} mm RMS "
            f"({100 * bound / rms:.1f} % of the heave) with the whole record, >= "
            f"{causal * 1e3:.2f} mm ({100 * causal / rms:.1f} %) in real time (causal)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
