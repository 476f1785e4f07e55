"""Memory stays flat on long runs (issue 9): a fast check of what the soak run measures."""

from __future__ import annotations

import gc
import os

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.simulation import Simulator, ValvesClosed, paper_run_spec
from stewart_pin.simulation.simulator import _quaternions
from stewart_pin.states import rotation_from_rpy


def _rss_mb() -> float:
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def test_compiled_quaternions_equal_pinocchio():
    rng = np.random.default_rng(40)
    rotations = np.array([rotation_from_rpy(*rng.uniform(-3, 3, 3)) for _ in range(200)])
    ours = _quaternions(rotations)
    theirs = np.array([pin.Quaternion(r).coeffs() for r in rotations])
    theirs *= np.sign(theirs[:, 3:4])  # same rotation, w >= 0
    np.testing.assert_allclose(ours, theirs, atol=1e-15)


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs Linux /proc")
def test_resident_memory_stays_flat_over_a_streamed_run(tmp_path):
    """30 s of simulated sea streamed to disk, after a warm-up run: RSS grows < 1.5 MB.

    (Before the fix the integration loop leaked 0.16 MB per simulated second, 4.8 MB here.)
    """
    spec = paper_run_spec("roll-sine", "pid", 30.0).replace(transient=1.0)
    simulator = Simulator(spec.replace(duration=3.0), ValvesClosed())
    simulator.run(tmp_path / "warm", keep_series=False)
    simulator = Simulator(spec, ValvesClosed())
    gc.collect()
    before = _rss_mb()
    simulator.run(tmp_path / "run", keep_series=False)
    gc.collect()
    assert _rss_mb() - before < 1.5
