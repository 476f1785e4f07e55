"""The compiled loop's edges against the general composition (``Simulator(block_ahead=False)``,
the reference), bit for bit like tests/simulation/test_compiled_loop.py: a sample whose
command the supervisor's end-stop guard cuts (the kernel has already run the law on it, so it
must give the sample back with the law's state as it was before, and the general path takes
it again), and a controller slower than the integration step (samples every other step, the
command held in between)."""

from __future__ import annotations

import numpy as np
import pytest
from stewart_helpers import assert_same_controller, assert_same_series

from stewart_pin.errors import SimulationDivergedError
from stewart_pin.runner import build_controller
from stewart_pin.simulation import Simulator, load_results, paper_run_spec

# a heave sea that brings the legs within the guard's reach: the reference stays 40 mm inside
# the stroke (stroke_margin), so the guard (15 mm by default) is widened to 60 mm to act first
_HEAVE = {"type": "sine", "dof": "heave", "amplitude": 0.33, "frequency": 0.4}
_WIDE_GUARD = {"guard_margin": 0.06}


def _spec(duration: float, **changes):
    spec = paper_run_spec("roll-sine", "adaptive-robust", duration)
    return spec.replace(transient=min(1.5, duration / 2), output_rate=250.0, **changes)


def _assert_same_runs(spec) -> tuple[Simulator, Simulator, list]:
    fast_sim = Simulator(spec, build_controller(spec))
    fast = fast_sim.run()
    full_sim = Simulator(spec, build_controller(spec), block_ahead=False)
    full = full_sim.run()
    assert_same_series(fast, full)
    assert_same_controller(fast_sim, full_sim, signals=False)
    assert full_sim.compiled_steps == 0
    return fast_sim, full_sim, full.events


def _stopped_runs(spec, directory, match: str) -> list:
    """``spec`` run into ``directory`` by the compiled loop and one sample at a time, each
    stopped by a :class:`SimulationDivergedError` matching ``match``: ``[(simulator, error,
    results on disk)]``, the compiled loop's first."""
    runs = []
    for ahead in (True, False):
        simulator = Simulator(spec, build_controller(spec), block_ahead=ahead)
        with pytest.raises(SimulationDivergedError, match=match) as stopped:
            simulator.run(directory / str(ahead))
        runs.append((simulator, stopped.value, load_results(directory / str(ahead))))
    return runs


def test_a_sample_the_end_stop_guard_cuts_is_given_back_and_retaken_bit_for_bit():
    """The guard acts at 0.463 s (leg 1 67.8 mm from its longest length at 0.26 m/s): the
    steps before it ran in the compiled loop, the cut sample was taken again by the general
    path from the law's state before it (a law state advanced twice would change every later
    command and so every series), and the events are the general path's."""
    spec = _spec(1.0, ship_motion=_HEAVE, supervisor=_WIDE_GUARD)
    fast_sim, _, events = _assert_same_runs(spec)
    guards = [event for event in events if event["kind"] == "end_stop_guard"]
    assert guards, [event["kind"] for event in events]
    first_cut = int(round(guards[0]["time"] / spec.step))
    # every step in the compiled loop but the run's first sample (the supervisor has no
    # history yet: the general path takes it) and the cut's own (reported by the general
    # composition); while a leg is guarded the compiled guard cuts its command silently and
    # releases it, and the hold at the measured pose runs from the supervisor's plan
    steps = int(round(spec.duration / spec.step))
    assert first_cut < steps // 2  # (the hold is most of the run)
    assert fast_sim.compiled_steps >= steps - 3, fast_sim.compiled_steps
    assert fast_sim.supervisor.mode == 2  # (hold)


def test_a_controller_slower_than_the_step_runs_in_the_compiled_loop_bit_for_bit():
    """A 0.5 ms integration step under the 1 kHz controller: two plant steps per sample, the
    command held over the second; the mechanism terms every 2 steps as by default."""
    spec = _spec(1.2, step=0.0005)
    fast_sim, _, events = _assert_same_runs(spec)
    assert not events
    steps = int(round(spec.duration / spec.step))
    assert fast_sim.compiled_steps >= steps - 4  # (all but the first sample's steps)


def test_a_faults_event_is_kept_when_the_step_right_after_its_sample_diverges(tmp_path):
    """A heave sea scaled up 15-fold over 1.5 s (``force = true``: beyond the plausibility
    limit; no supervisor to park the platform) makes the platform's twist run away: the step
    from 1.200 s leaves it above the 20 m/s bound. A valve drift (too slow to change anything:
    5e-13 mA at its first sample) is injected at 1.1995 s, so its first sample is that step's:
    the compiled call takes the sample, then the step fails its state check, and the fault's
    injection (logged after a compiled call) must still be in the log, as the general
    composition logs it before the step. Both runs stop at the same time with the same
    partial series and events on disk; the compiled loop took every step up to there."""
    faults = (
        {"type": "sea_state", "time": 0.3, "scale": 15.0, "ramp": 1.5},
        {"type": "valve_drift", "time": 1.1995, "leg": 1, "rate": 1e-9},
    )
    spec = _spec(2.0, ship_motion={"type": "sine", "dof": "heave", "amplitude": 0.3,
                                   "frequency": 0.4},
                 supervisor={"enabled": False}, faults=faults, force=True)  # fmt: skip
    (fast_sim, fast_error, fast), (_, full_error, full) = _stopped_runs(spec, tmp_path, "twist")
    assert fast_error.time == full_error.time == pytest.approx(1.201)
    assert fast_sim.compiled_steps >= 1195, fast_sim.compiled_steps
    assert fast.status["status"] == full.status["status"] == "partial"
    assert fast.events == full.events
    injected = [event for event in full.events if event["kind"] == "fault_injected"]
    assert [event["fault"] for event in injected] == ["sea_state", "valve_drift"]
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)


def test_a_desired_state_beyond_the_joints_range_stops_the_run_at_its_own_sample(tmp_path):
    """A roll sea scaled up 15-fold over 1.5 s (no supervisor) asks at 1.77 s for a platform
    pose whose legs' universal joints are past their range: the adaptive robust law's model
    terms at that desired state cannot be computed. The compiled loop computes them a block
    ahead, for the block's knot samples; a refused one leaves its sample to the general
    composition, which raises there, as one sample at a time does (before: the block's
    preparation raised, and the run stopped at its start, 0 s). The same time, message,
    partial series and events; the compiled loop took every step before it."""
    faults = ({"type": "sea_state", "time": 0.3, "scale": 15.0, "ramp": 1.5},)
    spec = _spec(2.0, ship_motion={"type": "sine", "dof": "roll", "amplitude": 0.1,
                                   "frequency": 0.4},
                 supervisor={"enabled": False}, faults=faults, force=True)  # fmt: skip
    (fast_sim, fast_error, fast), (_, full_error, full) = _stopped_runs(
        spec, tmp_path, "universal joint"
    )
    assert str(fast_error) == str(full_error)
    assert fast_error.time == full_error.time == pytest.approx(1.77)
    assert fast_sim.compiled_steps >= 1765, fast_sim.compiled_steps
    assert fast.events == full.events
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
