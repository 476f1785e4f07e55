"""The timer the benchmark scripts share."""

from __future__ import annotations

import statistics
import time


def batch_us(function, repeat: int, number: int) -> list[float]:
    """The mean time of ``number`` calls [us], for each of ``repeat`` batches (one warm-up
    call first)."""
    function()
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            function()
        samples.append((time.perf_counter() - start) / number * 1e6)
    return samples


def median_us(function, repeat: int = 7, number: int = 500) -> float:
    """Median over ``repeat`` runs of the mean time of ``number`` calls [us] (one warm-up)."""
    return statistics.median(batch_us(function, repeat, number))
