"""A ship motion on a grid of instants (``sample_steps``, the loop's blocks) against the same
motion at those times (``sample``)."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_pin.errors import ShipMotionError
from stewart_pin.ship import HarmonicMotion, RestMotion, SineMotion

EPS = np.finfo(float).eps


def _sea(m: int = 200, seed: int = 3, ramp: float = 0.0) -> HarmonicMotion:
    """A sum of ``m`` harmonics on all six coordinates, frequencies 0.2-3 rad/s (a sea's)."""
    rng = np.random.default_rng(seed)
    omegas = np.sort(rng.uniform(0.2, 3.0, m))
    amplitudes = rng.uniform(0.0, 0.05, (6, m))
    phases = rng.uniform(-np.pi, np.pi, (6, m))
    return HarmonicMotion(amplitudes, omegas, phases, ramp=ramp, centre=(0.0, 0.0, 5.0))


def _bound(motion: HarmonicMotion, k: int, t_max: float) -> np.ndarray:
    """(6,) bound on the difference of the k-th derivative between the grid and the direct
    sum. Both round each component's phase ``w t + phi`` (the direct sum in ``w t``, the
    grid in ``phi + w t0`` and ``w tau``) to within a few ulps of ``|w| t_max + 2 pi``, and
    sum ``m`` products in different orders (``m eps`` of the sum of the terms' sizes); each
    component's term moves by at most its size ``A w^k`` times its phase error. A factor 4
    over these."""
    w = motion.omegas
    m = w.shape[0]
    phase_error = 2.0 * EPS * (w.max() * t_max + 2.0 * np.pi)
    size = (np.abs(motion.amplitudes) * w**k).sum(axis=1)
    return 4.0 * (phase_error + 2.0 * m * EPS) * size


@pytest.mark.parametrize("first", [0, 1234, 600_000, 3_600_000])
def test_a_seas_grid_is_the_direct_sum_to_within_the_rounding_of_its_phases(first):
    motion = _sea()
    count, step = 2000, 1e-3
    times = (first + np.arange(count)) * step
    direct = motion.coordinates(times)
    grid = motion.coordinates_steps(first, count, step)
    for k in range(3):
        difference = np.abs(grid[k] - direct[k]).max(axis=0)
        assert np.all(difference <= _bound(motion, k, times[-1])), (k, difference)


def test_the_grid_samples_are_the_samples_of_its_instants_with_the_ramp():
    motion = _sea(ramp=10.0)
    first, count, step = 9000, 2000, 1e-3  # (the ramp ends inside the grid, at 10 s)
    times = (first + np.arange(count)) * step
    direct, grid = motion.sample(times), motion.sample_steps(first, count, step)
    np.testing.assert_array_equal(grid.time, times)
    # the ramp's product rule adds at most the ramp's rates (< 0.2 /s, 0.05 /s^2 for 10 s)
    # times the coordinates' bounds: a factor 3 on the coordinates' own
    scale = max(_bound(motion, k, times[-1]).max() for k in range(3)) * 3.0
    for name in ("coordinates", "coordinate_rates", "coordinate_accelerations"):
        np.testing.assert_allclose(getattr(grid, name), getattr(direct, name), rtol=0,
                                   atol=scale)  # fmt: skip
    # the states follow from the coordinates (|q| < 0.2 rad or m: their map is 1-Lipschitz
    # to within a factor 2 there, the twist's product terms another factor |rates| < 1)
    for name in ("rotation", "position", "twist", "acceleration"):
        np.testing.assert_allclose(getattr(grid, name), getattr(direct, name), rtol=0,
                                   atol=4.0 * scale)  # fmt: skip


def test_two_grids_of_other_shapes_in_turn_each_use_their_own_offsets():
    motion = _sea()
    # (the same count with another step, and back: the kept basis is keyed by both)
    for first, count, step in ((0, 2000, 1e-3), (500, 700, 2e-3), (0, 2000, 5e-4),
                               (0, 2000, 1e-3)):  # fmt: skip
        times = (first + np.arange(count)) * step
        direct = motion.coordinates(times)
        grid = motion.coordinates_steps(first, count, step)
        assert np.all(np.abs(grid[0] - direct[0]).max(axis=0)
                      <= _bound(motion, 0, times[-1]))  # fmt: skip


def test_a_sine_and_the_other_sources_give_their_direct_samples_bit_for_bit():
    """A grid too small for the basis to pay (one sine over a block), and a source without
    a grid evaluation of its own, are their direct samples."""
    sine = SineMotion.from_spec({"dof": "roll", "amplitude": "8 deg", "frequency": "0.1 Hz"})
    for motion in (sine, RestMotion()):
        times = (2000 + np.arange(2000)) * 1e-3
        direct, grid = motion.sample(times), motion.sample_steps(2000, 2000, 1e-3)
        for name in ("rotation", "position", "twist", "acceleration", "coordinates"):
            np.testing.assert_array_equal(getattr(grid, name), getattr(direct, name))


@pytest.mark.parametrize("step, count", [(0.0, 10), (-1e-3, 10), (np.nan, 10), (1e-3, -1)])
def test_a_grid_without_a_positive_step_or_count_is_refused(step, count):
    with pytest.raises(ShipMotionError, match="step"):
        _sea().sample_steps(0, count, step)
