"""Ship and platform states: the ones held as arrays (what a simulator builds per sample) are
the same values as the ones built from Pinocchio objects."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from stewart_pin.states import PlatformState, ShipState, rotation_from_rpy

_ROTATION = rotation_from_rpy(0.1, -0.2, 0.3)
_POSITION = np.array([0.5, -0.3, 1.5])
_TWIST = np.array([0.1, 0.2, 0.3, 0.01, 0.02, 0.03])
_ACCELERATION = np.array([-1.0, 0.5, 0.25, 0.1, -0.2, 0.05])


def test_a_ship_state_held_as_arrays_is_the_same_state():
    held = ShipState.from_arrays_checked(_ROTATION, _POSITION, _TWIST, _ACCELERATION)
    built = ShipState(pin.SE3(_ROTATION, _POSITION), pin.Motion(_TWIST), pin.Motion(_ACCELERATION))
    assert isinstance(held, ShipState)
    assert held == built and built == held
    # the Pinocchio values exactly the arrays (no arithmetic between), built once
    assert np.array_equal(held.pose_ship_in_world.rotation, _ROTATION)
    assert np.array_equal(held.pose_ship_in_world.translation, _POSITION)
    assert np.array_equal(held.twist_ship_in_ship.vector, _TWIST)
    assert np.array_equal(held.acceleration_ship_in_ship.vector, _ACCELERATION)
    assert held.pose_ship_in_world is held.pose_ship_in_world
    for mine, theirs in zip(held.arrays(), built.arrays(), strict=True):
        assert np.array_equal(mine, theirs)
    # one layout for compiled consumers: C-ordered rotations from both kinds
    assert built.arrays()[0].flags.c_contiguous and held.arrays()[0].flags.c_contiguous
    np.testing.assert_allclose(
        held.classical_acceleration_in_world(), built.classical_acceleration_in_world(), atol=0
    )
    other = ShipState.from_arrays_checked(_ROTATION, _POSITION, _ACCELERATION, _TWIST)
    assert other != built


def test_a_platform_state_held_as_arrays_is_the_same_state():
    held = PlatformState.from_arrays(_ROTATION, _POSITION, _TWIST, _ACCELERATION)
    built = PlatformState(pin.SE3(_ROTATION, _POSITION), pin.Motion(_TWIST),
                          pin.Motion(_ACCELERATION))  # fmt: skip
    assert isinstance(held, PlatformState)
    assert held == built and built == held
    pose, pose_built = held.pose_platform_in_ship, built.pose_platform_in_ship
    assert np.array_equal(pose.homogeneous, pose_built.homogeneous)
    assert np.array_equal(held.twist.vector, _TWIST)
    assert np.array_equal(held.acceleration.vector, _ACCELERATION)
    for mine, theirs in zip(held.arrays(), built.arrays(), strict=True):
        assert np.array_equal(mine, theirs)
    assert PlatformState.from_arrays(_ROTATION, _POSITION, _ACCELERATION, _TWIST) != built


def test_dataclasses_replace_works_on_states_held_as_arrays():
    """A plugin may derive a state with ``dataclasses.replace``, whatever the simulator built:
    the changed field changed, the others kept, nothing shared with the block's arrays."""
    import dataclasses

    rotation, position = _ROTATION.copy(), _POSITION.copy()
    ship = ShipState.from_arrays_checked(rotation, position, _TWIST, _ACCELERATION)
    calm = dataclasses.replace(ship, twist_ship_in_ship=pin.Motion.Zero())
    assert np.array_equal(calm.twist_ship_in_ship.vector, np.zeros(6))
    assert calm.pose_ship_in_world == ship.pose_ship_in_world
    assert np.array_equal(calm.acceleration_ship_in_ship.vector, _ACCELERATION)
    assert np.array_equal(calm.arrays()[2], np.zeros(6))
    position[0] += 1.0  # the block's array written afterwards: the replaced state keeps its own
    assert calm.pose_ship_in_world.translation[0] == _POSITION[0]
    platform = PlatformState.from_arrays(_ROTATION, _POSITION, _TWIST, _ACCELERATION)
    still = dataclasses.replace(platform, twist=pin.Motion.Zero())
    assert np.array_equal(still.twist.vector, np.zeros(6))
    assert still.pose_platform_in_ship == platform.pose_platform_in_ship
    assert np.array_equal(still.arrays()[3], _ACCELERATION)
