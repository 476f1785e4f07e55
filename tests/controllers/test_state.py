"""get_state / set_state of every controller: a restored controller continues bit for bit, and
a malformed state is refused naming its field, before anything changes."""

from __future__ import annotations

import numpy as np
import pytest
from controller_harness import roll_ship

from controllers import AdaptiveRobustController, PIDController
from controllers.state import ControllerStateError
from stewart_pin.dynamics import StewartDynamics
from stewart_pin.errors import ControllerError
from stewart_pin.reference import Measurement, ReferenceGenerator

DT = 1e-3


@pytest.fixture(scope="module")
def nominal(paper_model):
    return StewartDynamics(paper_model)


@pytest.fixture(scope="module", params=["pid", "pid-ff", "adaptive-robust"])
def make_controller(request, nominal, design):
    if request.param == "adaptive-robust":
        return lambda: AdaptiveRobustController(nominal, design)
    return lambda: PIDController(feedforward=request.param == "pid-ff", design=design)


@pytest.fixture(scope="module")
def samples(paper_params):
    """60 (measurement, reference) pairs on a rolling ship, with leg errors and pressures that
    change every sample (so every integrator, filter and estimate moves)."""
    refgen = ReferenceGenerator(paper_params)
    out = []
    for k in range(60):
        t = k * DT
        ship = roll_ship(1.0 + t, np.deg2rad(8.0), 0.1)
        ref = refgen(ship)
        error = 1e-3 * np.sin(0.3 * k + np.arange(6))
        pressures = np.column_stack(
            [4e6 + 1e5 * np.cos(0.2 * k + np.arange(6)), 2e5 * np.ones(6)]
        )
        out.append((Measurement(t, ref.leg_lengths + error, pressures, ship), ref))
    return out


def _run(controller, pairs):
    outputs = []
    for measurement, reference in pairs:
        outputs.append(controller.step(measurement, reference, DT))
        outputs.extend(v for _, v in sorted(controller.signals().items()))
    return outputs


def _same_bits(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(np.asarray(x), np.asarray(y))


@pytest.mark.parametrize("saved_after", [0, 1, 25])
def test_a_restored_controller_continues_bit_for_bit(make_controller, samples, saved_after):
    first = make_controller()
    first.reset(samples[0][0])
    _run(first, samples[:saved_after])
    state = first.get_state()
    expected = _run(first, samples[saved_after:])
    second = make_controller()
    second.reset()  # a fresh controller, in another state than the saved one
    _run(second, samples[:3])
    second.set_state(state)
    _same_bits(_run(second, samples[saved_after:]), expected)


def test_state_is_named_plain_arrays_and_copies(make_controller, samples):
    controller = make_controller()
    controller.reset(samples[0][0])
    _run(controller, samples[:5])
    state = controller.get_state()
    assert set(state) == set(controller.state_schema())
    for name, value in state.items():
        assert isinstance(value, np.ndarray), name
        assert value.dtype in (np.float64, np.bool_, np.int64), name
    before = {k: v.copy() for k, v in state.items()}
    _run(controller, samples[5:8])
    for name in state:  # stepping on does not write into an array already handed out
        assert np.array_equal(state[name], before[name]), name


def _corruptions(state):
    name = "integral"
    yield "missing", name, {k: v for k, v in state.items() if k != name}
    yield "unknown", "surplus", {**state, "surplus": np.zeros(6)}
    yield "shape", name, {**state, name: np.zeros(5)}
    yield "dtype", name, {**state, name: state[name].astype(np.float32)}
    yield "nan", name, {**state, name: np.full(6, np.nan)}
    yield "inf", "observer_rate", {**state, "observer_rate": np.full(6, np.inf)}
    yield "list", name, {**state, name: [0.0] * 6}
    yield "flag", "observer_initialized", {
        **state,
        "observer_initialized": np.array(1.0),
    }
    yield "unset value", "start_lengths", {
        **state,
        "start_lengths": np.ones(6),
        "start_lengths_set": np.array(False),
    }


def test_a_malformed_state_is_refused_naming_the_field(make_controller, samples):
    controller = make_controller()
    controller.reset(samples[0][0])
    _run(controller, samples[:4])
    state = controller.get_state()
    for what, field, bad in _corruptions(state):
        with pytest.raises(ControllerStateError) as info:
            controller.set_state(bad)
        assert info.value.field == field, what
        assert repr(field) in str(info.value), what
        assert isinstance(info.value, ControllerError)
        # nothing was touched: the state is still the one before the refusal
        now = controller.get_state()
        for name in state:
            assert np.array_equal(now[name], state[name]), (what, name)
    with pytest.raises(ControllerStateError):
        controller.set_state([("integral", np.zeros(6))])
