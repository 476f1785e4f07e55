"""The compiled loop (one kernel per mechanism interval, :meth:`Simulator._block_compiled`)
against the general composition one sample at a time (``Simulator(block_ahead=False)``, the
reference): the same arithmetic in the same order, so every series, the events, the
controller's state and signals and the end state must be equal bit for bit (no tolerance:
any difference is a defect of the compiled copy of a state update)."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_pin.runner import build_controller, build_simulator
from stewart_pin.simulation import SERIES, Simulator, load_results, paper_run_spec
from stewart_pin.simulation._step import (
    ROW_CURRENTS,
    ROW_LEGS_REFERENCE,
    ROW_LOOP_RESIDUAL,
    ROW_MODE,
    ROW_PRESSURES,
    ROW_SHIP_MEASURED,
    ROW_SHIP_POSE,
    ROW_SIZE,
    ROW_TIME,
)

_MRU = {"preset": "mru-high-grade", "seed": 3}
_BEYOND = {"type": "sine", "dof": "roll", "amplitude": 0.3, "frequency": 0.25}


def _spec(duration: float, **changes):
    spec = paper_run_spec("roll-sine", "adaptive-robust", duration)
    return spec.replace(transient=min(1.5, duration / 2), output_rate=250.0, **changes)


def _general(spec, ahead: bool) -> Simulator:
    """The reference: the general composition one step at a time, with the sensor's readings
    and the estimator's estimates computed a block ahead (``ahead``: the same estimator block
    the compiled loop reads; the controller then offers no compiled law, the documented
    protocol's None) or one sample at a time (``block_ahead=False``)."""
    controller = build_controller(spec)
    if ahead:
        controller.compiled_law = lambda dt: None
    return Simulator(spec, controller, block_ahead=ahead)


def _both(spec, ahead: bool = False):
    fast = Simulator(spec, build_controller(spec))
    full = _general(spec, ahead)
    return (fast, fast.run()), (full, full.run())


def test_the_output_row_layout_follows_the_series_table():
    """The compiled loop writes an output sample as one row of floats: the series in the
    order and widths of SERIES (a scalar one column)."""
    at = 0
    starts = {}
    for name, (width, _, _) in SERIES.items():
        starts[name] = at
        at += max(width, 1)
    assert at == ROW_SIZE
    assert (starts["time"], starts["ship_pose"], starts["currents"], starts["pressures"]) == (
        ROW_TIME, ROW_SHIP_POSE, ROW_CURRENTS, ROW_PRESSURES,
    )  # fmt: skip
    assert (starts["loop_residual"], starts["mode"]) == (ROW_LOOP_RESIDUAL, ROW_MODE)
    assert starts["leg_lengths_reference"] == ROW_LEGS_REFERENCE
    assert starts["ship_measured"] == ROW_SHIP_MEASURED


@pytest.mark.parametrize(
    "case, changes, expected",
    [
        ("ideal sensor", {}, None),
        # (against the general steps on the same estimator block: the per-sample estimator
        # of block_ahead=False sums in another order, see the bound test below)
        ("MRU and Kalman", {"sensor": _MRU}, None),
        # the supervisor reduces and changes the reference: those samples are given back
        ("supervisor reduced", {"ship_motion": _BEYOND}, "reference_beyond_stroke"),
        # a fault: the general composition one step at a time in both runs
        ("valve fault", {"faults": ({"type": "valve_stuck", "time": 0.5, "leg": 2},)},
         "fault_injected"),
    ],
)  # fmt: skip
def test_the_compiled_loop_equals_the_general_composition_bit_for_bit(case, changes, expected):
    duration = 2.5 if case == "supervisor reduced" else 1.2
    (fast_sim, fast), (full_sim, full) = _both(_spec(duration, **changes), "sensor" in changes)
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    kinds = {event["kind"] for event in full.events}
    assert (expected in kinds) if expected else not kinds, kinds
    steps = int(round(duration / fast.spec.step))
    assert full_sim.compiled_steps == 0
    if case == "valve fault":
        assert fast_sim.compiled_steps == 0  # (faults: not in the compiled loop yet)
    elif case == "supervisor reduced":
        assert 0 < fast_sim.compiled_steps < steps - 100  # samples given back, loop resumed
    else:
        assert fast_sim.compiled_steps >= steps - 2  # all but the first sample(s)
    # the controller's state and its last sample's signals: the arrays the kernel updated
    fast_state, full_state = fast_sim.controller.get_state(), full_sim.controller.get_state()
    assert fast_state.keys() == full_state.keys()
    for name, value in full_state.items():
        np.testing.assert_array_equal(fast_state[name], value, err_msg=name)
    fast_signals, full_signals = fast_sim.controller.signals(), full_sim.controller.signals()
    assert fast_signals.keys() == full_signals.keys()
    for name, value in full_signals.items():
        np.testing.assert_array_equal(fast_signals[name], value, err_msg=name)
    fast_sup, full_sup = fast_sim.supervisor.get_state(), full_sim.supervisor.get_state()
    for name in ("_load_filtered", "_load_baseline", "_last_time", "_time_before", "mode"):
        assert fast_sup[name] == full_sup[name], name
    np.testing.assert_array_equal(fast_sup["_last_legs"], full_sup["_last_legs"])
    np.testing.assert_array_equal(fast_sup["_previous_values"], full_sup["_previous_values"])


def test_with_a_sensor_the_compiled_loop_agrees_with_one_sample_at_a_time_within_rounding():
    """Against ``block_ahead=False`` (the sensor and the estimator one sample at a time in
    NumPy) the compiled estimator block sums in another order: its estimates differ by
    ~1e-15 relative (tests/estimation/test_kalman_block.py), and the closed loop carries that
    rounding, not more. Bound: 1e-7 of each series' largest value (1e-12 m on the loop-closure
    residual), as tests/simulation/test_simulator.py states for the block path (observed:
    1.3e-9); events equal."""
    spec = _spec(1.2, sensor=_MRU)
    fast_sim = Simulator(spec, build_controller(spec))
    fast = fast_sim.run()
    full = _general(spec, False).run()
    assert fast_sim.compiled_steps > 1000
    for name, values in full.series.items():
        # (the loop-closure residual is itself rounding, ~1e-15 m: bounded absolutely, 1 pm)
        bound = 1e-12 if name == "loop_residual" else 1e-7 * float(np.abs(values).max())
        assert np.all(np.abs(fast.series[name] - values) <= bound), name
    assert fast.events == full.events


def test_a_run_resumed_from_a_checkpoint_of_the_compiled_loop_equals_the_whole_run(tmp_path):
    """Checkpoints are written at block boundaries (2 s), from the state the compiled loop
    left (the controller's and the supervisor's arrays, the mechanism terms, the held
    command); a run stopped at 2.5 s and resumed from the 2 s checkpoint gives the whole run's
    series bit for bit."""
    spec = _spec(3.0, checkpoint_interval=2.0)
    whole = build_simulator(spec).run(tmp_path / "whole")

    def stop(t):
        if t >= 2.5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(tmp_path / "cut", progress=stop)
    simulator = build_simulator(spec)
    resumed = simulator.resume(tmp_path / "cut", keep_series=True)
    assert resumed.status == "complete"
    assert simulator.compiled_steps > 900  # (the resumed second ran in the compiled loop)
    on_disk = load_results(tmp_path / "cut")
    for name, values in whole.series.items():
        np.testing.assert_array_equal(resumed.series[name], values, err_msg=name)
        np.testing.assert_array_equal(on_disk.series[name], values, err_msg=name)
