"""Each fault in a short run (issue 9): the run completes, the supervisor detects the fault in a
stated time, no leg passes its stroke, pressures stay physical.

Runs use the adaptive robust controller with a 1 ms step (the controller period), 250 Hz
output. Detection bounds (from the fault's start; measured values in brackets):

==================  ==================================  ==========================
fault               supervisor event                    bound [measured]
==================  ==================================  ==========================
sensor_dropout      sensor_fault (stale), then hold     0.06 s [0.050 s]
sensor_freeze       sensor_fault (frozen), then hold    0.12 s [0.100 s]
sensor_nan          sensor_fault (NaN), then hold       0.002 s [0 s]
latency_spike       sensor_fault (stale), then hold     0.002 s [0 s]
valve_stuck         tracking_error, then hold           1.0 s [0.59 s]
valve_drift         tracking_error, then hold           4.0 s [2.23 s, 5 mA/s]
pump_trip           supply_pressure_low, then park      0.5 s [0.448 s, tau 2 s]
end_stop            end_stop_guard, then hold           0.3 s [0.176 s]
load_shift          load_change (report)                2.5 s [1.9 s, 21 -> 26 t]
sea_state           reference_beyond_stroke, reduced    (when the reference leaves)
==================  ==================================  ==========================

A stuck-open valve (``valve_stuck`` holds the spool where it was, moving) keeps driving its
leg after the supervisor has stopped the reference: nothing in the loop can close that valve,
and the leg ends on its cushion (7.9 mm from the end here), inside the stroke.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from stewart_pin.runner import build_simulator
from stewart_pin.simulation import paper_run_spec
from stewart_pin.simulation.supervisor import HOLD, PARK, REDUCED

LMIN, LMAX = 1.35, 1.95


def _run(scenario: str, fault: dict, duration: float = 4.0, supervisor=None):
    spec = paper_run_spec(scenario, "adaptive-robust", duration).replace(
        step=1e-3, output_rate=250.0, transient=1.0, faults=(fault,), supervisor=supervisor or {}
    )
    return build_simulator(spec).run()


def _first(events, kind):
    times = [e["time"] for e in events if e["kind"] == kind]
    return times[0] if times else None


def _physical(result):
    series = result.series
    assert result.status == "complete"
    for name, values in series.items():
        assert np.all(np.isfinite(values)), name
    lengths = series["leg_lengths"]
    assert lengths.min() >= LMIN and lengths.max() <= LMAX, (lengths.min(), lengths.max())
    pressures = series["pressures"]
    assert pressures.min() >= 0.0 and pressures.max() <= 28e6


CASES = [
    # (name, scenario, fault, detection kind, bound [s], mode reached)
    ("sensor_dropout", "roll-sine", {"type": "sensor_dropout", "time": 1.5, "duration": 0.5},
     "sensor_fault", 0.06, HOLD),
    ("sensor_freeze", "roll-sine", {"type": "sensor_freeze", "time": 1.5, "duration": 0.5},
     "sensor_fault", 0.12, HOLD),
    ("sensor_nan", "roll-sine", {"type": "sensor_nan", "time": 1.5, "duration": 0.5},
     "sensor_fault", 0.002, HOLD),
    ("latency_spike", "roll-sine",
     {"type": "latency_spike", "time": 1.5, "duration": 0.3, "latency": 0.2},
     "sensor_fault", 0.002, HOLD),
    ("valve_stuck", "heave-sine", {"type": "valve_stuck", "time": 1.0, "leg": 3},
     "tracking_error", 1.0, HOLD),
    ("pump_trip", "heave-sine", {"type": "pump_trip", "time": 1.0, "time_constant": 2.0},
     "supply_pressure_low", 0.5, PARK),
    ("end_stop", "heave-sine", {"type": "end_stop", "time": 1.0, "leg": 3, "duration": 1.0},
     "end_stop_guard", 0.3, HOLD),
]  # fmt: skip


@pytest.mark.parametrize(
    "scenario, fault, kind, bound, mode", [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_fault_is_detected_and_the_platform_stays_safe(scenario, fault, kind, bound, mode):
    result = _run(scenario, fault)
    _physical(result)
    detected = _first(result.events, kind)
    assert detected is not None, result.events
    assert fault["time"] <= detected <= fault["time"] + bound, (detected, result.events)
    assert result.series["mode"].max() >= mode
    changes = [e for e in result.events if e["kind"] == "mode_change"]
    assert changes and changes[0]["time"] == pytest.approx(detected)
    injected = [e for e in result.events if e["kind"] == "fault_injected"]
    assert injected and injected[0]["time"] == fault["time"]


def test_sensor_fault_recovers_to_normal():
    fault = {"type": "sensor_nan", "time": 1.0, "duration": 0.3}
    result = _run("roll-sine", fault, duration=3.0)
    kinds = [e["kind"] for e in result.events]
    assert "sensor_recovered" in kinds
    assert result.series["mode"][-1] == 0.0
    # hold: the reference stops; the legs never jump (no leg faster than in normal work)
    assert np.abs(result.series["leg_rates"]).max() < 0.3


def test_valve_drift_is_detected():
    fault = {"type": "valve_drift", "time": 1.0, "leg": 2, "rate": 5.0}
    result = _run("heave-sine", fault, duration=5.0)
    _physical(result)
    detected = _first(result.events, "tracking_error")
    assert detected is not None and detected <= fault["time"] + 4.0


def test_load_shift_is_reported_and_rebuilds_the_plant():
    fault = {"type": "load_shift", "time": 3.0, "mass": 26000.0,
             "com_in_platform": [0.2, 0.0, -0.35]}  # fmt: skip
    result = _run("heave-sine", fault, duration=5.5)
    _physical(result)
    assert _first(result.events, "payload_changed") == pytest.approx(3.0, abs=1e-3)
    detected = _first(result.events, "load_change")
    assert detected is not None and 3.0 < detected <= 3.0 + 2.5
    assert result.series["mode"].max() == 0.0  # the adaptive controller copes: no degradation
    # the payload really changed: more force in the legs afterwards
    forces, time = result.series["forces"].sum(axis=1), result.series["time"]
    assert forces[time > 4.5].mean() > 1.1 * forces[(time > 1.0) & (time < 3.0)].mean()


def test_sea_beyond_the_workspace_reduces_compensation():
    fault = {"type": "sea_state", "time": 0.5, "scale": 2.2, "ramp": 2.0}
    result = _run("roll-sine", fault, duration=5.0)
    _physical(result)
    assert _first(result.events, "reference_beyond_stroke") is not None
    assert result.series["mode"].max() >= REDUCED
    lengths = result.series["leg_lengths"]
    # kept away from the ends: the 40 mm reference margin, less the tracking error
    assert lengths.min() > LMIN + 0.02 and lengths.max() < LMAX - 0.02
    without = _run("roll-sine", fault, duration=5.0, supervisor={"enabled": False})
    assert (
        without.series["leg_lengths"].max() > lengths.max()
        or without.series["leg_lengths"].min() < lengths.min()
    )


def test_without_supervisor_a_nan_reading_stops_the_run_marked_partial(tmp_path):
    from stewart_pin.errors import SimulationDivergedError
    from stewart_pin.simulation import load_results

    fault = {"type": "sensor_nan", "time": 0.5}
    spec = paper_run_spec("roll-sine", "pid", 1.0).replace(
        step=1e-3, output_rate=250.0, transient=0.5, faults=(fault,),
        supervisor={"enabled": False},
    )  # fmt: skip
    with pytest.raises(SimulationDivergedError):
        build_simulator(spec).run(tmp_path / "run")
    assert load_results(tmp_path / "run").status["status"] == "partial"


def test_supervisor_changes_nothing_without_faults():
    """Fault-free: the same series, bit for bit, with the supervisor on and off."""
    spec = paper_run_spec("roll-sine", "adaptive-robust", 3.0).replace(
        step=1e-3, output_rate=250.0, transient=1.5
    )
    on = build_simulator(spec).run()
    off = build_simulator(spec.replace(supervisor={"enabled": False})).run()
    for name in on.series:
        np.testing.assert_array_equal(on.series[name], off.series[name], err_msg=name)
    assert json.dumps(on.metrics.to_dict()) == json.dumps(off.metrics.to_dict())
    assert not [e for e in on.events if e["kind"] == "mode_change"]
