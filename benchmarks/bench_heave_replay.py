"""The estimator alone on the head sea (``benchmarks/_cases.py``): each preset's readings
through the estimator at the unit's own sample instants, no controller, against the truth.

    python benchmarks/bench_heave_replay.py                            # the default tuning
    python benchmarks/bench_heave_replay.py --estimator '{"heave_margin": 3}' --duration 60

Prints per preset the heave error RMS of the output (what the reference is given: predicted,
through the output stage and the confidence gate) over ``--settle``-``--duration`` s, the
share of the peak heave it removes (``1 - max |error| / max |heave|``, the compensation
ratio's form), the learned sea (peak frequency and RMS heave) and the heave gain at the end.
Seconds per preset: the way to try an estimator tuning before a closed-loop run.

A second line says where the error is: the output's error split by frequency (below
``_LOW_BAND`` Hz: the window's mean and the slow drift of twice-integrated accelerations;
the wave band up to ``_HIGH_BAND`` Hz; above it), the filter's own estimate's error
(:meth:`~stewart_pin.estimation.WaveKalmanEstimator.coordinates`: before the output stage and
the gate, with the same prediction over the latency), the filter's own predicted heave error
(its covariance's RMS over the window: against the measured error, how consistent the filter
is about heave) and the unit's own heave output's error (what the estimator starts from).
The band split is a periodogram of the window (resolution ``1 / (duration - settle)``).
With the heave bank (the default) a third line gives its models' weights at the end.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _cases import HEAD_SEA  # noqa: E402

from stewart_pin.estimation import estimator_from_spec, ship_coordinates  # noqa: E402
from stewart_pin.ship import SENSOR_PRESETS, motion_from_spec, sensor_from_spec  # noqa: E402
from stewart_pin.simulation.faults import SensorReading  # noqa: E402

_LOW_BAND = 0.06  # Hz: below the wave band (periods over 17 s)
_HIGH_BAND = 0.3  # Hz: above the head sea's wave band (periods under 3.3 s)


def band_rms(error: np.ndarray, rate: float) -> tuple[float, float, float]:
    """The RMS [same unit as ``error``] of ``error`` (sampled at ``rate`` Hz) below
    ``_LOW_BAND`` (its mean included), between the bands and above ``_HIGH_BAND``, from its
    periodogram (the three add up in quadrature to the whole RMS, Parseval)."""
    n = error.size
    power = np.abs(np.fft.rfft(error)) ** 2 / n**2
    power[1:] *= 2.0
    if n % 2 == 0:
        power[-1] *= 0.5  # (the Nyquist bin is not doubled)
    f = np.fft.rfftfreq(n, 1.0 / rate)
    low, high = f < _LOW_BAND, f >= _HIGH_BAND
    wave = ~(low | high)
    return tuple(float(np.sqrt(power[m].sum())) for m in (low, wave, high))


def replay(preset: str, estimator_spec: dict, duration: float, settle: float) -> dict:
    motion = motion_from_spec(HEAD_SEA)
    sensor = sensor_from_spec({"preset": preset, "seed": 1})
    times = np.arange(0.0, duration, 1.0 / sensor.params.sample_rate)
    states, stamps = sensor.measure_block(times, motion)
    estimator = estimator_from_spec(estimator_spec, sensor.params)
    heave, own, own_sd = np.empty((3, times.size))
    for i, (t, state, stamp) in enumerate(zip(times, states, stamps, strict=True)):
        heave[i] = ship_coordinates(estimator.reading(t, SensorReading(state, stamp)).ship)[0, 2]
        q, covariance = estimator.coordinates(t)
        own[i], own_sd[i] = q[0, 2], covariance[2, 0, 0]
    unit = np.array([ship_coordinates(state)[0, 2] for state in states])
    truth = motion.sample(times).coordinates[:, 2]
    keep = times >= settle
    error = heave[keep] - truth[keep]
    frequency, level = estimator.sea_band

    def rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(x**2)) * 1e3)

    return {
        "rms_mm": rms(error),
        "removed": float(1.0 - np.abs(error).max() / np.abs(truth[keep]).max()),
        "sea_hz": frequency, "sea_mm": level * 1e3, "heave_gain": float(estimator.confidence[2]),
        "bands_mm": [1e3 * v for v in band_rms(error, sensor.params.sample_rate)],
        "filter_mm": rms(own[keep] - truth[keep]),
        "filter_sd_mm": float(np.sqrt(np.mean(own_sd[keep])) * 1e3),
        "unit_mm": rms(unit[keep] - truth[keep]),
        "bank": estimator.heave_models,
    }  # fmt: skip


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--estimator", type=json.loads, default={},
                        help="the [estimator] table as JSON")  # fmt: skip
    parser.add_argument("--presets", nargs="+", default=sorted(SENSOR_PRESETS),
                        choices=sorted(SENSOR_PRESETS))  # fmt: skip
    parser.add_argument("--duration", type=float, default=60.0, help="s (the benchmark's 60)")
    parser.add_argument("--settle", type=float, default=15.0, help="s (the benchmark's 15)")
    args = parser.parse_args(argv)
    for preset in args.presets:
        r = replay(preset, args.estimator, args.duration, args.settle)
        print(
            f"{preset}: heave error {r['rms_mm']:.2f} mm RMS, {100 * r['removed']:.1f} % of the "
            f"peak heave removed; learned sea {r['sea_hz']:.3f} Hz, {r['sea_mm']:.0f} mm RMS; "
            f"heave gain {r['heave_gain']:.2f}",
            flush=True,
        )
        low, wave, high = r["bands_mm"]
        print(
            f"  output error by band: below {_LOW_BAND:g} Hz {low:.2f}, wave band {wave:.2f}, "
            f"above {_HIGH_BAND:g} Hz {high:.2f} mm; the filter's own estimate "
            f"{r['filter_mm']:.2f} mm (its covariance says {r['filter_sd_mm']:.2f}); the "
            f"unit's heave {r['unit_mm']:.2f} mm",
            flush=True,
        )
        if r["bank"] is not None:
            weights = ", ".join(f"{f:.3f} Hz {w:.2f}" for f, w in
                                zip(r["bank"].centres, r["bank"].weights, strict=True)
                                if w >= 0.05)  # fmt: skip
            print(f"  heave bank's weights at the end (those >= 0.05): {weights}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
