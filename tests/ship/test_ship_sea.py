"""Irregular seas: spectra, random-phase synthesis, RAOs (closed form and the MSS vessel)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.signal import welch

from stewart_pin.errors import ShipMotionError
from stewart_pin.ship import (
    ClosedFormRAO,
    ElevationRAO,
    IrregularMotion,
    JonswapSpectrum,
    PiersonMoskowitzSpectrum,
    jonswap,
    load_mss_rao,
    motion_from_spec,
    pierson_moskowitz,
    transfer_to_point,
)

REPO_ROOT = Path(__file__).resolve().parents[2]
MSS_FILE = REPO_ROOT.parent / "shared" / "data" / "mss-supply-vessel" / "supply.mat"
needs_mss = pytest.mark.skipif(
    not MSS_FILE.exists(),
    reason=f"MSS supply-vessel data not found at {MSS_FILE} (kept outside the repository)",
)


# ---------------------------------------------------------------------------- spectra
def test_pierson_moskowitz_has_its_hs_and_peak():
    s = PiersonMoskowitzSpectrum(2.5, 9.0)
    assert s.significant_height() == pytest.approx(2.5, rel=1e-4)
    w = np.linspace(0.2, 3.0, 20001)
    assert w[np.argmax(s.density(w))] == pytest.approx(2 * np.pi / 9.0, rel=1e-3)


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0, 7.0])
def test_jonswap_hs_within_one_percent(gamma):
    s = JonswapSpectrum(2.0, 8.0, gamma)
    assert s.significant_height() == pytest.approx(2.0, rel=0.01)
    w = np.linspace(0.2, 3.0, 20001)
    assert w[np.argmax(s.density(w))] == pytest.approx(2 * np.pi / 8.0, rel=2e-3)


def test_jonswap_with_gamma_one_is_pierson_moskowitz():
    w = np.linspace(0.1, 4.0, 50)
    np.testing.assert_allclose(jonswap(w, 2.0, 8.0, 1.0), pierson_moskowitz(w, 2.0, 8.0))
    assert pierson_moskowitz(np.array([0.0, -1.0]), 2.0, 8.0).tolist() == [0.0, 0.0]


# ---------------------------------------------------------------------------- synthesis
@pytest.fixture(scope="module")
def sea():
    spectrum = JonswapSpectrum(2.0, 8.0, 3.3)
    return IrregularMotion(spectrum, ElevationRAO(), seed=11, components=200)


@pytest.fixture(scope="module")
def long_record(sea):
    t = np.arange(0.0, 1800.0, 0.25)
    return t, sea.sample(t)


def test_irregular_heave_has_the_significant_height(sea, long_record):
    _, s = long_record
    hs = 4.0 * np.std(s.position[:, 2])
    # 4 std over 30 min against the nominal Hs (measured: 0.4 % off for this seed)
    assert hs == pytest.approx(2.0, rel=0.03)
    # the exact discrete m0 of the series
    assert 4.0 * np.sqrt(sea.variance()[2]) == pytest.approx(
        sea.spectrum.significant_height(sea.omega_min, sea.omega_max), rel=2e-3
    )


def test_irregular_heave_has_the_peak_period(sea, long_record):
    t, s = long_record
    f, psd = welch(s.position[:, 2], fs=1.0 / (t[1] - t[0]), nperseg=2048)
    tp = 1.0 / f[np.argmax(psd)]
    assert tp == pytest.approx(8.0, rel=0.05)


def test_heave_is_minus_the_elevation(sea):
    t = np.linspace(0.0, 100.0, 201)
    np.testing.assert_allclose(sea.sample(t).position[:, 2], -sea.wave_elevation(t), atol=1e-12)


def test_same_seed_same_series(sea):
    t = np.linspace(0.0, 60.0, 301)
    twin = IrregularMotion(JonswapSpectrum(2.0, 8.0, 3.3), ElevationRAO(), seed=11)
    np.testing.assert_array_equal(twin.sample(t).position, sea.sample(t).position)
    other = IrregularMotion(JonswapSpectrum(2.0, 8.0, 3.3), ElevationRAO(), seed=12)
    assert not np.allclose(other.sample(t).position, sea.sample(t).position)


@pytest.fixture(scope="module")
def roll_sea():
    rao = ClosedFormRAO(80.0, 18.0, 6.0, 0.65, gm=1.5, roll_damping_ratio=0.08)
    return IrregularMotion(
        JonswapSpectrum(2.0, 9.0, 3.3),
        rao,
        heading=np.pi / 2,
        seed=5,
        components=300,
        omega_min=0.25,
        omega_max=2.0,
    )


def test_one_dof_roll_response_is_rao_squared_times_spectrum(roll_sea):
    """Frequency domain: Welch PSD of the synthesised roll vs |H|^2 S, and the exact m0."""
    m = roll_sea
    w = np.linspace(m.omega_min, m.omega_max, 4001)
    target = m.response_spectrum(w)[3]  # rad^2 s / rad
    m0 = np.trapezoid(target, w)
    # discrete m0 of the series equals the continuous one
    assert m.variance()[3] == pytest.approx(m0, rel=0.01)
    dt = 0.25
    t = np.arange(0.0, 4000.0, dt)
    roll = m.sample(t).rpy[:, 0]
    assert np.var(roll) == pytest.approx(m0, rel=0.05)
    f, psd = welch(roll, fs=1.0 / dt, nperseg=1024)  # one-sided, per Hz
    omega, psd_w = 2 * np.pi * f, psd / (2 * np.pi)  # per rad/s
    # compare band by band (each band spans several Welch bins)
    edges = np.linspace(0.3, 1.6, 14)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel, ref = (omega >= lo) & (omega < hi), (w >= lo) & (w < hi)
        estimated = np.sum(psd_w[sel]) * (omega[1] - omega[0])
        expected = np.trapezoid(target[ref], w[ref])
        assert estimated == pytest.approx(expected, rel=0.25, abs=0.02 * m0)
    # the roll RAO peaks at the roll resonance
    gain = np.abs(m.rao.response(w, np.pi / 2)[3])
    assert w[np.argmax(gain)] == pytest.approx(m.rao.roll_natural_frequency, rel=0.1)


def test_linear_point_transfer_matches_the_rigid_body_motion(roll_sea):
    """Frequency-domain transfer to a hull point vs the exact time-domain transfer, small
    motions (they agree to first order)."""
    p = np.array([20.0, -5.0, -12.0])
    rao = roll_sea.rao
    moved = IrregularMotion(
        roll_sea.spectrum,
        rao.at_point(p),
        heading=np.pi / 2,
        seed=5,
        components=300,
        omega_min=0.25,
        omega_max=2.0,
    )
    t = np.linspace(0.0, 200.0, 401)
    exact = roll_sea.sample(t)
    point_world = exact.position + np.einsum("nij,j->ni", exact.rotation, p) - p
    angles = np.max(np.abs(exact.rpy))
    assert angles < 0.2
    err = np.max(np.abs(moved.sample(t).position - point_world))
    assert err < 2.0 * angles**2 * np.linalg.norm(p)  # second-order small
    H = np.array([[0, 0, 0, 0.1j, 0.02, 0]], dtype=complex).T
    np.testing.assert_allclose(transfer_to_point(H, [0, 0, -10])[:3, 0], [-0.2, 1j, 0])


# ---------------------------------------------------------------------------- closed form
def test_closed_form_limits():
    rao = ClosedFormRAO(100.0, 20.0, 7.0, 0.7, gm=1.8, roll_radius_of_gyration=8.0)
    w = np.array([0.05])
    k = w**2 / 9.81
    head = rao.response(w, np.pi)
    assert head[2, 0] == pytest.approx(-1.0, abs=0.01)  # heave follows long waves (z down)
    assert head[4, 0] == pytest.approx(1j * k[0], rel=0.02)  # pitch follows the slope
    w, k = np.array([0.01]), 0.01**2 / 9.81
    beam = rao.response(w, np.pi / 2)
    assert beam[3, 0] == pytest.approx(1j * k, rel=0.01)  # roll follows the slope
    assert rao.roll_natural_frequency == pytest.approx(np.sqrt(9.81 * 1.8) / 8.0)
    # mirror headings: roll changes sign, heave does not
    a, b = (
        rao.response(np.array([0.6]), np.deg2rad(60)),
        rao.response(np.array([0.6]), np.deg2rad(-60)),
    )
    assert a[3, 0] == pytest.approx(-b[3, 0])
    assert a[2, 0] == pytest.approx(b[2, 0])
    with pytest.raises(ShipMotionError, match="block_coefficient"):
        ClosedFormRAO(100.0, 20.0, 7.0, 1.7, gm=1.8)


# ---------------------------------------------------------------------------- MSS data
@pytest.fixture(scope="module")
def mss():
    if not MSS_FILE.exists():
        pytest.skip(f"MSS supply-vessel data not found at {MSS_FILE}")
    return load_mss_rao(MSS_FILE)


@needs_mss
def test_mss_loader(mss):
    assert mss.values.shape == (6, 36, 36)
    assert mss.omegas[0] == pytest.approx(0.1047, abs=1e-4)
    assert mss.info["Lpp"] == pytest.approx(82.8, abs=1e-3)
    assert mss.info["GM_T"] == pytest.approx(2.144, abs=1e-6)
    # heave -> -1 (phase pi, z down) at low frequency, every heading
    low = mss.values[2, 0, :]
    np.testing.assert_allclose(np.abs(low), 1.0, atol=0.01)
    np.testing.assert_allclose(np.cos(np.angle(low)), -1.0, atol=1e-3)
    # beam-sea roll peak near 0.054 rad/m at 0.66 rad/s
    beam = np.abs(mss.values[3, :, 9])
    assert beam.max() == pytest.approx(0.054, abs=0.001)
    assert mss.omegas[np.argmax(beam)] == pytest.approx(0.66, abs=0.01)


@needs_mss
def test_mss_heading_and_phase_conventions(mss):
    """beta and -beta mirror: equal amplitudes; surge/heave/pitch phases equal, sway/roll/yaw
    phases differ by pi. Long waves: following seas (0 deg) surge and pitch lag by pi/2 with
    |pitch| = k; waves to starboard (90 deg) sway lags and roll leads by pi/2; roll lags more
    through its resonance (the cos(omega t + phase) sign)."""
    v = mss.values
    for j in range(1, 18):
        mirror = 36 - j
        np.testing.assert_allclose(
            np.abs(v[:, :, j]), np.abs(v[:, :, mirror]), rtol=1e-6, atol=1e-9
        )
        strong = np.abs(v[:, :, j]) > 1e-3
        ratio = v[:, :, j] / np.where(strong, v[:, :, mirror], 1.0)
        for k, sign in zip(range(6), (1, -1, 1, -1, 1, -1), strict=True):
            np.testing.assert_allclose(ratio[k][strong[k]], sign, atol=1e-3)
    w0, k0 = mss.omegas[0], mss.omegas[0] ** 2 / 9.81
    np.testing.assert_allclose(np.angle(v[[0, 4], 0, 0]), -np.pi / 2, atol=0.02)
    assert abs(v[4, 0, 0]) == pytest.approx(k0, rel=0.1)
    np.testing.assert_allclose(np.angle(v[[0, 4], 0, 18]), np.pi / 2, atol=0.02)
    assert np.angle(v[1, 0, 9]) == pytest.approx(-np.pi / 2, abs=0.02)
    assert np.angle(v[3, 0, 9]) == pytest.approx(np.pi / 2, abs=0.02)
    roll_phase = np.unwrap(np.angle(v[3, :25, 9]))
    assert np.all(np.diff(roll_phase) < 0)
    assert w0 > 0


@needs_mss
def test_mss_irregular_motion_from_spec(mss):
    spec = {
        "type": "irregular",
        "spectrum": {"type": "jonswap", "hs": "3 m", "tp": "9 s"},
        "rao": {"type": "mss", "path": str(MSS_FILE)},
        "heading": "90 deg",
        "seed": 2,
        "components": 150,
        "centre": [0, 0, 5],
    }
    m = motion_from_spec(spec)
    assert motion_from_spec(m.to_spec()).to_spec() == m.to_spec()
    w = np.linspace(m.omega_min, m.omega_max, 3001)
    m0 = np.trapezoid(m.response_spectrum(w)[3], w)
    assert m.variance()[3] == pytest.approx(m0, rel=0.03)
    roll = m.sample(np.arange(0.0, 3000.0, 0.5)).rpy[:, 0]
    assert np.var(roll) == pytest.approx(m0, rel=0.1)
    # interpolation reproduces the table on its grid
    np.testing.assert_allclose(
        mss.response(mss.omegas, mss.headings[7]), mss.values[:, :, 7], atol=1e-12
    )


def test_mss_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ShipMotionError, match="cannot read"):
        load_mss_rao(tmp_path / "none.mat")


def test_the_mss_type_without_a_path_reads_the_supply_vessel_shipped_with_the_package():
    from stewart_pin.ship import motion_from_spec
    from stewart_pin.ship.rao import rao_from_spec, supply_vessel_path

    packaged = supply_vessel_path()
    assert packaged.is_file() and (packaged.parent / "LICENSE").is_file()
    rao = rao_from_spec({"type": "mss"})
    assert rao.values.shape == (6, 36, 36)
    assert rao.info["Lpp"] == pytest.approx(82.8, abs=1e-3)
    # the spec names no path, so a run.toml that uses it stays valid on another machine
    assert rao.to_spec() == {"type": "mss", "speed_index": 0}
    spec = {
        "type": "irregular",
        "spectrum": {"type": "jonswap", "hs": "1 m", "tp": "8 s"},
        "rao": {"type": "mss"},
        "heading": "90 deg",
    }
    motion = motion_from_spec(spec)
    again = motion_from_spec(motion.to_spec())
    times = np.linspace(0.0, 20.0, 41)
    np.testing.assert_array_equal(motion.sample(times).position, again.sample(times).position)
    if MSS_FILE.exists():  # the copy is the shared file, byte for byte
        assert packaged.read_bytes() == MSS_FILE.read_bytes()
        np.testing.assert_array_equal(rao.values, load_mss_rao(MSS_FILE).values)
