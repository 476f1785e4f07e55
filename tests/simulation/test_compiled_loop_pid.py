"""The PID family in the compiled loop (:func:`controllers._pid_kernels.pid_interval`) against
the general composition one sample at a time (``Simulator(block_ahead=False)``): the same
arithmetic in the same order (:mod:`controllers._pid_kernels`), so the series, the events, the
controller's state and its last sample's signals must be equal bit for bit; no tolerance."""

from __future__ import annotations

import numpy as np
import pytest
from stewart_helpers import assert_same_controller, assert_same_series, stopped_and_resumed

from controllers import PIDController
from controllers._pid_kernels import flow_factor
from stewart_pin.hydraulics.design_model import DesignModel
from stewart_pin.runner import build_controller, build_simulator
from stewart_pin.simulation import Simulator, load_results, paper_run_spec

_MRU = {"preset": "mru-high-grade", "seed": 3}
_BEYOND = {"type": "sine", "dof": "roll", "amplitude": 0.3, "frequency": 0.25}


def _spec(controller: str, duration: float, **changes):
    spec = paper_run_spec("roll-sine", controller, duration)
    return spec.replace(transient=min(1.5, duration / 2), output_rate=250.0, **changes)


def _reference(spec, ahead: bool) -> Simulator:
    """The general composition one step at a time; ``ahead``: on the same sensor readings and
    estimates computed a block ahead (the controller offers no compiled law, the protocol's
    None), else one sample at a time (``block_ahead=False``)."""
    controller = build_controller(spec)
    if ahead:
        controller.compiled_law = lambda dt: None
    return Simulator(spec, controller, block_ahead=ahead)


def _assert_same(fast_sim, fast, full_sim, full):
    assert_same_series(fast, full)
    assert_same_controller(fast_sim, full_sim)


@pytest.mark.parametrize("controller", ["pid", "pid-ff"])
@pytest.mark.parametrize(
    "case, changes, expected",
    [
        ("ideal sensor", {}, None),
        ("MRU and Kalman", {"sensor": _MRU}, None),
        # the supervisor reduces and changes the reference (from its plan)
        ("supervisor reduced", {"ship_motion": _BEYOND}, "reference_beyond_stroke"),
        ("valve fault", {"faults": ({"type": "valve_stuck", "time": 0.5, "leg": 2},)},
         "fault_injected"),
    ],
)  # fmt: skip
def test_the_pid_family_in_the_compiled_loop_equals_the_general_composition_bit_for_bit(
    controller, case, changes, expected
):
    duration = 2.5 if case == "supervisor reduced" else 1.2
    spec = _spec(controller, duration, **changes)
    fast_sim = Simulator(spec, build_controller(spec))
    fast = fast_sim.run()
    full_sim = _reference(spec, "sensor" in changes)
    full = full_sim.run()
    _assert_same(fast_sim, fast, full_sim, full)
    kinds = {event["kind"] for event in full.events}
    assert (expected in kinds) if expected else not kinds, kinds
    steps = int(round(duration / spec.step))
    assert full_sim.compiled_steps == 0
    # all but the first sample and, with the plain PID's lag, the 16 samples after the
    # metrics' start (0.6 s) where the supervisor's quiet check hands them back (reduced: the
    # supervisor's plan, tests/simulation/test_compiled_supervisor.py, but its report)
    assert fast_sim.compiled_steps >= steps - 20, fast_sim.compiled_steps


_HEAVE = {"type": "sine", "dof": "heave", "amplitude": 0.33, "frequency": 0.4}


def _with(spec, gains=None, observer=None):
    controller = dict(spec.controller)
    if gains:
        controller["gains"] = {**controller.get("gains", {}), **gains}
    if observer:
        controller["observer"] = {**controller.get("observer", {}), **observer}
    return spec.replace(controller=controller)


def _integral_at_limit(sim, result):
    gains = sim.controller.gains
    limit = gains.anti_windup_current / gains.ki
    return np.isclose(np.abs(sim.controller.get_state()["integral"]), limit, rtol=0, atol=0).any()


def _saturated(sim, result):
    return np.abs(result.series["currents"]).max() == sim.controller.rated_current


def _guard_cut(sim, result):
    return any(event["kind"] == "end_stop_guard" for event in result.events)


def _always(sim, result):
    return True


# (spec changes, controller gains, observer settings, a check that the branch was taken, the
# least number of compiled steps of 1000)
_BRANCHES = {
    # |z| held at the anti-windup limit (the clamp's min/max)
    "integral at its anti-windup limit": ({}, {"anti_windup_current": 0.02}, None,
                                          _integral_at_limit, 900),
    # no integral term: its limit is infinite
    "no integral term": ({}, {"ki": 0.0}, None, _always, 900),
    # the command at the rated current (the supervisor's tracking timer hands samples back)
    "saturated command": ({}, {"kp": 400.0, "kd": 5.0}, None, _saturated, 300),
    # the end-stop guard cuts a compiled sample: its state restored, the sample given back
    "guard cut": ({"ship_motion": _HEAVE, "supervisor": {"guard_margin": 0.06}}, None, None,
                  _guard_cut, 400),
    "observer without reference feedforward": ({}, None, {"reference_feedforward": False},
                                               _always, 900),
    "no supervisor, a valve drift and a sensor dropout": (
        {"supervisor": {"enabled": False},
         "faults": ({"type": "valve_drift", "time": 0.2, "leg": 3, "rate": 1.0, "limit": 0.2},
                    {"type": "sensor_dropout", "time": 0.5, "duration": 0.02})},
        None, None, _always, 950),
    "sensor freeze and NaN": (
        {"faults": ({"type": "sensor_freeze", "time": 0.3, "duration": 0.03},
                    {"type": "sensor_nan", "time": 0.6, "duration": 0.02})},
        None, None, _always, 500),
    # two plant steps per controller sample
    "0.5 ms step": ({"step": 0.0005}, None, None, _always, 1900),
}  # fmt: skip


@pytest.mark.parametrize("controller", ["pid", "pid-ff"])
@pytest.mark.parametrize("case", list(_BRANCHES))
def test_each_branch_of_the_pid_sample_runs_compiled_as_in_the_general_composition(
    controller, case
):
    """Each branch of :func:`~controllers._pid_kernels.pid_sample` and of the loop around it,
    with a check that the run took it and a floor on the compiled steps (1 s of roll)."""
    changes, gains, observer, taken, least = _BRANCHES[case]
    spec = _with(_spec(controller, 1.0, **changes), gains, observer)
    fast_sim = Simulator(spec, build_controller(spec))
    fast = fast_sim.run()
    full_sim = _reference(spec, False)
    full = full_sim.run()
    _assert_same(fast_sim, fast, full_sim, full)
    assert list(fast_sim.controller.signals()) == list(full_sim.controller.signals())
    assert taken(full_sim, full), case
    assert fast_sim.compiled_steps >= least, fast_sim.compiled_steps


def test_the_feedforward_on_the_measured_load_pressure_runs_compiled_bit_for_bit():
    """``feedforward_pressure = "measured"``: the feedforward's f(p_L) at the sample's own
    load pressure (no low-pass state), the other branch of the kernel."""
    spec = _spec("pid-ff", 1.2)
    gains = {**spec.controller.get("gains", {}), "feedforward_pressure": "measured"}
    spec = spec.replace(controller={**spec.controller, "gains": gains})
    fast_sim = Simulator(spec, build_controller(spec))
    assert fast_sim.controller.gains.feedforward_pressure == "measured"
    fast = fast_sim.run()
    full_sim = _reference(spec, False)
    _assert_same(fast_sim, fast, full_sim, full_sim.run())
    assert fast_sim.compiled_steps >= 1180


def test_a_pid_run_resumed_from_a_checkpoint_of_the_compiled_loop_equals_the_whole_run(tmp_path):
    """A PID-FF run stopped at 2.5 s and resumed from its 2 s checkpoint (written from the
    state the compiled loop left: the integral, the low-passed load pressure, the observer)
    gives the whole run's series bit for bit."""
    spec = _spec("pid-ff", 3.0, checkpoint_interval=2.0)
    whole = build_simulator(spec).run(tmp_path / "whole")

    simulator, resumed = stopped_and_resumed(spec, tmp_path / "cut", 2.5)
    assert resumed.status == "complete"
    assert simulator.compiled_steps > 900  # (the resumed second ran in the compiled loop)
    on_disk = load_results(tmp_path / "cut")
    for name, values in whole.series.items():
        np.testing.assert_array_equal(resumed.series[name], values, err_msg=name)
        np.testing.assert_array_equal(on_disk.series[name], values, err_msg=name)


class _Doubled(PIDController):
    def _control(self, measurement, reference, dt, lengths, velocity, load_pressure):
        return 2.0 * super()._control(measurement, reference, dt, lengths, velocity, load_pressure)


class _Halved(PIDController):
    def step(self, measurement, reference, dt):
        return 0.5 * super().step(measurement, reference, dt)


class _Faster(PIDController):
    def _filtered_pressure(self, load_pressure, dt):
        return super()._filtered_pressure(load_pressure, 10.0 * dt)


def _instance_override(controller):
    law = controller._control
    controller._control = lambda *args: 2.0 * law(*args)
    return controller


@pytest.mark.parametrize(
    "name, make",
    [
        ("a subclass's _control", lambda plain: _Doubled(
            plain.gains, feedforward=True, design=plain.design, observer=plain.observer_params)),
        ("a subclass's step", lambda plain: _Halved(
            plain.gains, feedforward=True, design=plain.design, observer=plain.observer_params)),
        ("a subclass's load-pressure filter", lambda plain: _Faster(
            plain.gains, feedforward=True, design=plain.design, observer=plain.observer_params)),
        ("an instance's _control", _instance_override),
    ],
)  # fmt: skip
def test_a_pid_that_changes_its_law_is_stepped_from_python(name, make):
    """A subclass or an instance that changes a method of the law offers no compiled law, so
    the compiled kernel never runs in its place: its own law is what acts."""
    spec = _spec("pid-ff", 0.4)
    changed = make(build_controller(spec))
    simulator = Simulator(spec, changed)
    result = simulator.run()
    assert simulator.compiled_steps == 0, name
    reference = Simulator(spec, build_controller(spec)).run()
    assert not np.array_equal(result.series["currents"], reference.series["currents"]), name


def test_the_compiled_flow_factor_is_the_controllers_on_both_branches_and_at_the_floor():
    """:func:`flow_factor` against :meth:`BaseController.flow_factor` (NumPy) over load
    pressures from -P_s to P_s (past the branches' zeros, so the floor acts) and both signs of
    the flow: equal bit for bit (the same operations)."""
    design = DesignModel()
    controller = PIDController(design=design)
    rng = np.random.default_rng(5)
    load = rng.uniform(-1.0, 1.0, 4000) * design.supply_pressure
    flow = rng.normal(size=4000)
    flow[:10] = 0.0  # (zero flow takes the extending branch)
    expected = controller.flow_factor(load, flow)
    ratio = design.return_pressure / design.supply_pressure
    got = np.array([
        flow_factor(p, q, design.supply_pressure, ratio, float(design.area_ratio),
                    design.min_flow_factor)
        for p, q in zip(load, flow, strict=True)
    ])  # fmt: skip
    np.testing.assert_array_equal(got, expected)
    assert (expected == design.min_flow_factor).sum() > 100  # the floor was reached
