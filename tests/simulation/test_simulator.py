"""Closed-loop simulation (issue 7): bounded runs, physical limits, step halving, results I/O."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.errors import ParameterError, ResultsError, SimulationDivergedError
from stewart_pin.hydraulics import HydraulicParams, HydraulicPlant
from stewart_pin.kinematics import inverse_kinematics
from stewart_pin.runner import build_controller
from stewart_pin.simulation import (
    PAPER_SCENARIOS,
    RunSpec,
    Simulator,
    ValvesClosed,
    load_results,
    paper_run_spec,
)
from stewart_pin.states import rotation_from_rpy


def _short(scenario: str, controller: str, duration: float = 3.0, **changes) -> RunSpec:
    spec = paper_run_spec(scenario, controller, duration)
    return spec.replace(transient=min(1.5, duration / 2), output_rate=250.0, **changes)


@pytest.mark.parametrize("controller", ["pid", "pid-ff", "adaptive-robust"])
@pytest.mark.parametrize("scenario", PAPER_SCENARIOS)
def test_short_closed_loop_runs_are_bounded(scenario, controller):
    spec = _short(scenario, controller)
    result = Simulator(spec, build_controller(spec)).run()
    series, metrics = result.series, result.metrics
    assert result.status == "complete"
    for name, values in series.items():
        assert np.all(np.isfinite(values)), name
    # loop closure: the tree is rebuilt from the pose, Pinocchio's residual stays at rounding
    assert metrics.max_loop_residual_m < 1e-9
    # pressures physical, legs inside their stroke
    pressures = series["pressures"]
    assert pressures.min() >= 0.0 and pressures.max() <= 28e6
    assert series["leg_lengths"].min() > 1.35 and series["leg_lengths"].max() < 1.95
    # the payload moves far less than the ship would move it (what is compensated): the
    # largest residual translation and rotation against the largest the ship imposes
    ship = metrics.ship_motion_amplitude
    residual = metrics.residual_amplitude
    for group in (("X", "Y", "Z"), ("Rx", "Ry", "Rz")):
        ship_max = max(ship[d] for d in group)
        if ship_max > 1e-3:
            assert max(residual[d] for d in group) < 0.25 * ship_max, (group, residual, ship)


def test_locked_legs_follow_the_ship_exactly():
    """Controller off, legs locked: the residual motion is the ship motion at the platform."""
    spec = _short("roll-sine", "pid", duration=2.0)
    result = Simulator(spec, ValvesClosed(), lock_legs=True).run()
    residual, ship = result.series["residual"], result.series["ship_at_platform"]
    assert np.abs(ship).max() > 0.1
    np.testing.assert_allclose(residual, ship, atol=1e-12)


def test_valves_closed_without_leakage_follow_the_ship():
    """Controller off, legs held by trapped oil: the platform moves with the ship.

    The oil columns are springs (8.4e6 N/m per leg along it): at 8 deg of roll gravity pushes
    the 21 t payload sideways with 29 kN, which the steep legs resist with a lateral stiffness
    near 1e7 N/m: about 3 mm of sway, plus the 7 Hz ringing the start excites, against a ship
    motion at the platform of 160 mm in Y. Bound: 5 mm and 0.2 deg.
    """
    hydraulics = HydraulicParams().replace(internal_leakage=0.0, external_leakage=0.0)
    # the ship starts at rest (a 1 s ramp), so the platform starts at rest on it too
    ship_motion = {"type": "scenario", "name": "roll-sine", "ramp": 1.0}
    spec = _short("roll-sine", "pid", duration=4.0, hydraulics=hydraulics, ship_motion=ship_motion)
    result = Simulator(spec, ValvesClosed()).run()
    residual, ship = result.series["residual"], result.series["ship_at_platform"]
    assert np.abs(ship[:, 1]).max() > 0.1  # the ship really moves the platform (Y, m)
    np.testing.assert_allclose(residual[:, :3], ship[:, :3], atol=5e-3)
    np.testing.assert_allclose(residual[:, 3:], ship[:, 3:], atol=np.radians(0.2))
    assert np.abs(residual - ship).max() > 1e-5  # the oil really is compliant


@pytest.mark.parametrize("controller", ["pid", "adaptive-robust"])
def test_still_ship_keeps_the_platform_at_rest(controller):
    # a perfect controller: its model carries the plant's payload (no 16 t / 21 t mismatch)
    spec = _short("roll-sine", controller, duration=2.0, ship_motion={"type": "rest"})
    spec = spec.replace(model_payload=spec.plant_payload)
    result = Simulator(spec, build_controller(spec)).run()
    # Started in equilibrium, with a perfect reference and nothing moving, it stays put. Bound
    # 10 um and 1e-5 rad: what is left is the gap between the controller's hydraulic design
    # model (Eq. 7, one equivalent leakage) and the plant (two leakages, spool lag), which the
    # controller's integral action / disturbance estimate removes over its first second.
    assert np.abs(result.series["residual"][:, :3]).max() < 1e-5
    assert np.abs(result.series["residual"][:, 3:]).max() < 1e-5


def test_halving_the_step_changes_the_result_little():
    """Bound: 1 um on residuals of ~10 mm (measured 0.2-0.3 um from the default 1 ms to
    0.5 ms; the mechanism terms every 2 ms in both)."""
    base = _short("roll-sine", "pid", duration=3.0)
    assert base.step == 1e-3 and base.mechanism_steps == 2  # the defaults
    coarse = Simulator(base, build_controller(base)).run()
    fine = Simulator(base.replace(step=5e-4), build_controller(base)).run()
    difference = np.abs(coarse.series["residual"] - fine.series["residual"]).max(axis=0)
    assert difference[:3].max() < 1e-6
    assert difference[3:].max() < 1e-6
    assert np.abs(fine.series["residual"]).max() > 1e-3  # the residual itself is not tiny


def test_the_mechanism_interval_converges_at_second_order():
    """The default 2 ms interval against the terms at every 1 ms step: below 1 um (measured
    0.2-0.4 um over 3-12 s, the size of the step-halving change); 4 ms is about 4x further
    off (linear extrapolation: second order)."""
    base = _short("roll-sine", "pid", duration=3.0)
    runs = {
        steps: Simulator(spec, build_controller(spec)).run().series["residual"]
        for steps in (1, 2, 4)
        for spec in [base.replace(mechanism_steps=steps)]
    }
    near = np.abs(runs[2] - runs[1]).max()
    far = np.abs(runs[4] - runs[1]).max()
    assert 1e-9 < near < 1e-6
    assert far > 2.5 * near


def test_results_directory_round_trips(tmp_path):
    spec = _short("heave-sine", "pid", duration=1.5)
    result = Simulator(spec, build_controller(spec)).run(tmp_path / "run")
    loaded = load_results(tmp_path / "run")
    assert loaded.complete
    for name, values in result.series.items():
        np.testing.assert_array_equal(loaded.series[name], values)
    assert loaded.metrics["residual_amplitude"] == pytest.approx(result.metrics.residual_amplitude)
    assert RunSpec.from_toml(tmp_path / "run" / "run.toml") == spec
    assert not list((tmp_path / "run").glob(".*partial"))


def test_interrupted_run_leaves_a_marked_partial_directory(tmp_path):
    spec = _short("roll-sine", "pid", duration=2.0)

    def interrupt(time):
        if time >= 0.5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        Simulator(spec, build_controller(spec)).run(tmp_path / "run", progress=interrupt)
    loaded = load_results(tmp_path / "run")
    assert loaded.status["status"] == "partial"
    assert "interrupted" in loaded.status["reason"]
    assert 0.4 < loaded.series["time"][-1] < 0.6
    with pytest.raises(ResultsError, match="partial"):
        load_results(tmp_path / "run", allow_partial=False)


class _BrokenController(ValvesClosed):
    def step(self, measurement, reference, dt):
        return np.full(6, np.nan) if measurement.time > 0.2 else np.zeros(6)


def test_divergence_is_reported_with_time_and_kept_on_disk(tmp_path):
    spec = _short("roll-sine", "pid", duration=1.0)
    with pytest.raises(SimulationDivergedError) as info:
        Simulator(spec, _BrokenController()).run(tmp_path / "run")
    assert 0.2 <= info.value.time <= 0.21
    loaded = load_results(tmp_path / "run")
    assert loaded.status["status"] == "partial"


def test_a_dead_run_is_refused(tmp_path):
    from stewart_pin.simulation.results import ResultsWriter

    writer = ResultsWriter(tmp_path / "run", "name = 'x'\n")
    writer.abandon()  # as if the process had been killed
    with pytest.raises(ResultsError, match="did not finish"):
        load_results(tmp_path / "run")


def test_run_spec_round_trip_and_errors(tmp_path):
    spec = paper_run_spec("heave-spectrum", "pid-ff", 12.0)
    path = tmp_path / "spec.toml"
    path.write_text(spec.to_toml_string())
    assert RunSpec.from_toml(path) == spec
    with pytest.raises(ParameterError, match="unknown key"):
        RunSpec.from_dict({"durration": 3.0})
    with pytest.raises(ParameterError, match="duration"):
        RunSpec.from_dict({"duration": -1.0})
    with pytest.raises(ParameterError, match="plant_payload.mass"):
        RunSpec.from_dict({"plant_payload": {"mass": -3.0}})
    for bad in (0, 1.5, True, 1001):
        with pytest.raises(ParameterError, match="mechanism_steps"):
            RunSpec.from_dict({"mechanism_steps": bad})
    # any step keeps a valid default (the interval follows the step)
    assert RunSpec.from_dict({"step": 0.002}).mechanism_steps == 2


class _MotionTurningNaN:
    """A ship motion that holds NaN from ``t_bad`` on (a broken source)."""

    def __init__(self, motion, t_bad: float) -> None:
        self.motion, self.t_bad = motion, t_bad

    def state(self, t):
        return self.motion.state(t)

    def sample(self, times):
        block = self.motion.sample(times)
        block.twist[np.asarray(times) >= self.t_bad] = np.nan
        return block

    def sample_steps(self, first, count, step):  # (the loop's blocks: ShipMotion's grid)
        block = self.motion.sample_steps(first, count, step)
        block.twist[block.time >= self.t_bad] = np.nan
        return block


@pytest.mark.parametrize("controller", ["pid", "adaptive-robust"])  # (the compiled loop's too)
@pytest.mark.parametrize("sensor", [{}, {"sample_rate": 200.0, "position_noise": 1e-3}])
def test_a_non_finite_ship_motion_stops_the_run_at_that_sample(tmp_path, sensor, controller):
    from stewart_pin.simulation import load_results

    spec = _short("roll-sine", controller, duration=1.0, sensor=sensor)
    sim = Simulator(spec, build_controller(spec))
    sim.motion = _MotionTurningNaN(sim.motion, 0.5)
    with pytest.raises(SimulationDivergedError, match="non-finite value"):
        sim.run(tmp_path / "run")
    loaded = load_results(tmp_path / "run")
    assert loaded.status["status"] == "partial"
    # every sample before the bad one was kept (250 Hz output: t = 0, 4 ms, ..., 496 ms)
    assert loaded.series["time"][-1] == pytest.approx(0.496)
    assert np.isfinite(loaded.series["residual"]).all()


@pytest.mark.parametrize(
    "controller, motion, expected",
    [
        ("adaptive-robust", None, None),  # quiet all along
        ("weak-pid", None, "tracking_error"),  # 50 mm behind: hold, then park
        (
            "adaptive-robust",
            {"type": "sine", "dof": "roll", "amplitude": 0.3, "frequency": 0.25},
            "reference_beyond_stroke",
        ),
    ],
)
def test_the_supervisors_one_check_path_changes_nothing(controller, motion, expected):
    """The supervisor's quiet-sample shortcut and the references computed a block ahead
    against the full path (one reference per sample), bit for bit, on runs where the supervisor
    stays quiet and where it reports and changes mode."""
    spec = _short("roll-sine", controller.removeprefix("weak-"), duration=4.0)
    if controller == "weak-pid":
        spec = spec.replace(controller={"name": "pid", "gains": {"kp": 2.0, "ki": 0.0}})
    if motion is not None:
        spec = spec.replace(ship_motion=motion)
    runs = []
    for shortcuts in (True, False):
        simulator = Simulator(spec, build_controller(spec), block_ahead=shortcuts)
        runs.append(simulator.run())
    fast, full = runs
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    kinds = {event["kind"] for event in full.events}
    assert (expected in kinds) if expected else not kinds


_MRU_HIGH = {"preset": "mru-high-grade", "seed": 3}


@pytest.mark.parametrize(
    "case, sensor, faults, expected",
    [
        # an MRU and the Kalman estimator: the supervisor stays quiet
        ("sensor", _MRU_HIGH, (), None),
        # a roll beyond the stroke: the supervisor reports, reduces and changes the reference
        # (the one-check path must refuse those samples)
        ("beyond the stroke", _MRU_HIGH, (), "reference_beyond_stroke"),
        # a fault that leaves the sensor alone: the readings still computed ahead
        ("valve fault", _MRU_HIGH, ({"type": "valve_stuck", "time": 1.0, "leg": 2},),
         "fault_injected"),
        # a sensor fault: the readings through the fault ahead (the held reading and its
        # stamp into the estimator's block; the supervisor goes to hold on the stale one)
        ("sensor fault", _MRU_HIGH, ({"type": "sensor_dropout", "time": 1.0, "duration": 0.2},),
         "sensor_fault"),
    ],
)  # fmt: skip
def test_the_block_ahead_readings_equal_the_sample_by_sample_path(case, sensor, faults, expected):
    """With a real sensor (the MRU, its estimator) the readings, estimates and references
    computed a block ahead, and the supervisor's one-check path, give the series and events of
    the general composition one sample at a time. The block's estimates come from the
    compiled Kalman filter (``readings_block``), the general path's from its NumPy
    ``reading``: the same steps in another summation order, estimates equal to about 1e-15
    relative (tests/estimation/test_kalman_block.py); through the closed loop 2.5 s later
    (the adaptive robust law, a stuck valve) they differed by at most 1.3e-9 of each series'
    largest value (5 pm of residual, 6e-9 mA). Bound: 1e-7 of each column's largest value,
    events equal; the loop-closure residual (rounding itself, 1e-15 m) to 1e-12 m; the same
    with a sensor fault (its readings through the fault ahead, the estimator's block given
    them)."""
    spec = _short("roll-sine", "adaptive-robust", duration=2.5, sensor=sensor, faults=faults)
    if case == "beyond the stroke":
        spec = spec.replace(ship_motion={"type": "sine", "dof": "roll", "amplitude": 0.3,
                                         "frequency": 0.25})  # fmt: skip
    runs = [
        Simulator(spec, build_controller(spec), block_ahead=ahead).run() for ahead in (True, False)
    ]
    fast, full = runs
    for name, values in full.series.items():
        if name == "loop_residual":
            np.testing.assert_allclose(fast.series[name], values, rtol=0, atol=1e-12)
        else:
            scale = np.abs(values).max(axis=0)
            assert np.all(np.abs(fast.series[name] - values) <= 1e-7 * scale), name
    assert fast.events == full.events
    kinds = {event["kind"] for event in full.events}
    assert (expected in kinds) if expected else not kinds, kinds


_UM_UDEG = np.array([1e6, 1e6, 1e6, 180e6 / np.pi, 180e6 / np.pi, 180e6 / np.pi])


@pytest.mark.parametrize("sensor", [{}, _MRU_HIGH], ids=["perfect sensor", "MRU and Kalman"])
def test_the_adaptive_controllers_model_term_knots_move_the_residual_little(sensor):
    """The adaptive robust controller's model terms every 5 samples (the default), extrapolated
    in between, against Pinocchio's at every sample: ``benchmarks/bench_accuracy.py`` measures
    at most 0.1 um and 12 udeg of residual change on 12 s of roll-sine (the step halved: 0.12
    um, 35 udeg) and 0.04 um, 10 udeg on the MSS head sea with the MRU (the ship's acceleration
    enters the coupling exactly at every sample; held instead, 7 um). Bound: 0.3 um, 40 udeg
    on 3 s of roll (the start-up transient, where the terms move fastest, included)."""
    spec = _short("roll-sine", "adaptive-robust", duration=3.0, sensor=sensor)
    runs = []
    for every in (1, 5):
        changed = spec.replace(controller={**spec.controller, "model_terms_every": every})
        runs.append(Simulator(changed, build_controller(changed)).run().series["residual"])
    change = np.abs(runs[1] - runs[0]).max(axis=0) * _UM_UDEG
    assert change[:3].max() <= 0.3 and change[3:].max() <= 40.0, change
    assert change.max() > 0.0  # (the knots are in use: the arithmetic differs)


def test_each_output_sample_holds_the_legs_and_forces_of_its_own_pose_and_pressures():
    """The loop reuses its state and step buffers from step to step: every output sample must
    still hold its own values. The recorded leg lengths are the inverse kinematics of the
    recorded platform pose (to 1e-9 m: the pose is recorded as roll, pitch, yaw, whose round
    trip costs ~1e-15 rad, ~1e-15 m on 1.6 m legs), the recorded forces the actuator force of
    the recorded chamber pressures at the recorded leg lengths and rates (to 1e-6 of the
    largest: the NumPy plant against the compiled one, same formulas), and the recorded leg
    rates agree with the central differences of the lengths (to 5 % of the largest rate: the
    2 ms output interval on a 0.1 Hz roll)."""
    spec = _short("roll-sine", "adaptive-robust", duration=1.0).replace(output_rate=500.0)
    series = Simulator(spec, build_controller(spec)).run().series
    geometry = spec.platform.geometry
    pose, lengths = series["platform_pose_in_ship"], series["leg_lengths"]
    assert np.ptp(lengths, axis=0).min() > 1e-4  # the legs did move
    expected = np.array([
        inverse_kinematics(geometry, pin.SE3(rotation_from_rpy(*p[3:]), p[:3])).lengths
        for p in pose
    ])  # fmt: skip
    np.testing.assert_allclose(lengths, expected, rtol=0, atol=1e-9)
    plant = HydraulicPlant(spec.hydraulics)
    pressures = np.asarray(series["pressures"]).reshape(len(lengths), 12)
    rates, forces = series["leg_rates"], series["forces"]
    for k in range(len(lengths)):
        state = np.zeros(plant.n_state)
        state[:12] = pressures[k]
        force = plant.force(state, lengths[k] - spec.platform.legs.length_min, rates[k])
        np.testing.assert_allclose(forces[k], force, rtol=0, atol=1e-9 * np.abs(forces).max())
    dt = np.diff(series["time"])[0]
    central = (lengths[2:] - lengths[:-2]) / (2.0 * dt)
    np.testing.assert_allclose(rates[1:-1], central, rtol=0, atol=0.02 * np.abs(rates).max())
