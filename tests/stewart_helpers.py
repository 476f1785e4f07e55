"""Shared test helpers (importable by name; conftest modules are not)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from stewart_pin.states import PlatformState, ShipState, rotation_from_rpy

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED = REPO_ROOT.parent / "shared"


def random_pose(rng: np.random.Generator, height: float = 1.203, scale: float = 1.0) -> pin.SE3:
    """A reachable pose near neutral: +-0.1 m, +-0.1 rad (times ``scale``)."""
    rpy = rng.uniform(-0.1, 0.1, 3) * scale
    t = np.array([0.0, 0.0, -height]) + rng.uniform(-0.1, 0.1, 3) * scale
    return pin.SE3(rotation_from_rpy(*rpy), t)


def random_platform_state(rng: np.random.Generator) -> PlatformState:
    return PlatformState(
        random_pose(rng),
        pin.Motion(rng.uniform(-0.3, 0.3, 6)),
        pin.Motion(rng.uniform(-1.0, 1.0, 6)),
    )


def random_ship_state(rng: np.random.Generator) -> ShipState:
    pose = pin.SE3(rotation_from_rpy(*rng.uniform(-0.2, 0.2, 3)), rng.uniform(-2.0, 2.0, 3))
    return ShipState(pose, pin.Motion(rng.uniform(-0.5, 0.5, 6)), pin.Motion(rng.uniform(-1, 1, 6)))


def stopped_and_resumed(spec, directory, at: float):
    """A run of ``spec`` into ``directory`` stopped (as by Ctrl-C) once it reaches ``at`` [s],
    then resumed from its last checkpoint: ``(simulator, resumed result)``."""
    import pytest

    from stewart_pin.runner import build_simulator

    def stop(t):
        if t >= at:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(directory, progress=stop)
    simulator = build_simulator(spec)
    return simulator, simulator.resume(directory, keep_series=True)


def assert_same_series(fast, full) -> None:
    """Every series of the result ``full`` equal bit for bit in ``fast``, and the same
    events."""
    for name, values in full.series.items():
        np.testing.assert_array_equal(fast.series[name], values, err_msg=name)
    assert fast.events == full.events


def assert_same_controller(fast_sim, full_sim, signals: bool = True) -> None:
    """The two simulators' controllers in the same state bit for bit (``get_state()``), and
    (``signals``) with the same signals of their last sample."""
    fast_state, full_state = fast_sim.controller.get_state(), full_sim.controller.get_state()
    assert fast_state.keys() == full_state.keys()
    for name, value in full_state.items():
        np.testing.assert_array_equal(fast_state[name], value, err_msg=name)
    if not signals:
        return
    fast_signals, full_signals = fast_sim.controller.signals(), full_sim.controller.signals()
    assert fast_signals.keys() == full_signals.keys()
    for name, value in full_signals.items():
        np.testing.assert_array_equal(fast_signals[name], value, err_msg=name)


def same_value(a, b) -> bool:
    """Equality of two values of a ``get_state()`` (arrays with their NaNs, poses as tuples of
    arrays, ship states by their arrays, sets, lists and numbers exactly)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape
            and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
        )  # fmt: skip
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(
            same_value(x, y) for x, y in zip(a, b, strict=True)
        )
    if isinstance(a, ShipState) and isinstance(b, ShipState):
        return same_value(tuple(a.arrays()), tuple(b.arrays()))
    return type(a) is type(b) and a == b


def assert_same_supervisor(fast_sim, full_sim) -> None:
    """The two simulators' supervisors in the same state, every field of ``get_state()``
    (:func:`same_value`)."""
    fast, full = fast_sim.supervisor.get_state(), full_sim.supervisor.get_state()
    assert fast.keys() == full.keys()
    for name, value in full.items():
        assert same_value(fast[name], value), (name, fast[name], value)
