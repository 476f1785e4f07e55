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
