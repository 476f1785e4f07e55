"""Ship-motion core: scenarios, exact twist/acceleration, ramp, centre, specs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from stewart_pin.errors import ShipMotionError
from stewart_pin.ship import (
    ClosedFormRAO,
    IrregularMotion,
    JonswapSpectrum,
    PaperScenario,
    RestMotion,
    SineComponent,
    SineMotion,
    motion_from_spec,
    motion_from_toml,
    paper_scenario,
    smooth_ramp,
)

DEG = np.pi / 180.0

# Central differences with step H on SE3 have an O(H^2) truncation error; with H = 1e-4 s and
# motions of at most a few rad/s^2, the differences agree with the analytic values to ~1e-8.
H = 1e-4
TOL = 1e-6


def body_twist_fd(motion, t: float, h: float = H) -> np.ndarray:
    """Body twist from central differences of the pose: log6(T(t)^-1 T(t +- h)) / (2h)."""
    T0 = motion.state(t).pose_ship_in_world
    plus = pin.log6(T0.actInv(motion.state(t + h).pose_ship_in_world)).vector
    minus = pin.log6(T0.actInv(motion.state(t - h).pose_ship_in_world)).vector
    return (plus - minus) / (2.0 * h)


def body_acc_fd(motion, t: float, h: float = H) -> np.ndarray:
    plus = motion.state(t + h).twist_ship_in_ship.vector
    minus = motion.state(t - h).twist_ship_in_ship.vector
    return (plus - minus) / (2.0 * h)


def _sources():
    big = SineMotion(
        [
            SineComponent("x", 1.5, 0.13),
            SineComponent("y", 0.7, 0.21, 0.4),
            SineComponent("z", 0.4, 0.3, 1.0),
            SineComponent("roll", 0.5, 0.17, 0.2),
            SineComponent("pitch", 0.3, 0.23, 2.0),
            SineComponent("yaw", 0.9, 0.07, -1.0),
        ],
        centre=(3.0, -1.0, 2.5),
    )
    sea = IrregularMotion(
        JonswapSpectrum(3.0, 9.0),
        ClosedFormRAO(80.0, 18.0, 6.0, 0.65, 2.0),
        heading=np.deg2rad(135.0),
        seed=4,
        components=60,
        centre=(-10.0, 2.0, 5.0),
        ramp=20.0,
    )
    return {
        "roll-sine about a centre": paper_scenario("roll-sine", centre=(0.0, 0.0, 4.0)),
        "six-dof sines, large angles": big,
        "irregular, ramped": sea,
    }


@pytest.mark.parametrize("name", list(_sources()))
@pytest.mark.parametrize("t", [0.3, 7.1, 13.77])
def test_twist_and_acceleration_match_finite_differences(name, t):
    motion = _sources()[name]
    state = motion.state(t)
    np.testing.assert_allclose(
        state.twist_ship_in_ship.vector, body_twist_fd(motion, t), atol=TOL, rtol=0
    )
    np.testing.assert_allclose(
        state.acceleration_ship_in_ship.vector, body_acc_fd(motion, t), atol=TOL, rtol=0
    )


def test_vectorised_sample_matches_state():
    motion = _sources()["six-dof sines, large angles"]
    times = np.linspace(-3.0, 40.0, 37)
    samples = motion.sample(times)
    for i, t in enumerate(times):
        state = motion.state(t)
        ref = samples.state(i)
        assert ref.pose_ship_in_world.isApprox(state.pose_ship_in_world, 1e-12)
        np.testing.assert_allclose(
            ref.twist_ship_in_ship.vector, state.twist_ship_in_ship.vector, atol=1e-12
        )
        np.testing.assert_allclose(
            ref.acceleration_ship_in_ship.vector, state.acceleration_ship_in_ship.vector, atol=1e-12
        )
        np.testing.assert_allclose(
            samples.classical_acceleration_in_world()[i],
            state.classical_acceleration_in_world(),
            atol=1e-12,
        )


def test_angular_velocity_is_pinocchio_rpy_jacobian():
    motion = _sources()["six-dof sines, large angles"]
    for t in (0.5, 4.0, 11.0):
        q, qd, _ = motion.coordinates(t)
        J = pin.rpy.computeRpyJacobian(q[0, 3:], pin.LOCAL)
        np.testing.assert_allclose(
            motion.state(t).twist_ship_in_ship.angular, J @ qd[0, 3:], atol=1e-12
        )


def test_rotation_about_centre_keeps_the_centre_fixed():
    c = np.array([0.0, 0.0, 4.0])
    motion = paper_scenario("roll-sine", centre=c)
    for t in np.linspace(0.0, 10.0, 11):
        pose = motion.state(t).pose_ship_in_world
        np.testing.assert_allclose(pose.act(c), c, atol=1e-12)
    # rolling starboard-down about a centre below the deck moves the deck to starboard (+y)
    assert motion.state(2.5).pose_ship_in_world.translation[1] > 0.5


def test_roll_sine_scenario():
    m = paper_scenario("roll-sine")
    s = m.sample(np.arange(0.0, 100.0, 0.01))
    assert np.max(np.abs(s.rpy[:, 0])) == pytest.approx(8.0 * DEG, rel=1e-6)
    assert s.rpy[250, 0] == pytest.approx(8.0 * DEG, abs=1e-15)  # t = 2.5 s, a quarter period
    assert np.max(np.abs(s.coordinates[:, [0, 1, 2, 4, 5]])) == 0.0
    assert np.max(np.abs(s.position)) == 0.0
    spectrum = np.abs(np.fft.rfft(s.rpy[:, 0]))
    assert np.fft.rfftfreq(len(s.time), 0.01)[np.argmax(spectrum)] == pytest.approx(0.1)
    assert m.state(0.0).pose_ship_in_world.isIdentity()


def test_heave_sine_scenario():
    m = paper_scenario("heave-sine")
    s = m.sample(np.arange(0.0, 20.0, 0.001))
    assert np.max(np.abs(s.position[:, 2])) == pytest.approx(0.2, rel=1e-6)
    assert m.state(0.5).pose_ship_in_world.translation[2] == pytest.approx(0.2, abs=1e-15)
    spectrum = np.abs(np.fft.rfft(s.position[:, 2]))
    assert np.fft.rfftfreq(len(s.time), 0.001)[np.argmax(spectrum)] == pytest.approx(0.5)
    np.testing.assert_array_equal(s.rpy, 0.0)
    # z down: the twist's linear part is the vertical velocity, amplitude 0.2 * 2 pi 0.5
    assert np.max(np.abs(s.twist[:, 2])) == pytest.approx(0.2 * np.pi, rel=1e-6)


@pytest.mark.parametrize(
    ("name", "dof", "peak"), [("heave-spectrum", 2, 0.3), ("roll-spectrum", 3, 8.0 * DEG)]
)
def test_spectrum_scenarios(name, dof, peak):
    m = paper_scenario(name)
    t = np.arange(0.0, 100.0 + 0.005, 0.01)
    q = m.coordinates(t)[0]
    assert np.max(np.abs(q[:, dof])) == pytest.approx(peak, rel=1e-12)
    others = [k for k in range(6) if k != dof]
    assert np.max(np.abs(q[:, others])) == 0.0
    f = m.omegas / (2.0 * np.pi)
    assert f.min() > 0.16 and f.max() < 0.4
    energy = m.amplitudes[dof] ** 2
    assert 0.2 < f[np.argmax(energy)] < 0.3  # JONSWAP peak at 0.25 Hz
    # exactly reproducible, and the seed matters
    np.testing.assert_array_equal(paper_scenario(name).coordinates(t)[0], q)
    other = paper_scenario(name, seed=99).coordinates(t)[0]
    assert not np.allclose(other, q)
    assert np.max(np.abs(other[:, dof])) == pytest.approx(peak, rel=1e-12)


def test_smooth_ramp_is_c2_and_starts_at_rest():
    r, rd, rdd = smooth_ramp(np.array([-1.0, 0.0, 1.0, 2.0, 3.0]), 2.0)
    np.testing.assert_allclose(r, [0, 0, 0.5, 1, 1])
    np.testing.assert_allclose(rd[[0, 1, 3, 4]], 0.0)
    np.testing.assert_allclose(rdd, [0, 0, 0, 0, 0], atol=1e-15)
    m = paper_scenario("heave-sine", ramp=3.0)
    at0 = m.state(0.0)
    assert at0.pose_ship_in_world.isIdentity()
    assert np.all(at0.twist_ship_in_ship.vector == 0.0)
    assert np.all(at0.acceleration_ship_in_ship.vector == 0.0)
    for t in (0.7, 2.2, 2.999):
        np.testing.assert_allclose(
            m.state(t).twist_ship_in_ship.vector, body_twist_fd(m, t), atol=TOL
        )
        np.testing.assert_allclose(
            m.state(t).acceleration_ship_in_ship.vector, body_acc_fd(m, t), atol=TOL
        )
    # after the ramp it is the scenario itself
    ref = paper_scenario("heave-sine")
    assert m.state(3.5).pose_ship_in_world.isApprox(ref.state(3.5).pose_ship_in_world, 1e-14)


def test_rest_motion():
    state = RestMotion().state(12.0)
    assert state.pose_ship_in_world.isIdentity()
    assert motion_from_spec({"type": "rest"}).state(1.0).pose_ship_in_world.isIdentity()


SPECS = [
    {"type": "scenario", "name": "roll-sine"},
    {"type": "scenario", "name": "heave-spectrum", "ramp": "2 s", "centre": [0, 0, "2 m"]},
    {"type": "sine", "dof": "roll", "amplitude": "8 deg", "frequency": "0.1 Hz"},
    {
        "type": "sine",
        "components": [
            {"dof": "heave", "amplitude": "20 cm", "frequency": "0.5 Hz"},
            {"dof": "pitch", "amplitude": "2 deg", "frequency": "0.2 Hz", "phase": "90 deg"},
        ],
    },
    {
        "type": "irregular",
        "spectrum": {"type": "jonswap", "hs": "2 m", "tp": "8 s"},
        "rao": {
            "type": "closed-form",
            "length": "80 m",
            "beam": "18 m",
            "draft": "6 m",
            "block_coefficient": 0.65,
            "gm": "2 m",
            "point": [0, 0, -5],
        },
        "heading": "150 deg",
        "seed": 3,
        "components": 50,
    },
    {
        "type": "irregular",
        "spectrum": {"type": "pierson-moskowitz", "hs": 1.0, "tp": 6.0},
        "rao": {"type": "elevation"},
    },
    {"type": "rest", "ramp": 1.0},
]


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s["type"])
def test_spec_round_trip(spec, tmp_path):
    m = motion_from_spec(spec)
    again = motion_from_spec(m.to_spec())
    assert again.to_spec() == m.to_spec()
    assert m.spec == m.to_spec()
    t = np.linspace(0.0, 30.0, 17)
    np.testing.assert_array_equal(again.sample(t).twist, m.sample(t).twist)
    # through TOML too
    path = tmp_path / "motion.toml"
    path.write_text(tomli_w.dumps({"ship_motion": m.to_spec()}))
    np.testing.assert_array_equal(motion_from_toml(path).sample(t).position, m.sample(t).position)


def test_spec_units():
    m = motion_from_spec(
        {"type": "sine", "dof": "roll", "amplitude": "8 deg", "frequency": "0.1 Hz"}
    )
    ref = PaperScenario("roll-sine")
    t = np.linspace(0.0, 20.0, 9)
    np.testing.assert_allclose(m.sample(t).rpy, ref.sample(t).rpy, atol=1e-15)


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ({"type": "wobble"}, ["type", "'wobble'", "scenario"]),
        ({"name": "roll-sine"}, ["type", "missing"]),
        ({"type": "scenario", "name": "roll"}, ["name", "roll-sine"]),
        ({"type": "scenario", "name": "roll-sine", "seed": 3}, ["seed"]),
        ({"type": "scenario", "name": "roll-sine", "colour": 1}, ["colour", "allowed"]),
        (
            {"type": "sine", "dof": "roll", "amplitude": "8 m", "frequency": 0.1},
            ["amplitude", "rad"],
        ),
        ({"type": "sine", "dof": "twist", "amplitude": 1, "frequency": 0.1}, ["dof", "heave"]),
        ({"type": "sine", "dof": "roll", "amplitude": 1}, ["frequency", "missing"]),
        (
            {"type": "sine", "dof": "x", "amplitude": 1, "frequency": 1, "ramp": -1},
            ["ramp", ">= 0"],
        ),
        (
            {"type": "sine", "dof": "x", "amplitude": 1, "frequency": 1, "centre": [1, 2]},
            ["centre"],
        ),
        ({"type": "irregular", "rao": {"type": "elevation"}}, ["spectrum", "missing"]),
        (
            {
                "type": "irregular",
                "spectrum": {"type": "jonswap", "hs": 1, "tp": 5},
                "rao": {"type": "strip"},
            },
            ["rao.type", "mss"],
        ),
        (
            {
                "type": "irregular",
                "spectrum": {"type": "jonswap", "hs": "1 s", "tp": 5},
                "rao": {"type": "elevation"},
            },
            ["spectrum.hs"],
        ),
        (
            {
                "type": "irregular",
                "spectrum": {"type": "jonswap", "hs": 1, "tp": 5, "gamma": 0.5},
                "rao": {"type": "elevation"},
            },
            ["gamma"],
        ),
        (
            {
                "type": "irregular",
                "spectrum": {"type": "jonswap", "hs": 1, "tp": 5},
                "rao": {"type": "closed-form", "length": 80},
            },
            ["rao.beam", "missing"],
        ),
        ({"type": "recorded"}, ["path", "missing"]),
        ("roll-sine", ["expected a table"]),
    ],
)
def test_bad_specs_name_the_key(spec, words):
    with pytest.raises(ShipMotionError) as info:
        motion_from_spec(spec)
    for word in words:
        assert word in str(info.value)


def test_bad_times():
    with pytest.raises(ShipMotionError):
        paper_scenario("roll-sine").sample([0.0, np.nan])


@settings(max_examples=25, deadline=None)
@given(
    amplitudes=st.lists(st.floats(-0.6, 0.6), min_size=6, max_size=6),
    frequencies=st.lists(st.floats(0.02, 0.6), min_size=6, max_size=6),
    phases=st.lists(st.floats(-3.2, 3.2), min_size=6, max_size=6),
    centre=st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3),
    t=st.floats(0.0, 50.0),
)
def test_any_sine_motion_is_consistent(amplitudes, frequencies, phases, centre, t):
    comps = [
        SineComponent(d, a, f, p)
        for d, a, f, p in zip(
            ("x", "y", "z", "roll", "pitch", "yaw"), amplitudes, frequencies, phases, strict=True
        )
    ]
    motion = SineMotion(comps, centre=centre)
    state = motion.state(t)
    scale = 1.0 + np.linalg.norm(centre)
    np.testing.assert_allclose(
        state.twist_ship_in_ship.vector, body_twist_fd(motion, t), atol=TOL * scale
    )
    np.testing.assert_allclose(
        state.acceleration_ship_in_ship.vector, body_acc_fd(motion, t), atol=TOL * scale
    )


def test_the_compiled_ship_state_matches_its_numpy_and_pinocchio_twin():
    """``state_from_coordinates`` (compiled) against ``state_from_coordinates_reference``
    (NumPy, ``pin.rpy.rpyToMatrix``) and the vectorised ``coordinates_to_samples``, on random
    coordinates, rates and centres of order 1: the same formulas, so the same numbers to
    rounding (1e-13: a few dozen products of order 1 each); a non-finite coordinate is named."""
    from stewart_pin.errors import NonFiniteError
    from stewart_pin.ship.motion import (
        coordinates_to_samples,
        state_from_coordinates,
        state_from_coordinates_reference,
    )

    rng = np.random.default_rng(4)
    for _ in range(200):
        q, qd, qdd = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
        centre = rng.normal(size=3) * 5.0
        got = state_from_coordinates(q, qd, qdd, centre)
        expected = state_from_coordinates_reference(q, qd, qdd, centre)
        block = coordinates_to_samples(np.zeros(1), q, qd, qdd, centre)
        for want in (expected, block.state(0)):
            np.testing.assert_allclose(
                got.pose_ship_in_world.homogeneous, want.pose_ship_in_world.homogeneous,
                rtol=0, atol=1e-13 * 5.0,
            )  # fmt: skip
            for name in ("twist_ship_in_ship", "acceleration_ship_in_ship"):
                np.testing.assert_allclose(
                    getattr(got, name).vector, getattr(want, name).vector, rtol=0, atol=1e-12
                )
    q[4] = np.nan
    with pytest.raises(NonFiniteError):
        state_from_coordinates(q, qd, qdd)
