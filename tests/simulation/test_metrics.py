"""The metrics on hand-made series whose amplitudes and RMS values are known in closed form.

Every figure here is exact arithmetic on a few distinct values, so the tolerances are rounding
only (1e-12 relative): a wrong sign, a missing ``abs``, a wrong window or a wrong scale moves a
figure by order one.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from stewart_pin.simulation import DOF_NAMES, MetricsAccumulator, compute_metrics

LMIN, LMAX = 1.0, 1.5  # stroke [m]: centre 1.25, half stroke 0.25
RATED = 10.0  # mA
WINDOW = 1.0  # s


def hand_made_series(n_window: int = 400) -> dict[str, np.ndarray]:
    """A transient (t < 1 s) of 10 samples, then ``n_window`` samples alternating between two
    values per channel whose negative peak is larger in magnitude than the positive one."""
    n_transient = 10
    time = np.concatenate([np.linspace(0.0, 0.9, n_transient), WINDOW + 1e-3 * np.arange(n_window)])
    n = time.size
    sign = np.where(np.arange(n_window) % 2 == 0, 1.0, -1.0)
    # residual in the window: +1 mm / -3 mm on X, etc.; angles +0.5 deg / -2 deg on Ry
    positive = np.array([1e-3, 0.0, 0.0, 0.0, math.radians(0.5), 0.0])
    negative = np.array([-3e-3, 0.0, 0.0, 0.0, math.radians(-2.0), 0.0])
    residual = np.zeros((n, 6))
    residual[n_transient:] = np.where(sign[:, None] > 0, positive, negative)
    residual[:n_transient, 0] = -7e-3  # a transient peak beyond the window's, also negative
    ship = np.zeros((n, 6))
    ship[n_transient:, 0] = -20e-3 * sign  # +-20 mm of surge at the platform
    ship[n_transient:, 4] = math.radians(4.0) * sign  # +-4 deg of pitch
    lengths_desired = np.full((n, 6), 1.25)
    lengths = lengths_desired.copy()
    lengths[n_transient:, 2] += np.where(sign > 0, 0.5e-3, -2e-3)  # leg 3 error +0.5 / -2 mm
    lengths[5, 1] = LMIN + 0.05  # leg 2 at 0.2 m below mid-stroke once: usage 0.8
    currents = np.zeros((n, 6))
    currents[n_transient:, 0] = np.where(sign > 0, 2.0, -6.0)  # mA: peak |-6| = 0.6 rated
    pressures = np.full((n, 12), 5e6)
    pressures[3, 7] = 12e6
    pressures[20, 2] = 0.4e6
    loop = np.full(n, 1e-13)
    loop[30] = 3e-12
    return {
        "time": time,
        "residual": residual,
        "ship_at_platform": ship,
        "leg_lengths": lengths,
        "leg_lengths_desired": lengths_desired,
        "currents": currents,
        "pressures": pressures,
        "loop_residual": loop,
    }


def test_amplitudes_are_absolute_peaks_and_rms_is_the_root_mean_square():
    metrics = compute_metrics(hand_made_series(), WINDOW, RATED, (LMIN, LMAX))
    rel = dict(rel=1e-12, abs=1e-15)
    # the window alternates +1 / -3 mm: the amplitude is |-3| = 3, RMS sqrt((1 + 9) / 2)
    assert metrics.residual_amplitude["X"] == pytest.approx(3.0, **rel)
    assert metrics.residual_rms["X"] == pytest.approx(math.sqrt(5.0), **rel)
    assert metrics.residual_amplitude["Ry"] == pytest.approx(2.0, **rel)
    assert metrics.residual_rms["Ry"] == pytest.approx(math.sqrt((0.25 + 4.0) / 2), **rel)
    for name in ("Y", "Z", "Rx", "Rz"):
        assert metrics.residual_amplitude[name] == 0.0
    # the transient's -7 mm counts only in the figure with the transient
    assert metrics.residual_amplitude_with_transient["X"] == pytest.approx(7.0, **rel)
    assert metrics.ship_motion_amplitude["X"] == pytest.approx(20.0, **rel)
    assert metrics.ship_motion_amplitude["Ry"] == pytest.approx(4.0, **rel)
    assert metrics.compensation_ratio["X"] == pytest.approx(1.0 - 3.0 / 20.0, **rel)
    assert metrics.compensation_ratio["Ry"] == pytest.approx(1.0 - 2.0 / 4.0, **rel)
    assert math.isnan(metrics.compensation_ratio["Z"])  # no ship motion in heave
    assert metrics.leg_error_amplitude_mm[2] == pytest.approx(2.0, **rel)
    assert metrics.leg_error_rms_mm[2] == pytest.approx(math.sqrt((0.25 + 4.0) / 2), **rel)
    assert metrics.valve_usage[0] == pytest.approx(0.6, **rel)
    assert metrics.stroke_usage[1] == pytest.approx(0.8, **rel)  # the short end counts too
    assert metrics.stroke_usage[0] == 0.0
    assert metrics.peak_pressure_mpa == pytest.approx(12.0, **rel)
    assert metrics.min_pressure_mpa == pytest.approx(0.4, **rel)
    assert metrics.max_loop_residual_m == pytest.approx(3e-12, **rel)


def test_a_window_no_sample_reaches_falls_back_to_the_whole_run():
    metrics = compute_metrics(hand_made_series(), 1e6, RATED, (LMIN, LMAX))
    assert metrics.residual_amplitude["X"] == pytest.approx(7.0, rel=1e-12)


@pytest.mark.parametrize("block", [1, 7, 64, 409, 10_000])
def test_blocks_of_any_size_give_the_figures_of_the_whole_series(block):
    series = hand_made_series()
    rng = np.random.default_rng(3)
    series["residual"] = series["residual"] + 1e-4 * rng.standard_normal(series["residual"].shape)
    whole = compute_metrics(series, WINDOW, RATED, (LMIN, LMAX)).to_dict()
    accumulator = MetricsAccumulator(WINDOW, RATED, (LMIN, LMAX))
    n = series["time"].size
    for start in range(0, n, block):
        accumulator.add({name: values[start : start + block] for name, values in series.items()})
    blocks = accumulator.result().to_dict()
    assert blocks.keys() == whole.keys()
    for key in ("residual_amplitude", "residual_rms", "residual_amplitude_with_transient"):
        for name in DOF_NAMES:
            # maxima exact; sums of squares regrouped: rounding of a few hundred terms
            assert blocks[key][name] == pytest.approx(whole[key][name], rel=1e-12, abs=0.0)
    for key in ("leg_error_rms_mm", "valve_usage", "stroke_usage"):
        np.testing.assert_allclose(blocks[key], whole[key], rtol=1e-12, atol=0.0)


def _with_split(series: dict[str, np.ndarray], sensing: float, confidence=None):
    """``series`` with the residual split (its sensing part ``sensing`` [m] in X throughout,
    the tracking part the rest) and the estimator's confidence gains (n, 6) when given."""
    n = series["time"].size
    out = dict(series)
    out["residual_sensing"] = np.zeros((n, 6))
    out["residual_sensing"][:, 0] = sensing
    out["residual_tracking"] = series["residual"] - out["residual_sensing"]
    out["leg_lengths_reference"] = series["leg_lengths_desired"].copy()
    out["ship_pose"] = np.zeros((n, 6))
    out["ship_measured"] = np.zeros((n, 6))
    if confidence is not None:
        out["estimator_confidence"] = confidence
    return out


def test_the_confidence_gate_is_reported_per_dof_over_the_window():
    """Gains known in closed form: heave (Z) 1 in the transient (outside the window) and
    alternating 0.2 / 1.0 in the window: mean 0.6, least 0.2, below 0.99 half the time; pitch
    (Ry) 0.995 throughout (0.99 is the level: never below); the others exactly 1 (a gate that
    passes: mean 1, least 1, never below). Exact arithmetic on a few values: rounding only."""
    series = hand_made_series()
    n = series["time"].size
    gains = np.ones((n, 6))
    window = series["time"] >= WINDOW
    gains[window, 2] = np.where(np.arange(window.sum()) % 2 == 0, 0.2, 1.0)
    gains[:, 4] = 0.995
    gains[~window, 4] = 0.1  # (in the transient: not counted)
    sensing = compute_metrics(_with_split(series, 1e-3, gains), WINDOW, RATED,
                              (LMIN, LMAX), gate=True).sensing  # fmt: skip
    rel = dict(rel=1e-12, abs=1e-15)
    assert sensing["estimator_confidence_mean"]["Z"] == pytest.approx(0.6, **rel)
    assert sensing["estimator_confidence_min"]["Z"] == 0.2
    assert sensing["estimator_confidence_below_fraction"]["Z"] == 0.5
    assert sensing["estimator_confidence_mean"]["Ry"] == pytest.approx(0.995, **rel)
    assert sensing["estimator_confidence_below_fraction"]["Ry"] == 0.0
    for dof in ("X", "Y", "Rx", "Rz"):
        assert sensing["estimator_confidence_mean"][dof] == 1.0
        assert sensing["estimator_confidence_min"][dof] == 1.0
        assert sensing["estimator_confidence_below_fraction"][dof] == 0.0


def test_a_run_without_a_gate_reports_none_and_its_sensing_block_is_unchanged():
    """A run without an estimator's gate (a perfect sensor: ``gate`` false, the series' gains
    of 1 notwithstanding) reports none: the ``sensing`` block has exactly the keys it had
    before the gate was reported, with the same values as the series without the gains."""
    series = hand_made_series()
    ones = np.ones((series["time"].size, 6))
    with_gains = compute_metrics(_with_split(series, 1e-12, ones), WINDOW, RATED, (LMIN, LMAX))
    without = compute_metrics(_with_split(series, 1e-12), WINDOW, RATED, (LMIN, LMAX))
    assert json.dumps(with_gains.to_dict()) == json.dumps(without.to_dict())  # (NaN too)
    assert not any(key.startswith("estimator_confidence") for key in with_gains.sensing)
