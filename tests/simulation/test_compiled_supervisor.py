"""The supervisor that acts, in the compiled loop (its plan,
:mod:`stewart_pin.simulation._supervisor_plan`) against the general composition one sample at a
time (``Simulator(block_ahead=False)``).

While the supervisor reduces, holds, parks or blends, what it does to the reference depends
on the plant only through its pressure, load, tracking and guard checks; the rest is planned
ahead on a copy of it and the compiled samples make those checks, giving a sample back to the
general composition whenever one of them would act. The same arithmetic in the same order:
every series, the events, the controller's state and signals and the supervisor's state
(``get_state``, every field) must be equal bit for bit, as in test_compiled_loop.py. With a
real sensor (an MRU and its Kalman estimator) the bit-for-bit reference is the general
composition on the same readings and estimator block (``block_ahead=True``, the controller
offering no compiled law: test_compiled_sensor_faults.py explains why one sample at a time is
within rounding only). ``Simulator.compiled_steps`` counts the steps the compiled loop took.
"""

from __future__ import annotations

import numpy as np
import pytest
from stewart_helpers import (
    assert_same_controller,
    assert_same_series,
    assert_same_supervisor,
    same_value,
    stopped_and_resumed,
)

from stewart_pin.runner import build_controller, build_simulator
from stewart_pin.simulation import Simulator, paper_run_spec
from stewart_pin.simulation.supervisor import REDUCED, Supervisor

_BEYOND = {"type": "sine", "dof": "roll", "amplitude": 0.3, "frequency": 0.25}
_MRU = {"preset": "mru-standard", "seed": 3}


def _spec(duration: float, controller: str = "adaptive-robust", **changes):
    spec = paper_run_spec("roll-sine", controller, duration)
    return spec.replace(transient=min(1.5, duration / 2), output_rate=250.0, **changes)


def _assert_same(fast_sim, fast, full_sim, full) -> None:
    assert_same_series(fast, full)
    assert full_sim.compiled_steps == 0
    assert_same_controller(fast_sim, full_sim)
    assert_same_supervisor(fast_sim, full_sim)


def _runs(spec, same_readings: bool = False):
    """The compiled loop's run and the reference's: one sample at a time, or (``same_readings``,
    a real sensor) the general composition on the same readings and estimator block."""
    fast_sim = Simulator(spec, build_controller(spec))
    fast = fast_sim.run()
    controller = build_controller(spec)
    if same_readings:
        controller.compiled_law = lambda dt: None  # (the documented protocol's None)
    full_sim = Simulator(spec, controller, block_ahead=same_readings)
    full = full_sim.run()
    _assert_same(fast_sim, fast, full_sim, full)
    return fast_sim, fast


def _kinds(result) -> list[str]:
    return [event["kind"] for event in result.events]


def _modes(result) -> set[int]:
    return {int(mode) for mode in result.series["mode"]}


def test_a_sea_beyond_the_workspace_is_reduced_and_released_in_the_compiled_loop():
    """Roll 0.3 rad at 0.25 Hz: the reference leaves the stroke margin at 0.735 s and the
    supervisor scales the compensation (reduced, ``alpha`` < 1 while the sea is beyond); the
    sea calms from 1.5 s (a sea-state fault, 0.3 of it over 0.3 s), ``alpha`` rises back at
    2/s and after 0.5 s inside the margin the mode returns to normal. Only the first sample
    and the two the supervisor reports on go through the general composition."""
    spec = _spec(4.0, ship_motion=_BEYOND, supervisor={"reduced_time": 0.5, "alpha_rate": 2.0},
                 faults=({"type": "sea_state", "time": 1.5, "scale": 0.3, "ramp": 0.3},))
    fast_sim, fast = _runs(spec)
    details = [event["detail"] for event in fast.events if event["kind"] == "mode_change"]
    assert details == ["normal -> reduced: sea beyond the workspace",
                       "reduced -> normal: the reference is back inside the stroke"]
    assert _modes(fast) == {0, 1}
    steps = int(round(spec.duration / spec.step))
    assert fast_sim.compiled_steps >= steps - 5, fast_sim.compiled_steps
    assert fast_sim.supervisor.mode == 0


def test_a_long_reduced_run_takes_every_sample_but_its_report_in_the_compiled_loop():
    """Five seconds reduced without relief (the bench's ``reduced`` case, shortened): its
    plans grow to the block's end, and only the first sample and the report's go through the
    general composition (before the plan: 5.5 of the 10 s of the bench case went one sample
    at a time)."""
    spec = _spec(5.0, ship_motion=_BEYOND)
    fast_sim, fast = _runs(spec)
    assert _kinds(fast) == ["reference_beyond_stroke", "mode_change"]
    assert fast_sim.compiled_steps >= int(round(spec.duration / spec.step)) - 4


def test_the_hold_after_a_lost_reading_and_the_blend_back_run_in_the_compiled_loop():
    """A perfect sensor whose reading holds NaN for 20 ms at 0.6 s: the supervisor holds the
    platform where it is, healthy again for 1 s it blends back to the moving reference (at
    ``park_speed``) and returns to normal. The NaN samples themselves go through the general
    composition (a perfect sensor's faulty reading is the injector's, read at its sample);
    the hold, the blend and the rest in the compiled loop."""
    spec = _spec(3.0, faults=({"type": "sensor_nan", "time": 0.6, "duration": 0.02},))
    fast_sim, fast = _runs(spec)
    assert _kinds(fast) == ["fault_injected", "sensor_fault", "mode_change", "fault_cleared",
                            "sensor_recovered", "mode_change"]  # fmt: skip
    assert _modes(fast) == {0, 2}
    steps = int(round(spec.duration / spec.step))
    assert fast_sim.compiled_steps >= steps - 30, fast_sim.compiled_steps  # (20 NaN samples)


@pytest.mark.parametrize(
    "fault",
    [{"type": "sensor_dropout", "time": 0.3, "duration": 0.5},
     {"type": "sensor_freeze", "time": 0.45, "duration": 0.2}],
    ids=["dropout", "freeze"],
)  # fmt: skip
def test_an_mrus_lost_or_frozen_reading_is_held_and_recovered_in_the_compiled_loop(fault):
    """An industrial MRU with its Kalman estimator: a dropout of 0.5 s (stale after 50 ms)
    or a freeze of 0.2 s (frozen after 100 ms) puts the supervisor in hold until the sensor
    has been healthy for 1 s, then it blends back. The fault's readings are computed ahead
    (through the faults and the estimator's block), so the plan checks them too, before and
    during the hold: only the first sample and those the supervisor reports on go through
    the general composition (before the plan: every sample of the hold, 1.45 s of each 3 s)."""
    spec = _spec(3.0, sensor=_MRU, faults=(fault,))
    fast_sim, fast = _runs(spec, same_readings=True)
    kinds = _kinds(fast)
    assert "sensor_fault" in kinds and "sensor_recovered" in kinds, kinds
    assert _modes(fast) == {0, 2}
    steps = int(round(spec.duration / spec.step))
    assert fast_sim.compiled_steps >= steps - 8, fast_sim.compiled_steps


def test_a_hold_that_times_out_parks_in_the_compiled_loop():
    """The MRU's reading NaN for 1 s at 0.5 s with ``hold_timeout`` 0.4 s: hold at once,
    park (neutral) at 0.9 s, latched after the sensor recovers; the park's blend and the
    parked platform in the compiled loop."""
    spec = _spec(2.5, sensor=_MRU, supervisor={"hold_timeout": 0.4},
                 faults=({"type": "sensor_nan", "time": 0.5, "duration": 1.0},))  # fmt: skip
    fast_sim, fast = _runs(spec, same_readings=True)
    details = [event["detail"] for event in fast.events if event["kind"] == "mode_change"]
    assert details == ["normal -> hold: motion sensor: reading holds NaN",
                       "hold -> park: motion sensor unhealthy for 0.4 s"]  # fmt: skip
    assert fast_sim.supervisor.mode == 3
    steps = int(round(spec.duration / spec.step))
    assert fast_sim.compiled_steps >= steps - 5, fast_sim.compiled_steps


def test_a_supply_lost_while_reducing_parks_low_in_the_compiled_loop():
    """The sea beyond the workspace (reduced from 0.735 s) and a pump trip at 1 s (0.9 s
    decay), which takes the measured supply below 0.8 of nominal at 1.202 s: the plan's supply
    check (the supply is exogenous, computed per step ahead; a sample measures its step's
    before) parks the platform low, reported on that sample. The park then touches the
    chambers' bounds (their timer, run by the compiled samples, reported at 1.705 s) and the
    guard cuts legs (reported through the general composition; a guarded leg's later cuts
    and its release are the compiled samples')."""
    spec = _spec(2.5, ship_motion=_BEYOND,
                 faults=({"type": "pump_trip", "time": 1.0, "time_constant": 0.9},))
    fast_sim, fast = _runs(spec)
    lost = [event for event in fast.events if event["kind"] == "supply_pressure_low"]
    assert [event["time"] for event in lost] == [1.202]
    details = [event["detail"] for event in fast.events if event["kind"] == "mode_change"]
    assert details == ["normal -> reduced: sea beyond the workspace",
                       "reduced -> park: supply pressure lost"]  # fmt: skip
    assert "chamber_pressure_limit" in _kinds(fast)
    assert fast_sim.supervisor.mode == 3
    assert fast_sim.compiled_steps >= int(round(spec.duration / spec.step)) - 15


def test_a_plan_cut_short_by_the_plant_gives_its_sample_back_and_plans_again():
    """Reduced from 0.735 s, then a spool stuck at zero on leg 2 (1.2 s): the leg falls
    behind, and at 2.089 s the compiled samples' tracking check finds it beyond the limit
    for 0.2 s, in the middle of a plan (the compiled samples ran its timer). That sample goes
    back to the general composition, which reports it and holds at the measured pose; the
    hold is planned again and cut by the next tracking error (park), the park by the
    chambers' bound reported and the guard's cuts (the guarded leg's later cuts and its
    release are the compiled samples'). Bit for bit through all of it; the samples reported
    on, and no other, go through the general composition."""
    spec = _spec(3.0, ship_motion=_BEYOND,
                 faults=({"type": "valve_stuck", "time": 1.2, "leg": 2, "current": 0.0},))
    fast_sim, fast = _runs(spec)
    details = [event["detail"] for event in fast.events if event["kind"] == "mode_change"]
    assert details == ["normal -> reduced: sea beyond the workspace",
                       "reduced -> hold: tracking error on leg 2",
                       "hold -> park: tracking error on leg 4 while holding"]  # fmt: skip
    kinds = _kinds(fast)
    assert "end_stop_guard" in kinds and "chamber_pressure_limit" in kinds, kinds
    assert fast_sim.compiled_steps >= int(round(spec.duration / spec.step)) - 10


def test_a_run_resumed_inside_a_planned_block_equals_the_whole_run(tmp_path):
    """A checkpoint at 2 s while the supervisor reduces (the plan's state taken back at the
    block's end: alpha, the stroke timer, the last reference): the run stopped at 2.5 s and
    resumed from it gives the whole run's series and events bit for bit, the resumed second
    in the compiled loop."""
    spec = _spec(3.0, ship_motion=_BEYOND, checkpoint_interval=2.0)
    whole_sim = build_simulator(spec)
    whole = whole_sim.run(tmp_path / "whole")
    assert whole_sim.compiled_steps >= 2996
    simulator, resumed = stopped_and_resumed(spec, tmp_path / "cut", 2.5)
    assert resumed.status == "complete"
    assert simulator.compiled_steps >= 999  # (the resumed second, reduced throughout)
    assert simulator.supervisor.mode == 1
    assert_same_series(resumed, whole)
    for name, value in whole_sim.supervisor.get_state().items():
        assert same_value(simulator.supervisor.get_state()[name], value), name


def test_the_pid_controller_is_reduced_in_the_compiled_loop_bit_for_bit():
    """The paper's PID on the sea beyond the workspace: its compiled law reads the plan's
    references as the adaptive robust one does."""
    spec = _spec(2.5, "pid", ship_motion=_BEYOND)
    fast_sim, fast = _runs(spec)
    assert "reference_beyond_stroke" in _kinds(fast)
    assert 1 in _modes(fast)
    # (all but the first sample, the report's and those of the PID's pressure timer reports)
    assert fast_sim.compiled_steps >= int(round(spec.duration / spec.step)) - 20


class _Gentle(Supervisor):
    """A plugin's supervisor: a reduced mode that never scales by more than 0.8."""

    def _compose(self, t, reference, dt):
        if self.mode == REDUCED:
            self._alpha = min(self._alpha, 0.8)
        return super()._compose(t, reference, dt)


def _gentle(spec) -> _Gentle:
    plain = Simulator(spec, build_controller(spec)).supervisor
    return _Gentle(plain.params, spec.platform, spec.hydraulics, 0.0)


def test_a_subclass_of_the_supervisor_acts_with_its_own_code_not_the_compiled_copy():
    """The compiled loop's quiet samples and plans copy :class:`Supervisor`'s own arithmetic;
    a subclass that changes a method of it (here the reduced mode's composition) is run
    through the general composition, its own code acting: the same run as one sample at a
    time, bit for bit, and not the plain supervisor's (its reduced gain stays at most 0.8)."""
    spec = _spec(1.5, ship_motion=_BEYOND)
    fast_sim = Simulator(spec, build_controller(spec), supervisor=_gentle(spec))
    fast = fast_sim.run()
    full_sim = Simulator(spec, build_controller(spec), supervisor=_gentle(spec),
                         block_ahead=False)  # fmt: skip
    full = full_sim.run()
    _assert_same(fast_sim, fast, full_sim, full)
    assert not fast_sim.supervisor.runs_as_supervisor()
    plain = Simulator(spec, build_controller(spec)).run()
    assert REDUCED in _modes(full)
    assert not np.array_equal(full.series["leg_lengths"], plain.series["leg_lengths"])
    assert Simulator(spec, build_controller(spec)).supervisor.runs_as_supervisor()
