"""The PID family in the compiled loop (:func:`controllers._pid_kernels.pid_interval`) against
the general composition one sample at a time (``Simulator(block_ahead=False)``): the same
arithmetic in the same order (:mod:`controllers._pid_kernels`), so the series, the events, the
controller's state and its last sample's signals must be equal bit for bit; no tolerance."""

from __future__ import annotations

import numpy as np
import pytest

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
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events
    fast_state, full_state = fast_sim.controller.get_state(), full_sim.controller.get_state()
    assert fast_state.keys() == full_state.keys()
    for name, value in full_state.items():
        np.testing.assert_array_equal(fast_state[name], value, err_msg=name)
    fast_signals, full_signals = fast_sim.controller.signals(), full_sim.controller.signals()
    assert fast_signals.keys() == full_signals.keys()
    for name, value in full_signals.items():
        np.testing.assert_array_equal(fast_signals[name], value, err_msg=name)


@pytest.mark.parametrize("controller", ["pid", "pid-ff"])
@pytest.mark.parametrize(
    "case, changes, expected",
    [
        ("ideal sensor", {}, None),
        ("MRU and Kalman", {"sensor": _MRU}, None),
        # the supervisor reduces and changes the reference: those samples are given back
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
    if case == "supervisor reduced":
        assert 0 < fast_sim.compiled_steps < steps - 100  # samples given back, loop resumed
    else:
        # all but the first sample and, with the plain PID's lag, the 16 samples after the
        # metrics' start (0.6 s) where the supervisor's quiet check hands them back
        assert fast_sim.compiled_steps >= steps - 20, fast_sim.compiled_steps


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

    def stop(t):
        if t >= 2.5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(tmp_path / "cut", progress=stop)
    simulator = build_simulator(spec)
    resumed = simulator.resume(tmp_path / "cut", keep_series=True)
    assert resumed.status == "complete"
    assert simulator.compiled_steps > 900  # (the resumed second ran in the compiled loop)
    on_disk = load_results(tmp_path / "cut")
    for name, values in whole.series.items():
        np.testing.assert_array_equal(resumed.series[name], values, err_msg=name)
        np.testing.assert_array_equal(on_disk.series[name], values, err_msg=name)


def test_a_pid_subclass_with_its_own_law_is_stepped_from_python():
    """A subclass that changes the law (here the feedback) offers no compiled law, so the
    compiled kernel never runs in its place: its own law is what acts."""

    class Doubled(PIDController):
        def _control(self, measurement, reference, dt, lengths, velocity, load_pressure):
            return 2.0 * super()._control(
                measurement, reference, dt, lengths, velocity, load_pressure
            )

    spec = _spec("pid", 0.4)
    plain = build_controller(spec)
    doubled = Doubled(plain.gains, design=plain.design, observer=plain.observer_params)
    simulator = Simulator(spec, doubled)
    result = simulator.run()
    assert simulator.compiled_steps == 0
    reference = Simulator(spec, build_controller(spec)).run()
    assert not np.array_equal(result.series["currents"], reference.series["currents"])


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
