"""The supervisor's timers that run without it acting, in the compiled loop: a chamber at a
pressure bound (reported once per stay, after ``pressure_limit_time``), a leg beyond
``tracking_limit`` (a tracking error after ``tracking_time``), and a raw reading repeated
between a slower sensor's samples (frozen after ``frozen_time``; its tests are in
``test_compiled_sensor_faults.py``). While a timer runs there is nothing to report yet, so
the compiled loop takes those samples (a repeated reading as a quiet sample; the pressure
and tracking timers through the supervisor's plan, ``test_compiled_supervisor.py``, from the
sample after the one a timer starts on) and carries the timer; the sample at which the
general composition would report goes back to it. The reference is ``Simulator(block_ahead=
False)``, one sample at a time: the same arithmetic, so every series, event and the
supervisor's state are compared bit for bit."""

from __future__ import annotations

import pytest
from stewart_helpers import assert_same_controller, assert_same_series, assert_same_supervisor

from stewart_pin.runner import build_controller
from stewart_pin.simulation import Simulator, paper_run_spec


def _runs(controller: str, duration: float, supervisor: dict):
    spec = paper_run_spec("roll-sine", controller, duration).replace(
        transient=min(1.5, duration / 2), output_rate=250.0, supervisor=supervisor
    )
    fast_sim = Simulator(spec, build_controller(spec))
    full_sim = Simulator(spec, build_controller(spec), block_ahead=False)
    return (fast_sim, fast_sim.run()), (full_sim, full_sim.run())


def _assert_bit_for_bit(fast_sim, fast, full_sim, full) -> None:
    assert_same_series(fast, full)
    assert_same_supervisor(fast_sim, full_sim)
    assert_same_controller(fast_sim, full_sim, signals=False)


def test_a_chamber_at_its_bound_runs_the_pressure_timer_in_the_compiled_loop():
    """The paper's PID touches the relief and cavitation bounds in normal work (its chambers
    from 0.6 s on, a few hundred ms at a time): with the default 0.5 s nothing is reported,
    and the samples at a bound, whose timer runs, take the compiled loop (before: 146 of
    4000 went one at a time)."""
    (fast_sim, fast), (full_sim, full) = _runs("pid", 4.0, {})
    _assert_bit_for_bit(fast_sim, fast, full_sim, full)
    assert full.events == []
    # (the sample a stay at a bound starts on goes through the general composition, 6 stays
    # here; the supervisor's plan takes the rest)
    assert fast_sim.compiled_steps >= 4000 - 10


def test_a_pressure_bound_reported_in_the_compiled_loop_is_reported_once_at_the_same_sample():
    """``pressure_limit_time`` 20 ms: each stay at a bound longer than that is reported once,
    by the general composition at the sample where the timer reaches it, and the compiled
    loop takes the samples before and after it (the report's flag carried through them: no
    second report within one stay)."""
    (fast_sim, fast), (full_sim, full) = _runs("pid", 4.0, {"pressure_limit_time": 0.02})
    _assert_bit_for_bit(fast_sim, fast, full_sim, full)
    reported = [e for e in full.events if e["kind"] == "chamber_pressure_limit"]
    assert len(reported) >= 2, full.events  # (several stays: the flag is cleared between)
    assert fast_sim.compiled_steps >= 4000 - 10 - 2 * len(reported)


@pytest.mark.parametrize("tracking_time, reported", [(0.5, False), (0.02, True)])
def test_a_tracking_timer_runs_in_the_compiled_loop_until_it_is_due(tracking_time, reported):
    """A ``tracking_limit`` of 3 mm, which the PID's legs (its lag) cross in normal work, for
    at most about 0.2 s at a time (60 % of the first 1.5 s beyond it): with a 0.5 s
    ``tracking_time`` the timers start, stop and restart in the compiled loop with nothing
    reported; with 20 ms a tracking error is reported at the same sample as one sample at a
    time, and the supervisor holds (one sample at a time from there on)."""
    supervisor = {"tracking_limit": 3e-3, "tracking_time": tracking_time}
    (fast_sim, fast), (full_sim, full) = _runs("pid", 1.5, supervisor)
    _assert_bit_for_bit(fast_sim, fast, full_sim, full)
    errors = [e for e in full.events if e["kind"] == "tracking_error"]
    assert bool(errors) == reported, full.events
    if reported:
        assert fast_sim.compiled_steps > 0.9 * 1000 * errors[0]["time"]
    else:
        assert fast_sim.compiled_steps >= 1500 - 10  # (a timer's first sample: general)


def test_a_sync_inside_a_reported_stay_at_a_bound_keeps_the_reports_flag():
    """A load shift at 2.990 s, 6 ms after the 20 ms pressure timer reported a stay at a
    bound (2.984 s; the stay lasts to 2.999 s), takes its step through the general
    composition: the supervisor takes back the timer and its report's flag as the compiled
    samples left them, so that stay is reported once, as one sample at a time reports it.
    (The shift is to the payload's own mass: its step, not its effect, is what this test
    needs.)"""
    spec = paper_run_spec("roll-sine", "pid", 3.2)
    fault = {"type": "load_shift", "time": 2.99, "mass": spec.plant_payload.mass}
    spec = spec.replace(transient=1.5, output_rate=250.0, faults=(fault,),
                        supervisor={"pressure_limit_time": 0.02})  # fmt: skip
    fast_sim = Simulator(spec, build_controller(spec))
    fast = fast_sim.run()
    full_sim = Simulator(spec, build_controller(spec), block_ahead=False)
    full = full_sim.run()
    kinds = [(e["time"], e["kind"]) for e in full.events]
    assert kinds == [(2.984, "chamber_pressure_limit"), (2.99, "payload_changed"),
                     (2.99, "fault_injected")], kinds  # fmt: skip
    _assert_bit_for_bit(fast_sim, fast, full_sim, full)
    assert fast_sim.compiled_steps >= 3200 - 10
