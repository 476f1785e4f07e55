"""Sensor faults with a real sensor (an MRU and its Kalman estimator) in the compiled loop: the
block's readings go through the faults a block ahead (a dropout's held reading, a freeze's, NaN,
an older sample), the estimator's block sees them with their stamps and flags, and the samples
a fault acts on go to the general composition with their estimate computed ahead.

Two references (as ``test_compiled_loop.py``): the general composition one step at a time on
the same readings and estimator block (``block_ahead=True``, the controller offering no compiled
law): the same arithmetic, so bit for bit; and one sample at a time through the general
composition (``block_ahead=False``: the faults, the sensor and the NumPy estimator per sample),
where the compiled estimator block sums in another order (estimates within about 1e-15
relative, tests/estimation/test_kalman_block.py): the series within 1e-7 of each one's
largest value (the bound the sensor tests state; observed here up to 2e-11), the events, the
faults' memory and the estimator's rejected-sample count exactly, its state within 1e-12
relative (observed up to 9e-14: the rounding of a second of filtering, no more)."""

from __future__ import annotations

import numpy as np
import pytest
from stewart_helpers import assert_same_supervisor, stopped_and_resumed

from stewart_pin.estimation import (
    ESTIMATORS,
    ShipMotionEstimator,
    WaveKalmanEstimator,
    WaveKalmanParams,
    register_estimator,
)
from stewart_pin.runner import build_controller, build_simulator
from stewart_pin.simulation import Simulator, load_results, paper_run_spec
from stewart_pin.simulation.faults import FAULTS, register_fault
from stewart_pin.simulation.faults.base import SensorFault
from stewart_pin.simulation.faults.sensor import SensorReading

_MRU = {"preset": "mru-standard", "seed": 3}


def _spec(duration: float, faults, **changes):
    spec = paper_run_spec("roll-sine", "adaptive-robust", duration)
    return spec.replace(**{"transient": min(1.5, duration / 2), "output_rate": 250.0,
                           "sensor": _MRU, "faults": tuple(faults), **changes})  # fmt: skip


def _run(spec, ahead: bool = True, compiled: bool = True):
    controller = build_controller(spec)
    if not compiled:  # (the documented protocol's None: no compiled law)
        controller.compiled_law = lambda dt: None
    simulator = Simulator(spec, controller, block_ahead=ahead)
    return simulator, simulator.run()


def _assert_same_memory(fast_faults, full_faults) -> None:
    """The faults' memory of readings (the last delivered, the held one) bit for bit, and the
    events reported."""
    for name in ("last_reading", "held_reading"):
        fast, full = fast_faults[name], full_faults[name]
        assert (fast is None) == (full is None), name
        if full is not None:
            (fast_arrays, fast_stamp), (full_arrays, full_stamp) = fast, full
            assert fast_stamp == full_stamp, name
            for a, b in zip(fast_arrays, full_arrays, strict=True):
                np.testing.assert_array_equal(a, b, err_msg=name)
    assert (fast_faults["announced"], fast_faults["cleared"]) == (
        full_faults["announced"], full_faults["cleared"])  # fmt: skip


def _assert_within_rounding(fast, full) -> None:
    for name, values in full.series.items():
        # (the loop-closure residual is itself rounding, ~1e-15 m: bounded absolutely, 1 pm)
        bound = 1e-12 if name == "loop_residual" else 1e-7 * float(np.abs(values).max())
        assert np.all(np.abs(fast.series[name] - values) <= bound), name
    assert fast.events == full.events


# one run per kind, 1 s of roll (1000 steps at the 1 kHz controller): ``least``, the steps the
# compiled loop must take at least (a fault's samples, the first one and those the supervisor
# acts on go through the general composition; before this path: none at all)
_CASES = {
    # 30 ms without a message: the estimate runs on from the last one, the stamp goes stale
    # (not yet beyond the supervisor's 50 ms)
    "a dropout": ({"type": "sensor_dropout", "time": 0.3, "duration": 0.03}, 950, ()),
    # the same reading freshly stamped: the estimator holds its output (not yet frozen for
    # the supervisor's 100 ms)
    "a freeze": ({"type": "sensor_freeze", "time": 0.45, "duration": 0.03}, 950, ()),
    # NaN: the estimator rejects each sample, the supervisor holds until healthy for 1 s
    "NaN readings": ({"type": "sensor_nan", "time": 0.6, "duration": 0.02}, 550,
                     ("sensor_fault", "mode_change")),
    # the ship 10 ms ago, stamped so: older than the estimator's last sample, not used
    "a latency spike": ({"type": "latency_spike", "time": 0.7, "duration": 0.03,
                         "latency": 0.01}, 950, ()),
}  # fmt: skip


@pytest.mark.parametrize("case", list(_CASES))
def test_each_sensor_fault_with_an_mru_runs_in_the_compiled_loop_as_in_the_general_composition(
    case,
):
    fault, least, supervisor_events = _CASES[case]
    spec = _spec(1.0, (fault,))
    fast_sim, fast = _run(spec)
    full_sim, full = _run(spec, compiled=False)
    one_sim, one = _run(spec, ahead=False)
    assert fast_sim.compiled_steps >= least, fast_sim.compiled_steps
    assert full_sim.compiled_steps == one_sim.compiled_steps == 0
    # on the same readings and estimator block: bit for bit
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    kinds = [event["kind"] for event in one.events]
    assert kinds[0] == "fault_injected" and "fault_cleared" in kinds
    assert set(kinds) - {"fault_injected", "fault_cleared"} == set(supervisor_events), kinds
    # one sample at a time: within the estimator block's rounding
    _assert_within_rounding(fast, one)
    for name, value in full_sim.controller.get_state().items():
        np.testing.assert_array_equal(fast_sim.controller.get_state()[name], value,
                                      err_msg=name)  # fmt: skip
    _assert_same_memory(fast_sim.faults.get_state(), full_sim.faults.get_state())
    _assert_same_memory(fast_sim.faults.get_state(), one_sim.faults.get_state())
    assert fast_sim.estimator.rejected_samples == one_sim.estimator.rejected_samples
    if case == "NaN readings":
        assert fast_sim.estimator.rejected_samples == 20  # (20 ms at 1 kHz)
    fast_state, one_state = fast_sim.estimator.get_state(), one_sim.estimator.get_state()
    assert fast_state.keys() == one_state.keys()
    for name, value in one_state.items():
        value = np.asarray(value, dtype=float)
        scale = float(np.nanmax(np.abs(value))) if np.isfinite(value).any() else 0.0
        np.testing.assert_allclose(np.asarray(fast_state[name], dtype=float), value,
                                   rtol=0, atol=1e-12 * scale, err_msg=name)  # fmt: skip


def test_several_sensor_faults_with_an_mru_and_an_acting_supervisor_run_in_the_compiled_loop():
    """A drifting valve, a freeze, a pump trip and a latency spike (the supervisor stays
    quiet: those samples go to the general composition, the others run compiled), then a
    dropout long enough to go stale (the supervisor holds the platform, and every step from
    there goes through the general composition): the supervisor's events and the faults' in
    the general composition's order, the series bit for bit on the same estimator block and
    within rounding of one sample at a time."""
    faults = (
        {"type": "valve_drift", "time": 0.1, "leg": 4, "rate": -1.5, "limit": 0.2},
        {"type": "sensor_freeze", "time": 0.3, "duration": 0.05},
        {"type": "pump_trip", "time": 0.4, "time_constant": 30.0},
        {"type": "latency_spike", "time": 0.5, "duration": 0.04, "latency": 0.02},
        {"type": "sensor_dropout", "time": 0.8, "duration": 0.1},
    )  # fmt: skip
    spec = _spec(1.2, faults)
    fast_sim, fast = _run(spec)
    _, full = _run(spec, compiled=False)
    one_sim, one = _run(spec, ahead=False)
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    _assert_within_rounding(fast, one)
    kinds = [event["kind"] for event in one.events]
    # (the valve drift and the pump trip last to the run's end)
    assert kinds.count("fault_injected") == 5 and kinds.count("fault_cleared") == 3, kinds
    assert kinds[kinds.index("sensor_fault") - 1] == "fault_injected"  # (the dropout's)
    assert one.events[kinds.index("sensor_fault")]["time"] > 0.84  # (stale after 50 ms)
    assert "mode_change" in kinds, kinds
    # of the 841 steps before the dropout goes stale, all but the faults' 131 samples and a
    # few the supervisor takes (observed: 687 compiled; none before this path)
    assert fast_sim.compiled_steps >= 650, fast_sim.compiled_steps
    _assert_same_memory(fast_sim.faults.get_state(), one_sim.faults.get_state())
    assert fast_sim.estimator.rejected_samples == one_sim.estimator.rejected_samples


def test_a_run_resumed_from_a_checkpoint_inside_a_sensor_fault_equals_the_whole_run(tmp_path):
    """The checkpoint at 2 s falls inside a 40 ms dropout (the reading held since 1.98 s, in
    the faults' memory), and a latency spike after it reads the sensor 30 ms back, before
    the checkpoint (the unit's last sample, which the checkpoint keeps; further back the
    resumed unit would recompute from its power-up, but the supervisor then holds): the
    run stopped at 2.5 s and resumed from it gives the whole run's series and events bit for
    bit, the resumed second in the compiled loop; a freeze later holds the reading the
    resumed run remembered."""
    faults = (
        {"type": "sensor_dropout", "time": 1.98, "duration": 0.04},
        {"type": "latency_spike", "time": 2.02, "duration": 0.03, "latency": 0.03},
        {"type": "sensor_freeze", "time": 2.6, "duration": 0.03},
    )
    spec = _spec(3.0, faults, checkpoint_interval=2.0)
    whole_sim = build_simulator(spec)
    whole = whole_sim.run(tmp_path / "whole")
    assert whole_sim.compiled_steps > 2850

    simulator, resumed = stopped_and_resumed(spec, tmp_path / "cut", 2.5)
    assert resumed.status == "complete"
    # (the resumed second in the compiled loop but the faults' 80 samples: the dropout's last
    # 20 ms, the latency spike, the freeze)
    assert simulator.compiled_steps >= 910, simulator.compiled_steps
    assert [event["kind"] for event in whole.events].count("fault_cleared") == 3
    on_disk = load_results(tmp_path / "cut")
    for name, values in whole.series.items():
        np.testing.assert_array_equal(resumed.series[name], values, err_msg=name)
        np.testing.assert_array_equal(on_disk.series[name], values, err_msg=name)
    assert resumed.events == whole.events
    _assert_same_memory(simulator.faults.get_state(), whole_sim.faults.get_state())


@pytest.mark.parametrize("fault", [
    {"type": "sensor_dropout", "time": 0.3, "duration": 0.03},
    {"type": "sensor_nan", "time": 0.3, "duration": 0.02},
    {"type": "latency_spike", "time": 0.3, "duration": 0.03, "latency": 0.01},
], ids=["dropout", "NaN", "latency spike"])  # fmt: skip
def test_without_an_estimator_the_faulty_readings_ahead_equal_one_sample_at_a_time(fault):
    """``[estimator] name = "none"``: the raw readings, through the faults ahead, go to the
    supervisor and the controller as one sample at a time gives them (no estimator block to
    sum in another order): every series and event bit for bit."""
    spec = _spec(0.6, (fault,), estimator={"name": "none"})
    fast_sim, fast = _run(spec)
    one_sim, one = _run(spec, ahead=False)
    assert fast_sim.estimator is None
    for name, values in one.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == one.events
    assert one.events[0]["kind"] == "fault_injected"
    _assert_same_memory(fast_sim.faults.get_state(), one_sim.faults.get_state())


class _RecordingKalman(WaveKalmanEstimator):
    """The library's filter, one sample at a time also in a block (the base class's
    ``readings_block``: a plugin estimator without a compiled block), recording every reading
    it is given: its time, stamp, flags and ship state."""

    readings_block = ShipMotionEstimator.readings_block

    def __init__(self, params, sensor) -> None:
        super().__init__(params, sensor)
        self.seen: list = []

    def reading(self, t, reading):
        ship = None if reading.ship is None else np.concatenate(
            [np.ravel(array) for array in reading.ship.arrays()])  # fmt: skip
        self.seen.append((t, reading.stamp, reading.fresh, reading.nan, ship))
        return super().reading(t, reading)


def _assert_same_seen(fast_sim, full_sim, count: int) -> list:
    """The two runs' :class:`_RecordingKalman` were given the same ``count`` readings (time,
    stamp, flags and ship state, exactly); returns the reference run's."""
    seen, expected = fast_sim.estimator.seen, full_sim.estimator.seen
    assert len(seen) == len(expected) == count
    for got, wanted in zip(seen, expected, strict=True):
        assert got[:4] == wanted[:4], (got[:4], wanted[:4])
        np.testing.assert_array_equal(got[4], wanted[4])
    return expected


@pytest.fixture
def recording_kalman():
    register_estimator("recording-kalman", WaveKalmanParams, _RecordingKalman)
    yield
    ESTIMATORS.unregister("recording-kalman")


def test_an_estimator_is_given_the_faulty_readings_flags_and_stamps_of_one_sample_at_a_time(
    recording_kalman,
):
    """A plugin estimator without a compiled block (the base class's, which calls its
    ``reading`` per sample): through the block ahead it is given, at the same times and in
    the same order, the readings one sample at a time gives it (a dropout's held reading with
    its old stamp and ``fresh`` False, a freeze's with new stamps, NaN flagged, the older
    samples of a latency spike), so the whole run is the same bit for bit, and the compiled
    loop took it."""
    faults = (
        {"type": "sensor_dropout", "time": 0.2, "duration": 0.03},
        {"type": "sensor_freeze", "time": 0.35, "duration": 0.03},
        {"type": "latency_spike", "time": 0.5, "duration": 0.03, "latency": 0.01},
        {"type": "sensor_nan", "time": 0.7, "duration": 0.01},
    )
    spec = _spec(1.0, faults, estimator={"name": "recording-kalman"})
    fast_sim, fast = _run(spec)
    one_sim, one = _run(spec, ahead=False)
    # (of the 700 steps before the NaN, after which the supervisor holds, all but the
    # faults' 90 samples and a few the supervisor takes: observed 597)
    assert fast_sim.compiled_steps >= 570, fast_sim.compiled_steps
    for name, values in one.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == one.events
    expected = _assert_same_seen(fast_sim, one_sim, 1000)
    flags = {(fresh, nan) for _, _, fresh, nan, _ in expected}
    assert flags == {(True, False), (False, False), (True, True)}  # (dropout: not fresh)


class _TwoArgumentEstimator(WaveKalmanEstimator):
    """A plugin estimator whose block is the two-argument form of before (no ``fresh``)."""

    def readings_block(self, times, readings):
        return ShipMotionEstimator.readings_block(self, times, readings)


def test_a_plugin_estimator_without_the_fresh_flags_reads_a_dropout_one_sample_at_a_time():
    """A plugin overriding ``readings_block(times, readings)`` cannot be given a dropout's
    flags: the run's readings go one sample at a time (its ``reading``), no TypeError, and the
    result is the general composition's."""
    register_estimator("two-argument", WaveKalmanParams, _TwoArgumentEstimator)
    try:
        spec = _spec(0.6, [{"type": "sensor_dropout", "time": 0.3, "duration": 0.03}],
                     estimator={"name": "two-argument"})  # fmt: skip
        fast_sim, fast = _run(spec)
        full_sim, full = _run(spec, ahead=False)
    finally:
        ESTIMATORS.unregister("two-argument")
    assert fast.status == full.status == "complete"
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    assert fast_sim.compiled_steps == 0


class _CountedSilence(SensorFault):
    """A plugin's sensor fault with state of its own (it counts its readings) and no message
    at all (no ship state: the supervisor's "no reading"): it must be asked once per faulty
    sample, as one sample at a time asks it."""

    type_name = "counted_silence"
    calls = 0

    def reading(self, t, measure, memory):
        type(self).calls += 1
        _, stamp = measure(t)
        return SensorReading(None, stamp, fresh=False)


def test_a_plugin_sensor_fault_is_asked_once_per_faulty_sample():
    """A sensor fault that is not the library's own does not say it ``reads_ahead``: the
    run's readings go one sample at a time, so a stateful plugin sees each faulty sample
    once (30 samples of a 30 ms fault at 1 kHz), as without the block."""
    register_fault(_CountedSilence)
    try:
        spec = _spec(0.6, [{"type": "counted_silence", "time": 0.3, "duration": 0.03}])
        _CountedSilence.calls = 0
        _, fast = _run(spec)
        fast_calls = _CountedSilence.calls
        _CountedSilence.calls = 0
        _, full = _run(spec, ahead=False)
        full_calls = _CountedSilence.calls
    finally:
        FAULTS.unregister("counted_silence")
    assert fast_calls == full_calls == 30
    for name, values in full.series.items():
        bound = 1e-12 if name == "loop_residual" else 1e-7 * float(np.abs(values).max())
        assert np.all(np.abs(fast.series[name] - values) <= bound), name
    assert fast.events == full.events


class _RecordingKalman(WaveKalmanEstimator):
    """The Kalman filter on the base class's block (its per-sample ``reading`` in order, so a
    run ahead and one sample at a time do the same arithmetic), recording what it is given."""

    readings_block = ShipMotionEstimator.readings_block

    def __init__(self, params, sensor):
        super().__init__(params, sensor)
        self.seen = []

    def reading(self, t, reading):
        ship = None if reading.ship is None else np.concatenate(
            [np.ravel(a) for a in reading.ship.arrays()])  # fmt: skip
        self.seen.append((t, reading.stamp, reading.fresh, reading.nan, ship))
        return super().reading(t, reading)


def test_sensor_faults_across_a_block_boundary_ahead_equal_one_sample_at_a_time():
    """Faults across the 1 s block boundary of a 0.5 ms step (a controller sample every
    other step): a dropout ending after it, a freeze right after that (holding the dropout's
    reading), a latency spike reading the block before, NaN, a dropout overlapping a freeze,
    and a load shift and a valve drift in the same blocks. On the base class's estimator block
    the same arithmetic runs either way: the series, the events, every estimator input (time,
    stamp, flags, values) and the faults' memory bit for bit."""
    boundary = 1.0
    faults = (
        {"type": "sensor_dropout", "time": 0.5, "duration": 0.02},
        {"type": "sensor_freeze", "time": 0.51, "duration": 0.02},
        {"type": "valve_drift", "time": 0.3, "leg": 2, "rate": 0.05, "limit": 0.2},
        {"type": "sensor_dropout", "time": boundary - 0.015, "duration": 0.02},
        {"type": "sensor_freeze", "time": boundary + 0.005, "duration": 0.015},
        {"type": "latency_spike", "time": boundary + 0.02, "duration": 0.03, "latency": 0.04},
        {"type": "sensor_nan", "time": boundary + 0.06, "duration": 0.004},
        {"type": "load_shift", "time": boundary + 0.01, "mass": 900.0},
    )
    register_estimator("recording", WaveKalmanParams, _RecordingKalman)
    try:
        spec = _spec(boundary + 0.3, faults, step=0.0005, estimator={"name": "recording"})
        spec = spec.replace(transient=0.2)
        fast_sim, fast = _run(spec)
        full_sim, full = _run(spec, ahead=False)
    finally:
        ESTIMATORS.unregister("recording")
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    _assert_same_seen(fast_sim, full_sim, 1300)
    _assert_same_memory(fast_sim.faults.get_state(), full_sim.faults.get_state())
    assert fast_sim.compiled_steps >= 1900, fast_sim.compiled_steps


def test_after_the_heave_bank_has_weighed_sensor_faults_run_compiled_as_in_the_general_loop():
    """The heave bank weighs the sea once a middle-centre period of samples is in (5.9 s of
    weight with the default 8 models, 7.1 s with 15): at 10 s its weights have left the middle
    centre (asserted: at least 0.2 of the weight moved, the total variation from a fresh
    estimator's; roll-sine has no heave at the ship frame, so the unit's heave is its own slow
    error and the weights go to the low models). Then a dropout, a freeze and NaN readings:
    the compiled loop on the same readings and estimator block as the general composition,
    every series (the estimator's confidence gains too) and event bit for bit, the
    estimator's state (the bank's weights among it) equal."""
    from stewart_pin.estimation import estimator_from_spec

    faults = (
        {"type": "sensor_dropout", "time": 10.1, "duration": 0.03},
        {"type": "sensor_freeze", "time": 10.25, "duration": 0.03},
        {"type": "sensor_nan", "time": 10.4, "duration": 0.02},
    )
    spec = _spec(10.6, faults)
    runs, weights = [], []
    for compiled in (True, False):
        controller = build_controller(spec)
        if not compiled:
            controller.compiled_law = lambda dt: None
        simulator = Simulator(spec, controller)
        seen = []

        def progress(time, simulator=simulator, seen=seen):
            if time >= 10.0 and not seen:  # (the estimator's state is a block ahead: 10 s)
                seen.append(simulator.estimator.heave_models.weights.copy())

        runs.append((simulator, simulator.run(progress=progress)))
        weights.append(seen[0])
    (fast_sim, fast), (full_sim, full) = runs
    middle = estimator_from_spec({}, fast_sim.sensor.params).heave_models.weights
    assert 0.5 * np.abs(weights[0] - middle).sum() > 0.2, (weights[0], middle)
    np.testing.assert_array_equal(weights[0], weights[1])
    assert fast_sim.compiled_steps > 9000 and full_sim.compiled_steps == 0
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    kinds = [event["kind"] for event in full.events]
    assert kinds.count("fault_injected") == 3 and kinds.count("fault_cleared") == 3, kinds
    assert fast_sim.estimator.rejected_samples == 20  # (the NaN's 20 ms at 1 kHz)
    for name, value in full_sim.estimator.get_state().items():
        np.testing.assert_array_equal(fast_sim.estimator.get_state()[name], value, err_msg=name)


@pytest.mark.parametrize("preset, repeats", [("mru-high-grade", 5), ("mru-standard", 10)])
def test_raw_readings_of_a_sensor_slower_than_the_loop_take_the_compiled_loop(preset, repeats):
    """``[estimator] name = "none"``: a 200 Hz (100 Hz) reading repeats, bit-identical, over
    five (ten) 1 kHz controller samples. Such a repeat is not *frozen* (the supervisor
    allows ``frozen_time``, at least 2.5 sensor periods), so the compiled loop takes it: all
    but the first samples compiled (before: only the one sample in ``repeats`` that brought a
    new reading), and every series, event and the supervisor's state (its unchanged timer
    too) bit for bit as one sample at a time."""
    spec = _spec(0.6, (), estimator={"name": "none"}, sensor={"preset": preset, "seed": 3})
    fast_sim, fast = _run(spec)
    one_sim, one = _run(spec, ahead=False)
    for name, values in one.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == one.events == []
    steps = 600
    assert fast_sim.compiled_steps >= steps - 2 * repeats, fast_sim.compiled_steps
    assert_same_supervisor(fast_sim, one_sim)


@pytest.mark.parametrize("duration, frozen", [(0.08, False), (0.16, True)])
def test_a_raw_reading_frozen_is_reported_when_one_sample_at_a_time_reports_it(duration, frozen):
    """A freeze of the raw readings (no estimator) shorter than the supervisor's 100 ms
    ``frozen_time`` is not reported; a longer one is, at the same sample and with the same
    text as one sample at a time: the unchanged timer runs through the compiled samples'
    repeats and is taken back into the supervisor between them (series and supervisor state
    bit for bit)."""
    fault = {"type": "sensor_freeze", "time": 0.3, "duration": duration}
    spec = _spec(0.6, (fault,), estimator={"name": "none"}, sensor={"preset": "mru-high-grade",
                 "seed": 3})  # fmt: skip
    fast_sim, fast = _run(spec)
    one_sim, one = _run(spec, ahead=False)
    for name, values in one.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == one.events
    reported = [e for e in one.events if e["kind"] == "sensor_fault"]
    assert bool(reported) == frozen, one.events
    if frozen:
        assert "frozen" in reported[0]["detail"]
        # (unchanged since the last fresh reading, at most one 5 ms period before the freeze)
        assert 0.3 - 0.005 + 0.1 <= reported[0]["time"] < 0.3 + duration
    # (the fault's own samples go through the general composition; a frozen reading puts the
    # supervisor in hold for its 1 s recover_time: one sample at a time from there)
    assert fast_sim.compiled_steps > (250 if frozen else 450), fast_sim.compiled_steps
    assert_same_supervisor(fast_sim, one_sim)
