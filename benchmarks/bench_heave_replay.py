"""The estimator alone on the head sea (``benchmarks/_cases.py``): each preset's readings
through the estimator at the unit's own sample instants, no controller, against the truth.

    python benchmarks/bench_heave_replay.py                            # the default tuning
    python benchmarks/bench_heave_replay.py --estimator '{"heave_margin": 3}' --duration 60

Prints per preset the heave error RMS of the output (what the reference is given: predicted,
through the output stage and the confidence gate) over ``--settle``-``--duration`` s, the
share of the peak heave it removes (``1 - max |error| / max |heave|``, the compensation
ratio's form), the learned sea (peak frequency and RMS heave) and the heave gain at the end.
Seconds per preset: the way to try an estimator tuning before a closed-loop run.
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


def replay(preset: str, estimator_spec: dict, duration: float, settle: float) -> dict:
    motion = motion_from_spec(HEAD_SEA)
    sensor = sensor_from_spec({"preset": preset, "seed": 1})
    times = np.arange(0.0, duration, 1.0 / sensor.params.sample_rate)
    states, stamps = sensor.measure_block(times, motion)
    estimator = estimator_from_spec(estimator_spec, sensor.params)
    heave = np.array([
        ship_coordinates(estimator.reading(t, SensorReading(state, stamp)).ship)[0, 2]
        for t, state, stamp in zip(times, states, stamps, strict=True)
    ])  # fmt: skip
    truth = motion.sample(times).coordinates[:, 2]
    keep = times >= settle
    error = heave[keep] - truth[keep]
    frequency, level = estimator.sea_band
    return {
        "rms_mm": float(np.sqrt(np.mean(error**2)) * 1e3),
        "removed": float(1.0 - np.abs(error).max() / np.abs(truth[keep]).max()),
        "sea_hz": frequency, "sea_mm": level * 1e3, "heave_gain": float(estimator.confidence[2]),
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
