"""Memory stays flat on long runs (issue 9): a fast check of what the soak run measures."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.simulation.simulator import _quaternions
from stewart_pin.states import rotation_from_rpy

_PROBE = r"""
import json, os, sys, tempfile
from stewart_pin.simulation import Simulator, ValvesClosed, paper_run_spec

def rss():
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6

spec = paper_run_spec("roll-sine", "pid", float(sys.argv[1])).replace(transient=1.0)
directory = tempfile.mkdtemp()
# a warm-up run absorbs the one-time allocations (compilation, HDF5's first file)
Simulator(spec.replace(duration=4.0), ValvesClosed()).run(os.path.join(directory, "warm"),
                                                          keep_series=False)
samples, due = [], [0.0]

def progress(t):
    if t >= due[0]:
        samples.append((t, rss()))
        due[0] += float(sys.argv[2])

Simulator(spec, ValvesClosed()).run(os.path.join(directory, "run"), progress=progress,
                                    keep_series=False)
print(json.dumps(samples))
"""


def test_compiled_quaternions_equal_pinocchio():
    rng = np.random.default_rng(40)
    rotations = np.array([rotation_from_rpy(*rng.uniform(-3, 3, 3)) for _ in range(200)])
    ours = _quaternions(rotations)
    theirs = np.array([pin.Quaternion(r).coeffs() for r in rotations])
    theirs *= np.sign(theirs[:, 3:4])  # same rotation, w >= 0
    np.testing.assert_allclose(ours, theirs, atol=1e-15)


DURATION = 60.0  # s simulated in the measured run
EVERY = 2.5  # s simulated between RSS samples
SETTLE = 10.0  # s: samples before it are left out (the first HDF5 chunks, the first blocks)
LEAK_FOUND = 0.16  # MB per simulated second: the integration loop's leak before its fix
BOUND = 0.03  # MB per simulated second


def _growth_rate(t: np.ndarray, y: np.ndarray) -> float:
    """The RSS growth [MB per simulated second] from the first sample to the last, net of the
    largest single step between two samples: one jump (an allocator arena, a page of HDF5
    metadata mapped once) is left out whatever its size, while a steady leak, spread over
    every interval, loses only one interval's share (1/20) of its growth."""
    steps = np.diff(y)
    return float((y[-1] - y[0] - max(steps.max(), 0.0)) / (t[-1] - t[0]))


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs Linux /proc")
def test_resident_memory_stays_flat_over_a_streamed_run():
    """The RSS over 50 simulated seconds of a streamed run (after a warm-up run and 10 s)
    grows by less than 0.03 MB per simulated second, net of its largest single step.

    Why this bound: the leak this guards against (the integration loop, before its fix) was
    0.16 MB/s, 5x the bound; a steady leak a fifth as large still fails it. This code
    measures 0 to 0.002 MB/s. The former check, one run's difference below 1.5 MB, flaked at
    1.58 MB: it measured the 1.6 MB the RSS gains in the first seconds of a run (here before
    t = 10 s, left out); one jump of any size later is left out too. Checked with a
    deliberate leak (each ship-motion block kept: 0.34-0.37 MB/s): fails.
    """
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, str(DURATION), str(EVERY)],
        check=True, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    samples = np.array(json.loads(out.stdout.strip().splitlines()[-1]))
    kept = samples[samples[:, 0] >= SETTLE]
    assert len(kept) >= 20, samples
    slope = _growth_rate(kept[:, 0], kept[:, 1])
    assert slope < BOUND, (
        f"RSS grows {slope:.3f} MB per simulated second (bound {BOUND}, the leak fixed "
        f"before: {LEAK_FOUND}); samples (t [s], RSS [MB]): {kept.tolist()}"
    )
