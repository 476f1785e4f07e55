"""The motion sensor and the estimator in the loop: calm valves, a NaN sample kept from the
valves, the residual's split, a perfect sensor untouched, bad specs caught at the spec."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_pin.errors import ParameterError
from stewart_pin.runner import build_simulator
from stewart_pin.simulation import RunSpec, paper_run_spec

MRU = {"preset": "mru-standard", "seed": 1}


def _run(controller, sensor, estimator=None, duration=5.0, faults=()):
    spec = paper_run_spec("roll-sine", controller, duration).replace(
        sensor=sensor, estimator=estimator or {}, transient=2.5, faults=faults
    )
    simulator = build_simulator(spec)
    return simulator, simulator.run()


def _high_frequency_rms(result, window=2.5):
    """RMS [mA] of the valve currents minus their 0.2 s moving average (what chatters)."""
    keep = result.series["time"] >= window
    currents = result.series["currents"][keep]
    k = int(round(0.2 * 500))
    smooth = np.stack(
        [np.convolve(currents[:, i], np.ones(k) / k, mode="same") for i in range(6)], axis=1
    )
    return float(np.sqrt(np.mean((currents - smooth)[k:-k] ** 2)))


@pytest.mark.parametrize("controller", ["pid", "pid-ff"])
def test_the_pid_family_stays_calm_with_a_real_motion_sensor(controller):
    """An MRU 5-grade unit (100 Hz, 5 ms, drift, its own heave filter) on roll-sine, through
    the estimator: the valves stay below 80 % of the rated current and the sensor adds at most
    25 % to the high-frequency activity the loop has with a perfect sensor (the PI loop's own
    3 Hz limit cycle, see the README)."""
    _, estimated = _run(controller, MRU)
    _, perfect = _run(controller, {})
    assert max(estimated.metrics.valve_usage) < 0.8
    assert _high_frequency_rms(estimated) < 1.25 * _high_frequency_rms(perfect) + 0.02


def test_the_adaptive_robust_controller_stays_calm_with_a_real_motion_sensor():
    """The same unit: through the estimator the valves stay below 80 %, with their
    high-frequency part at most half of what the raw readings give and below 10 % of the rated
    10 mA (with a perfect sensor it is 0.0002 mA: what remains is the sensor's, see the
    README)."""
    _, estimated = _run("adaptive-robust", MRU)
    _, raw = _run("adaptive-robust", MRU, {"name": "none"})
    assert max(estimated.metrics.valve_usage) < 0.8
    high = _high_frequency_rms(estimated)
    assert high < 0.5 * _high_frequency_rms(raw) and high < 1.0


def test_the_residual_splits_into_tracking_and_sensing_parts():
    """The split's parts compose: residual = tracking + sensing to first order (the rotations
    are below 1e-3 rad, so the second-order terms are below 1e-6 of the residual: 1e-6 m and
    1e-6 rad). The sensing part equals the estimator's error carried rigidly to the platform."""
    simulator, result = _run("adaptive-robust", MRU, duration=3.0)
    s = result.series
    np.testing.assert_allclose(
        s["residual"], s["residual_tracking"] + s["residual_sensing"], atol=2e-6
    )
    sensing = result.metrics.sensing
    assert sensing is not None
    # the estimator's own error per DOF is reported and is of the preset's size in roll
    assert 0.001 < sensing["estimate_error_rms"]["Rx"] < 0.05  # deg (stated 0.02 deg)
    assert simulator.estimator is not None


def test_a_perfect_sensor_bypasses_the_estimator():
    simulator, result = _run("pid", {}, duration=1.0)
    assert simulator.estimator is None
    # no gate: its series all ones, and nothing of it in the metrics
    assert np.all(result.series["estimator_confidence"] == 1.0)
    assert not any(key.startswith("estimator_confidence") for key in result.metrics.sensing)
    # the reference is the truth's: the sensing part is rounding (1e-12 m, rad is far below)
    np.testing.assert_allclose(result.series["residual_sensing"], 0.0, atol=1e-12)
    np.testing.assert_allclose(
        result.series["residual_tracking"], result.series["residual"], atol=1e-12
    )


def test_a_non_finite_sample_never_reaches_a_valve():
    """The sensor sends NaN for 0.3 s: the estimator keeps every such sample out of its state
    and flags it, the supervisor holds, and every valve current stays finite."""
    fault = {"type": "sensor_nan", "time": 1.0, "duration": 0.3}
    simulator, result = _run("adaptive-robust", MRU, duration=2.0, faults=(fault,))
    assert simulator.estimator.rejected_samples > 0
    assert np.all(np.isfinite(result.series["currents"]))
    assert np.all(np.isfinite(result.series["ship_measured"]))
    kinds = [e["kind"] for e in result.events]
    assert "sensor_fault" in kinds
    assert any("NaN" in e.get("detail", "") for e in result.events)


@pytest.mark.parametrize(
    ("table", "spec", "field"),
    [
        ("sensor", {"angle_noise": "-1 deg"}, "sensor.angle_noise"),
        ("sensor", {"preset": "mru-perfect"}, "sensor.preset"),
        ("estimator", {"design_rms_translation": [1, 0, 1]}, "estimator.design_rms_translation"),
        ("estimator", {"name": "ukf"}, "estimator.name"),
    ],
)
def test_a_bad_sensor_or_estimator_spec_fails_when_the_spec_is_built(table, spec, field):
    with pytest.raises(ParameterError) as caught:
        RunSpec.from_dict({table: spec})
    assert caught.value.field == field


def test_a_resumed_run_with_an_mru_and_the_estimator_equals_the_uninterrupted_one(tmp_path):
    """The estimator's state rides in the checkpoint (the unit's too; without it the unit
    recomputes its samples from its power-up at t = 0, the same numbers, more slowly): the
    series after a resume are the uninterrupted run's, bit for bit."""
    from stewart_pin.runner import resume
    from stewart_pin.simulation import load_results

    spec = paper_run_spec("roll-sine", "pid", 4.0).replace(
        sensor=MRU, transient=1.0, checkpoint_interval=1.0, output_rate=250.0
    )
    build_simulator(spec).run(tmp_path / "whole", keep_series=False)

    def interrupt(time):
        if time >= 2.3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(tmp_path / "cut", progress=interrupt)
    resume(tmp_path / "cut")
    a, b = load_results(tmp_path / "whole"), load_results(tmp_path / "cut")
    for name in a.series:
        np.testing.assert_array_equal(a.series[name], b.series[name], err_msg=name)


def test_the_confidence_gate_is_reported_per_dof_where_it_acts_and_where_it_does_not():
    """Roll-sine has no heave, pitch or yaw at the ship frame: through mru-standard their
    estimates are mostly the unit's drift and noise, and with a 4 s gate memory (judged after
    2 s of samples) the gate shrinks them (at 8 s, estimator alone: gains 0.04 / 0.05 / 0.004,
    tests/estimation/test_kalman_block.py); roll and surge are well observed and keep a gain
    of exactly 1 (the gate's margin; sway, with no wave motion either, is gated like heave).
    Over the window (2.5-6 s): heave's least gain below 0.5 and its gain below 0.99 most of
    the window (more than half); roll's mean and least
    exactly 1, never below. The metrics are the series' own figures (the mean of the window's
    samples, to rounding), the series the estimator's gains (its last sample's, exactly, at the
    run's last controller sample), and the printed table shows them. A run whose gate never
    judges (the default 30 s memory: judged after 10 s) reports exactly 1 everywhere."""
    from stewart_pin.cli import _split_table

    simulator, result = _run("pid", MRU, {"gate_time": "4 s"}, duration=6.0)
    sensing, series = result.metrics.sensing, result.series
    assert sensing["estimator_confidence_min"]["Z"] < 0.5, sensing
    assert sensing["estimator_confidence_below_fraction"]["Z"] > 0.5, sensing
    for dof in ("Rx", "X"):
        assert sensing["estimator_confidence_mean"][dof] == 1.0
        assert sensing["estimator_confidence_min"][dof] == 1.0
        assert sensing["estimator_confidence_below_fraction"][dof] == 0.0
    window = series["time"] >= 2.5
    means = series["estimator_confidence"][window].mean(axis=0)
    for k, dof in enumerate(("X", "Y", "Z", "Rx", "Ry", "Rz")):
        assert sensing["estimator_confidence_mean"][dof] == pytest.approx(means[k], rel=1e-12)
    np.testing.assert_array_equal(series["estimator_confidence"][-1],
                                  simulator.estimator.confidence)  # fmt: skip
    table = _split_table(sensing)
    assert "confidence gate, mean" in table and "time below 0.99" in table
    _, passing = _run("pid", MRU, duration=3.0)
    for key in ("mean", "min"):
        assert set(passing.metrics.sensing[f"estimator_confidence_{key}"].values()) == {1.0}
    assert set(passing.metrics.sensing["estimator_confidence_below_fraction"].values()) == {0.0}


def test_a_gate_switched_off_is_not_reported_as_a_gate():
    """``gate_time = 0`` turns the confidence gate off (its gains stay 1): the run's metrics
    then report no gate, as for an estimator without one, rather than a gate of mean 1."""
    simulator, result = _run("pid", MRU, {"gate_time": "0 s"}, duration=3.0)
    assert not simulator.estimator.gated
    assert not any(key.startswith("estimator_confidence") for key in result.metrics.sensing)
    assert np.all(result.series["estimator_confidence"] == 1.0)


def test_the_metrics_recomputed_from_the_series_file_are_the_runs_own(tmp_path):
    """The series file keeps whether the run reported its estimator's gate, so
    :func:`metrics_from_file` recomputes the metrics.json of an MRU run, gate figures
    included, without being told."""
    import json

    from stewart_pin.simulation.results import metrics_from_file

    spec = paper_run_spec("roll-sine", "pid", 3.0).replace(
        sensor=MRU, estimator={"gate_time": "4 s"}, transient=2.5
    )
    simulator = build_simulator(spec)
    result = simulator.run(tmp_path / "run")
    on_disk = json.loads((tmp_path / "run" / "metrics.json").read_text())
    again = metrics_from_file(
        tmp_path / "run" / "series.h5", 2.5, simulator.controller.rated_current,
        (spec.platform.legs.length_min, spec.platform.legs.length_max),
    ).to_dict()  # fmt: skip
    assert "estimator_confidence_min" in on_disk["sensing"]
    assert again["sensing"].keys() == on_disk["sensing"].keys() == result.metrics.sensing.keys()
    for key, per_dof in on_disk["sensing"].items():  # (per DOF; JSON rounds nothing)
        assert again["sensing"][key] == pytest.approx(per_dof, rel=1e-12, nan_ok=True), key


def test_a_plugin_estimator_may_set_its_gate_and_a_block_without_its_gains_is_refused():
    """:attr:`ShipMotionEstimator.confidence` is an attribute a plugin may set (it was a
    read-only property); a gated estimator whose ``readings_block`` gives no gains after its
    samples (``block_confidence``) is refused with the library's error naming it (the run
    stops there, marked partial, as on any library error in the loop), rather than reporting
    the gains of another time."""
    from stewart_pin.errors import StewartPinError
    from stewart_pin.estimation import (
        ESTIMATORS,
        WaveKalmanEstimator,
        WaveKalmanParams,
        register_estimator,
    )
    from stewart_pin.estimation.base import ShipMotionEstimator

    class Settable(ShipMotionEstimator):
        def __init__(self):
            self.confidence = np.ones(6)

        def reading(self, t, reading):
            raise NotImplementedError

        def reset(self):
            pass

        def get_state(self):
            return {}

        def set_state(self, state):
            pass

    assert Settable().gated

    class NoGains(WaveKalmanEstimator):
        def readings_block(self, times, readings, fresh=None):
            out = super().readings_block(times, readings, fresh)
            self.block_confidence = None
            return out

    register_estimator("no-gains", WaveKalmanParams, NoGains)
    try:
        spec = paper_run_spec("roll-sine", "pid", 1.0).replace(
            sensor=MRU, estimator={"name": "no-gains"}, transient=0.5
        )
        with pytest.raises(StewartPinError, match="NoGains.readings_block left block_conf"):
            build_simulator(spec).run()
    finally:
        ESTIMATORS.unregister("no-gains")
