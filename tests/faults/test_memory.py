"""Memory stays flat on long runs (issue 9): a fast check of what the soak run measures."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.simulation.simulator import _quaternions
from stewart_pin.states import rotation_from_rpy

_PROBE = r"""
import gc, os, sys, tempfile
from stewart_pin.simulation import Simulator, ValvesClosed, paper_run_spec

def rss():
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6

spec = paper_run_spec("roll-sine", "pid", 30.0).replace(transient=1.0)
directory = tempfile.mkdtemp()
growth = []
for k in range(2):  # the first run absorbs one-time allocations (compilation, HDF5)
    simulator = Simulator(spec, ValvesClosed())
    gc.collect()
    before = rss()
    simulator.run(os.path.join(directory, str(k)), keep_series=False)
    del simulator
    gc.collect()
    growth.append(rss() - before)
print(growth[-1])
"""


def test_compiled_quaternions_equal_pinocchio():
    rng = np.random.default_rng(40)
    rotations = np.array([rotation_from_rpy(*rng.uniform(-3, 3, 3)) for _ in range(200)])
    ours = _quaternions(rotations)
    theirs = np.array([pin.Quaternion(r).coeffs() for r in rotations])
    theirs *= np.sign(theirs[:, 3:4])  # same rotation, w >= 0
    np.testing.assert_allclose(ours, theirs, atol=1e-15)


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs Linux /proc")
def test_resident_memory_stays_flat_over_a_streamed_run():
    """A second 30 s streamed run in a fresh process grows the RSS by less than 1.5 MB.

    (Before the fix the integration loop leaked 0.16 MB per simulated second: 4.8 MB here.)
    """
    out = subprocess.run(
        [sys.executable, "-c", _PROBE], check=True, capture_output=True, text=True, timeout=600
    )
    growth = float(out.stdout.strip().splitlines()[-1])
    assert growth < 1.5, f"RSS grew {growth:.2f} MB over 30 simulated seconds"
