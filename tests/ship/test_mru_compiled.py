"""The motion reference unit's compiled runs of samples against its NumPy sample one at a
time (``MotionSensor(..., compiled=False)``, each sample's draws from its own
``default_rng([seed, k, 1])``): the same keyed draws (the compiled runs compute the generators'
seeding at once), the same outputs to rounding, the same state.

The bound: the kernel sums the 3x3 products in plain loops (NumPy: BLAS) and builds the
measured rotation in closed form (NumPy: Pinocchio's ``rpyToMatrix``), an ulp or so apart per
operation (measured: 2e-16 on the rotations, 1e-14 m/s on the twists); the heave filter's
recursion carries them (its slow state ``y``, about the integral of the heave, to 4e-12 over
30 s). Bound: 1e-12 of each output's largest value, 1e-10 on the state (a drift decayed with
the wrong constant or a dropped noise term differs by 1e-4 and more). The quantised outputs
may differ by one quantum where a value lands within an ulp of a half-quantum: about one in
1e13 samples, never in these runs.
"""

from __future__ import annotations

import numpy as np
import pytest

from stewart_pin.ship import MotionSensor, motion_from_spec
from stewart_pin.ship.sensor import sensor_params_from_spec

SEA = {"type": "scenario", "name": "roll-sine"}
UNITS = {
    "mru-high-grade": {"preset": "mru-high-grade", "seed": 3},
    "mru-standard": {"preset": "mru-standard", "seed": 5},
    # a seed of two 32-bit words (the keyed draws' seeding computed at once must follow
    # NumPy's SeedSequence there too)
    "mru-basic, a 41-bit seed": {"preset": "mru-basic", "seed": 2**40 + 5},
    # every option at once: drifts, differenced angular acceleration, quanta, biases, no
    # heave filter (the position measured directly)
    "drifting, differenced, quantised": {
        "sample_rate": 100.0, "latency": 0.004, "seed": 11, "angle_noise": 1e-4,
        "angular_rate_noise": 5e-4, "position_noise": 0.005, "velocity_noise": 0.005,
        "acceleration_noise": 0.01, "angle_bias_instability": 2e-4,
        "angular_rate_bias_instability": 1e-4, "acceleration_bias_instability": 0.002,
        "bias_correlation_time": 60.0, "angular_acceleration": "differenced",
        "angle_resolution": 1e-5, "angular_rate_resolution": 1e-5,
        "acceleration_resolution": 1e-4, "position_resolution": 1e-4,
        "angle_bias": [1e-3, -2e-3, 0.0], "acceleration_bias": [0.01, 0.0, -0.02],
    },
}  # fmt: skip


def _pair(spec):
    params = sensor_params_from_spec(spec)
    return MotionSensor(params), MotionSensor(params, compiled=False)


@pytest.mark.parametrize("unit", list(UNITS))
def test_the_compiled_unit_gives_the_numpy_units_outputs_and_state(unit):
    """20 s at 1 kHz read in three blocks: outputs and the unit's state after each."""
    compiled, reference = _pair(UNITS[unit])
    motion = motion_from_spec(SEA)
    times = np.arange(0.0, 20.0, 1e-3)
    for block in (slice(0, 3000), slice(3000, 11000), slice(11000, None)):
        fast = compiled.measure_block_arrays(times[block], motion)
        slow = reference.measure_block_arrays(times[block], motion)
        np.testing.assert_array_equal(fast.stamps, slow.stamps)
        assert not fast.nan.any() and not slow.nan.any()
        for name, a, b in zip(fast._fields[:4], fast[:4], slow[:4], strict=True):
            assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max(), name
        state, wanted = compiled.get_state(), reference.get_state()
        assert set(state) == set(wanted)
        for name, value in wanted.items():
            assert np.abs(state[name] - value).max() <= 1e-10 * np.abs(value).max(), name


def test_the_compiled_units_outputs_depend_only_on_the_seed():
    """Two units of one seed, read in different blocks: the same outputs, bit for bit (the
    draws are keyed by the sample); another seed: other noise."""
    motion = motion_from_spec(SEA)
    times = np.arange(0.0, 5.0, 1e-3)
    a = MotionSensor(sensor_params_from_spec(UNITS["mru-standard"]))
    b = MotionSensor(sensor_params_from_spec(UNITS["mru-standard"]))
    whole = a.measure_block_arrays(times, motion)
    parts = [b.measure_block_arrays(times[s], motion) for s in (slice(0, 1234), slice(1234, None))]
    for k in range(5):
        np.testing.assert_array_equal(whole[k], np.concatenate([p[k] for p in parts]))
    other = MotionSensor(sensor_params_from_spec({**UNITS["mru-standard"], "seed": 6}))
    assert not np.array_equal(other.measure_block_arrays(times, motion).twists, whole.twists)


def test_the_arrays_are_the_states_of_measure_block():
    """``measure_block_arrays`` and ``measure_block``: the same values (a fresh unit each)."""
    motion = motion_from_spec(SEA)
    times = np.arange(0.0, 2.0, 1e-3)
    spec = UNITS["mru-high-grade"]
    arrays = MotionSensor(sensor_params_from_spec(spec)).measure_block_arrays(times, motion)
    states, stamps = MotionSensor(sensor_params_from_spec(spec)).measure_block(times, motion)
    np.testing.assert_array_equal(arrays.stamps, stamps)
    for k, name in enumerate(("rotation", "position", "twist", "acceleration")):
        np.testing.assert_array_equal(arrays[k], [s.arrays()[k] for s in states], err_msg=name)
