"""What an MRU's accelerometer noise allows: the smallest heave error any estimator can reach
on the head sea (``benchmarks/_cases.py``), the non-causal Wiener bound with the sea's own
spectrum known, per preset.

    python benchmarks/bench_heave_bound.py

The unit's heave (and the estimator's) comes from its accelerometers twice integrated: their
white noise (one-sided PSD ``2 sigma^2 / f_s``; in the vertical the attitude noise leaks
no gravity to first order) is, as a heave, ``S_n(w) = S_a / w^4``. With the sea's heave
spectrum ``S_p`` known exactly and the whole record at hand, the least error is
``int S_p S_n / (S_p + S_n) df``; a causal filter that knows only a design sea does worse.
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
        print(
            f"{name}: accelerometer {p.acceleration_noise:g} m/s^2 per sample at "
            f"{p.sample_rate:g} Hz: heave error >= {bound * 1e3:.2f} mm RMS "
            f"({100 * bound / rms:.1f} % of the heave)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
