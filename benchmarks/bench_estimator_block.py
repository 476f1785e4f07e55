"""The Kalman estimator's compiled block alone: its cost per controller sample on the head sea
(``benchmarks/_cases.py``), mru-standard, 1 kHz controller samples in blocks of 200 (as a
simulation hands them over), against the per-sample NumPy ``reading``.

    python benchmarks/bench_estimator_block.py [--repeat 4]

The first 2 s fill the block's tables (and compile on an empty cache); the next 8 s are timed,
best and median of ``--repeat`` fresh estimators. Wall time: on a loaded machine take the best.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _cases import HEAD_SEA  # noqa: E402

from stewart_pin.estimation import estimator_from_spec  # noqa: E402
from stewart_pin.ship import motion_from_spec, sensor_from_spec  # noqa: E402
from stewart_pin.simulation.faults import SensorReading  # noqa: E402
from stewart_pin.states import ShipSamples  # noqa: E402

_BLOCK = 200


def _part(samples: ShipSamples, start: int, end: int) -> ShipSamples:
    return ShipSamples(*(array[start:end] for array in samples))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=4)
    args = parser.parse_args(argv)
    motion = motion_from_spec(HEAD_SEA)
    sensor = sensor_from_spec({"preset": "mru-standard", "seed": 1})
    times = np.arange(0.0, 10.0, 1e-3)
    samples = sensor.measure_block_arrays(times, motion)
    warm, n = 2000, len(times)
    block_us, numpy_us = [], []
    for _ in range(args.repeat):
        estimator = estimator_from_spec({}, sensor.params)
        estimator.readings_block(times[:warm], _part(samples, 0, warm))
        start = time.perf_counter()
        for k in range(warm, n, _BLOCK):
            estimator.readings_block(times[k : k + _BLOCK], _part(samples, k, k + _BLOCK))
        block_us.append((time.perf_counter() - start) / (n - warm) * 1e6)
    reference = estimator_from_spec({}, sensor.params)
    readings = [SensorReading(samples.state(i), float(samples.stamps[i])) for i in range(n)]
    for i in range(warm):
        reference.reading(float(times[i]), readings[i])
    start = time.perf_counter()
    for i in range(warm, n):
        reference.reading(float(times[i]), readings[i])
    numpy_us.append((time.perf_counter() - start) / (n - warm) * 1e6)
    print(
        f"compiled block: {min(block_us):.2f} us a controller sample (best of {args.repeat}; "
        f"median {np.median(block_us):.2f}); NumPy reading: {numpy_us[0]:.0f} us"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
