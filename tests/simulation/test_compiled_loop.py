"""The compiled loop (one kernel per mechanism interval, :meth:`Simulator._block_compiled`)
against the general composition one sample at a time (``Simulator(block_ahead=False)``, the
reference): the same arithmetic in the same order, so every series, the events, the
controller's state and signals and the end state must be equal bit for bit (no tolerance:
any difference is a defect of the compiled copy of a state update)."""

from __future__ import annotations

import numpy as np
import pytest
from stewart_helpers import assert_same_controller, stopped_and_resumed

from controllers.adaptive_robust import AdaptiveRobustController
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
from stewart_pin.simulation.faults import (
    FAULTS,
    CommandFault,
    LegFaultParams,
    ValveDrift,
    register_fault,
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
        # the supervisor reduces and changes the reference: its plan in the compiled loop
        # (tests/simulation/test_compiled_supervisor.py), the sample it reports on given back
        ("supervisor reduced", {"ship_motion": _BEYOND}, "reference_beyond_stroke"),
        # a fault: its compiled twin in the compiled loop (more kinds in the test below)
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
    # all but the first sample(s) (and the reduced case's report of the sea beyond the stroke)
    assert fast_sim.compiled_steps >= steps - (4 if case == "supervisor reduced" else 2)
    # the controller's state and its last sample's signals: the arrays the kernel updated
    assert_same_controller(fast_sim, full_sim)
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

    simulator, resumed = stopped_and_resumed(spec, tmp_path / "cut", 2.5)
    assert resumed.status == "complete"
    assert simulator.compiled_steps > 900  # (the resumed second ran in the compiled loop)
    on_disk = load_results(tmp_path / "cut")
    for name, values in whole.series.items():
        np.testing.assert_array_equal(resumed.series[name], values, err_msg=name)
        np.testing.assert_array_equal(on_disk.series[name], values, err_msg=name)


# one run per fault kind, each 1 s of roll (1000 steps): the fault acts while the supervisor
# stays quiet (the samples it would act on are given back), so its compiled twin is what
# runs; ``least``: the steps the compiled loop must take at least (the rest: the first
# sample, the samples that log an event, those the supervisor acts on)
_FAULT_CASES = {
    "valve stuck at a current, then cleared": (
        {"type": "valve_stuck", "time": 0.3, "duration": 0.3, "leg": 2, "current": 0.5}, 990),
    "valve drift, clipped": ({"type": "valve_drift", "time": 0.2, "leg": 4, "rate": 2.0,
                              "limit": 0.3}, 990),
    "end stop": ({"type": "end_stop", "time": 0.5, "duration": 0.05, "leg": 1,
                  "current": 1.0}, 990),
    "pump trip": ({"type": "pump_trip", "time": 0.3, "time_constant": 20.0}, 990),
    # (the supply falls below the supervisor's low-supply limit at 0.502 s, the first sample
    # of a compiled call, which must measure the last step's supply, not its set's first)
    "pump trip, the supervisor acting": ({"type": "pump_trip", "time": 0.3,
                                          "time_constant": 0.9}, 300),
    "pump trip, gas accumulator": ({"type": "pump_trip", "time": 0.3, "model": "gas",
                                    "precharge_pressure": 9e6, "gas_volume": 0.05,
                                    "demand": 2e-3}, 990),
    # (a 2 % heavier payload, its centre 1 cm aside: the supervisor stays quiet)
    "load shift": ({"type": "load_shift", "time": 0.5, "mass": 21400.0,
                    "com_in_platform": [0.01, 0.0, -0.35]}, 990),
    "sea state": ({"type": "sea_state", "time": 0.2, "scale": 1.3, "ramp": 0.5}, 990),
    # (the sensor's faulty samples go to the general composition: the supervisor sees them)
    "sensor dropout": ({"type": "sensor_dropout", "time": 0.3, "duration": 0.03}, 950),
    "sensor freeze": ({"type": "sensor_freeze", "time": 0.45, "duration": 0.03}, 950),
    "latency spike": ({"type": "latency_spike", "time": 0.7, "duration": 0.03,
                       "latency": 0.01}, 950),
    # (the supervisor holds the platform: the loop resumes once it is back in normal mode)
    "sensor NaN": ({"type": "sensor_nan", "time": 0.6, "duration": 0.02}, 550),
}


@pytest.mark.parametrize("case", list(_FAULT_CASES))
def test_each_fault_kind_runs_in_the_compiled_loop_as_in_the_general_composition(case):
    """A run with a fault takes the compiled loop (the command and valve faults' compiled
    twins, the supply per step, the motion ahead; a load shift, a faulty reading and an
    event's sample through the general composition): every series, the events, the
    controller's state and the faults' memory equal the general composition one sample at a
    time bit for bit, and the compiled loop took most steps."""
    fault, least = _FAULT_CASES[case]
    spec = _spec(1.0, faults=(fault,))
    (fast_sim, fast), (full_sim, full) = _both(spec)
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    kinds = [event["kind"] for event in full.events]
    assert "fault_injected" in kinds
    assert fast_sim.compiled_steps >= least, fast_sim.compiled_steps
    assert full_sim.compiled_steps == 0
    for name, value in full_sim.controller.get_state().items():
        np.testing.assert_array_equal(fast_sim.controller.get_state()[name], value,
                                      err_msg=name)  # fmt: skip
    fast_faults, full_faults = fast_sim.faults.get_state(), full_sim.faults.get_state()
    assert fast_faults["stuck"] == full_faults["stuck"]
    assert (fast_faults["announced"], fast_faults["cleared"]) == (
        full_faults["announced"], full_faults["cleared"])  # fmt: skip


def test_a_load_shift_on_the_step_after_a_faults_sample_starts_from_the_compiled_state():
    """A spool sticks at 0.4 s (its sample logs the event and ends a compiled call) and the
    payload shifts half a step later (the next step, through the general composition, which
    rebuilds the dynamics): that step goes on from the state the compiled call left, and the
    loop then from the new dynamics. Bit for bit against the general composition, the stuck
    spool's memory too (it lasts to the run's end, so the memory is not empty)."""
    h = 1e-3
    faults = (
        {"type": "valve_stuck", "time": 400 * h, "leg": 2, "current": 0.5},
        {"type": "load_shift", "time": 400.5 * h, "mass": 21400.0,
         "com_in_platform": [0.01, 0.0, -0.35]},
    )  # fmt: skip
    spec = _spec(0.8, faults=faults)
    assert spec.step == h
    (fast_sim, fast), (full_sim, full) = _both(spec)
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    assert fast_sim.compiled_steps >= 790
    fast_faults, full_faults = fast_sim.faults.get_state(), full_sim.faults.get_state()
    assert full_faults["stuck"] and fast_faults["stuck"] == full_faults["stuck"]


def test_several_faults_with_a_sensor_and_its_estimator_run_in_the_compiled_loop():
    """A valve drift, a stuck spool, a pump trip and an end stop together, with the MRU and
    its Kalman estimator: against the general steps on the same estimator block (see the
    sensor case above), bit for bit."""
    faults = (
        {"type": "valve_drift", "time": 0.2, "leg": 4, "rate": -1.5, "limit": 0.2},
        {"type": "valve_stuck", "time": 0.4, "duration": 0.2, "leg": 6},
        {"type": "pump_trip", "time": 0.5, "time_constant": 30.0},
        {"type": "end_stop", "time": 0.7, "duration": 0.03, "leg": 3, "direction": "retract",
         "current": 0.5},
    )  # fmt: skip
    spec = _spec(1.0, sensor=_MRU, faults=faults)
    (fast_sim, fast), (_, full) = _both(spec, ahead=True)
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    assert sum(event["kind"] == "fault_injected" for event in fast.events) == 4
    assert fast_sim.compiled_steps >= 950


def test_a_run_resumed_inside_its_faults_equals_the_whole_run(tmp_path):
    """A checkpoint at 2 s inside a stuck spool (held where it was at 1.5 s), a drifting
    valve and a pump trip, written from what the compiled loop left (the injector's memory of
    the stuck spool, the supply pressure): the run stopped at 2.5 s and resumed from it gives
    the whole run's series and events bit for bit, again in the compiled loop."""
    faults = (
        {"type": "valve_stuck", "time": 1.5, "duration": 1.0, "leg": 5},
        {"type": "valve_drift", "time": 1.2, "leg": 1, "rate": 0.5, "limit": 0.4},
        {"type": "pump_trip", "time": 1.0, "time_constant": 40.0},
    )
    spec = _spec(3.0, checkpoint_interval=2.0, faults=faults)
    whole_sim = build_simulator(spec)
    whole = whole_sim.run(tmp_path / "whole")
    assert whole_sim.compiled_steps > 2900

    simulator, resumed = stopped_and_resumed(spec, tmp_path / "cut", 2.5)
    assert resumed.status == "complete"
    assert simulator.compiled_steps > 950
    for name, values in whole.series.items():
        np.testing.assert_array_equal(resumed.series[name], values, err_msg=name)
    assert resumed.events == whole.events


def test_a_run_without_a_supervisor_takes_the_compiled_loop_with_its_checks_skipped():
    """``[supervisor] enabled = false``: the compiled samples skip the supervisor's checks and
    its guard (the general composition has none to make); with a valve drift and a sensor
    dropout (whose stale readings the controller then gets, through the general
    composition), bit for bit against it."""
    faults = (
        {"type": "valve_drift", "time": 0.2, "leg": 3, "rate": 1.0, "limit": 0.2},
        {"type": "sensor_dropout", "time": 0.5, "duration": 0.02},
    )
    spec = _spec(1.0, supervisor={"enabled": False}, faults=faults)
    (fast_sim, fast), (full_sim, full) = _both(spec)
    assert fast_sim.supervisor is None and full_sim.supervisor is None
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    assert fast_sim.compiled_steps >= 960
    for name, value in full_sim.controller.get_state().items():
        np.testing.assert_array_equal(fast_sim.controller.get_state()[name], value,
                                      err_msg=name)  # fmt: skip


class _CommandBias(CommandFault):
    """A plugin's command fault with no compiled twin (no ``compiled_row``)."""

    type_name = "test_command_bias"
    Params = LegFaultParams

    def command(self, t, u):
        u[self.leg] += 0.1


def test_a_fault_without_a_compiled_twin_keeps_the_run_one_step_at_a_time():
    """A fault type that offers no compiled twin (a plugin's) makes the run decline the
    compiled loop: every step goes through the general composition, with the same results."""
    register_fault(_CommandBias)
    try:
        spec = _spec(0.6, faults=({"type": "test_command_bias", "time": 0.2, "leg": 1},))
        (fast_sim, fast), (_, full) = _both(spec)
    finally:
        FAULTS.unregister("test_command_bias")
    assert fast_sim.compiled_steps == 0
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events


class _SlowerDrift(ValveDrift):
    """A plugin's subclass of a fault with a compiled twin that acts otherwise (half the
    drift): the parent's twin does not mirror it."""

    type_name = "test_slower_drift"

    def valve(self, t, u, hyd, spool, spool_rate, held, key) -> None:
        u[self.leg] += 0.5 * max(-self.limit, min(self.limit, self.params.rate * (t - self.time)))


def test_a_subclass_that_acts_otherwise_does_not_inherit_its_parents_compiled_twin():
    """Its ``compiled_row`` is None (the run goes one step at a time), so the compiled loop
    never runs the parent's twin in its place: the same results as the general composition."""
    register_fault(_SlowerDrift)
    try:
        spec = _spec(0.6, faults=({"type": "test_slower_drift", "time": 0.2, "leg": 1,
                                   "rate": 2.0, "limit": 0.3},))  # fmt: skip
        (fast_sim, fast), (_, full) = _both(spec)
    finally:
        FAULTS.unregister("test_slower_drift")
    assert fast_sim.compiled_steps == 0
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)


class _DoubledCommand(AdaptiveRobustController):
    def _command(self, measurement, reference, dt, lengths, velocity, load_pressure):
        u, u_sat = super()._command(measurement, reference, dt, lengths, velocity, load_pressure)
        return 2.0 * u, np.clip(2.0 * u_sat, -self.rated_current, self.rated_current)


class _HalvedStep(AdaptiveRobustController):
    def step(self, measurement, reference, dt):
        return 0.5 * super().step(measurement, reference, dt)


def _as(cls):
    def make(controller):
        controller.__class__ = cls  # (the same controller, built by the spec, of a subclass)
        return controller

    return make


def _instance_velocity(controller):
    velocity = controller._velocity
    controller._velocity = lambda *args: 1.5 * velocity(*args)
    return controller


@pytest.mark.parametrize(
    "name, make",
    [
        ("a subclass's _command", _as(_DoubledCommand)),
        ("a subclass's step", _as(_HalvedStep)),
        ("an instance's velocity observer", _instance_velocity),
    ],
)  # fmt: skip
def test_an_adaptive_robust_controller_that_changes_its_law_is_stepped_from_python(name, make):
    """A subclass or an instance that changes a method of the adaptive robust law offers no
    compiled law, so :func:`arc_interval` never runs in its place: its own law is what acts
    (its currents differ from the plain controller's, and no step was compiled)."""
    spec = _spec(0.4)
    changed = make(build_controller(spec))
    simulator = Simulator(spec, changed)
    result = simulator.run()
    assert simulator.compiled_steps == 0, name
    plain = Simulator(spec, build_controller(spec))
    reference = plain.run()
    assert plain.compiled_steps > 0
    assert not np.array_equal(result.series["currents"], reference.series["currents"]), name
