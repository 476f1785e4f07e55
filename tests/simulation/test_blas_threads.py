"""The BLAS pools during a run (``Simulator(blas_threads=...)``): limited while the loop runs,
restored after, and the results the same with or without the limit."""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info

from stewart_pin.errors import SimulationError
from stewart_pin.runner import build_controller
from stewart_pin.simulation import Simulator, paper_run_spec

SEA = {
    "type": "irregular",
    "spectrum": {"type": "jonswap", "hs": "0.5 m", "tp": "8 s", "gamma": 3.3},
    "rao": {"type": "mss"},
    "heading": "180 deg",
    "seed": 1,
    "ramp": "1 s",
    "centre": [0.0, 0.0, 5.0],
}


def _spec():
    """A short sea run with a motion sensor and the estimator: the path whose products
    (the harmonics of a ship block, the filter's matrices) go through BLAS."""
    spec = paper_run_spec("roll-sine", "pid-ff", 0.3)
    return spec.replace(transient=0.1, ship_motion=SEA, sensor={"preset": "mru-standard"})


def _threads() -> list[int]:
    return [pool["num_threads"] for pool in threadpool_info()]


def _simulator(spec, **kwargs) -> Simulator:
    return Simulator(spec, build_controller(spec), **kwargs)


def test_the_pools_hold_one_thread_during_a_run_and_get_theirs_back_after():
    before = _threads()
    seen: list[list[int]] = []
    _simulator(_spec()).run(progress=lambda t: seen.append(_threads()))
    assert seen and all(all(n == 1 for n in threads) for threads in seen)
    assert _threads() == before


def test_the_results_do_not_depend_on_the_blas_threads():
    limited = _simulator(_spec()).run()
    free = _simulator(_spec(), blas_threads=None).run()
    assert limited.series.keys() == free.series.keys()
    for name, values in limited.series.items():
        np.testing.assert_array_equal(values, free.series[name], err_msg=name)


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "1"])
def test_a_bad_thread_count_is_refused_naming_what_is_allowed(bad):
    with pytest.raises(SimulationError, match="blas_threads must be a whole number >= 1"):
        _simulator(_spec(), blas_threads=bad)
