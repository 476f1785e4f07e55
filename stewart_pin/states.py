"""Plain values passed between the layers: the ship's state and the platform's state.

Conventions (also in the README):

* The inertial frame ``world`` and the ship frame ``ship`` have z **down** (north-east-down
  style); gravity is ``+g`` along the world's z.
* Rotations follow Eq. (1) of the paper, the Z-Y-X (yaw, pitch, roll) sequence of marine
  practice: ``R = Rz(yaw) Ry(pitch) Rx(roll)``, which is :func:`pinocchio.rpy.rpyToMatrix`.
* The ship's twist and acceleration use Pinocchio's free-flyer convention: a :class:`pin.Motion`
  in the ship's own (body) frame, linear part = velocity of the ship origin, angular part =
  angular velocity, both in ship axes; the acceleration is the time derivative of that body
  twist (what Pinocchio's free-flyer ``a`` is). :meth:`ShipState.classical_acceleration_in_world`
  gives the textbook point acceleration.
* The platform's twist relative to the ship is the paper's ``qdot_p = (t_dot, omega)``: the
  velocity of the platform origin and the platform's angular velocity relative to the ship, both
  in **ship axes** (Pinocchio's LOCAL_WORLD_ALIGNED with the ship as "world"), packed as
  :class:`pin.Motion` (linear first). Its acceleration is ``(t_ddot, omega_dot)``, the plain time
  derivatives of those ship-frame vectors.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from ._states_kernels import finite_state
from .errors import NonFiniteError

__all__ = [
    "ShipState",
    "ShipSamples",
    "PlatformState",
    "rotation_from_rpy",
    "rpy_from_rotation",
    "finite_state",  # compiled (stewart_pin._states_kernels)
]


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` (Eq. 1 of the paper), angles in rad."""
    return pin.rpy.rpyToMatrix(float(roll), float(pitch), float(yaw))


def rpy_from_rotation(rotation: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) [rad] of a rotation matrix, inverse of :func:`rotation_from_rpy`."""
    return pin.rpy.matrixToRpy(np.asarray(rotation, dtype=float))


def _check_finite(name: str, *arrays: np.ndarray) -> None:
    # one sum per array is the fast test (NaN and inf propagate); only when it fails is each
    # entry looked at, so that huge but finite values are not mistaken for infinities
    if all(math.isfinite(array.sum()) for array in arrays):
        return
    for array in arrays:
        if not np.all(np.isfinite(array)):
            raise NonFiniteError(f"{name} holds a non-finite value: {np.asarray(array).tolist()}")


@dataclass(frozen=True)
class ShipState:
    """The ship's motion at one instant, in the inertial frame.

    Attributes:
        pose_ship_in_world: Placement of the ship frame in the world frame.
        twist_ship_in_ship: Body twist (m/s, rad/s) in ship axes.
        acceleration_ship_in_ship: Time derivative of the body twist (m/s^2, rad/s^2).
    """

    pose_ship_in_world: pin.SE3 = field(default_factory=pin.SE3.Identity)
    twist_ship_in_ship: pin.Motion = field(default_factory=pin.Motion.Zero)
    acceleration_ship_in_ship: pin.Motion = field(default_factory=pin.Motion.Zero)

    def __post_init__(self) -> None:
        pose = self.pose_ship_in_world
        twist = self.twist_ship_in_ship.vector
        acceleration = self.acceleration_ship_in_ship.vector
        if not finite_state(pose.rotation, pose.translation, twist, acceleration):
            _check_finite("ship state", pose.homogeneous, twist, acceleration)

    @classmethod
    def from_checked(
        cls, pose_ship_in_world: pin.SE3, twist: pin.Motion, acceleration: pin.Motion
    ) -> ShipState:
        """A ship state from values the caller has already checked to be finite (skips the
        check; a simulator checks a whole block of samples at once)."""
        state = object.__new__(cls)
        object.__setattr__(state, "pose_ship_in_world", pose_ship_in_world)
        object.__setattr__(state, "twist_ship_in_ship", twist)
        object.__setattr__(state, "acceleration_ship_in_ship", acceleration)
        return state

    @classmethod
    def from_arrays_checked(
        cls,
        rotation_ship_to_world: np.ndarray,
        position_ship_in_world: np.ndarray,
        twist: np.ndarray,
        acceleration: np.ndarray,
    ) -> ShipState:
        """A ship state from arrays the caller has already checked to be finite and will not
        write to (rotation (3, 3), position (3,) [m], body twist and acceleration (6,)); its
        Pinocchio values are built on first access (a simulator's samples are mostly read as
        :meth:`arrays` only)."""
        state = object.__new__(_ShipStateOfArrays)
        state.__dict__["_arrays"] = (
            rotation_ship_to_world, position_ship_in_world, twist, acceleration
        )  # fmt: skip
        return state

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(rotation_ship_to_world, position_ship_in_world [m], twist (6,), acceleration
        (6,))``: the state's values as C-ordered arrays (read only: views where it can; the
        rotation a C-ordered copy of Pinocchio's Fortran-ordered one, so that a compiled
        consumer sees one layout)."""
        pose = self.pose_ship_in_world
        return (np.ascontiguousarray(pose.rotation), pose.translation,
                self.twist_ship_in_ship.vector, self.acceleration_ship_in_ship.vector)  # fmt: skip

    @classmethod
    def at_rest(cls) -> ShipState:
        """The ship still, its frame on the world frame."""
        return cls()

    def configuration(self) -> np.ndarray:
        """Free-flyer configuration (x, y, z, qx, qy, qz, qw) of the ship joint."""
        return pin.SE3ToXYZQUAT(self.pose_ship_in_world)

    def classical_acceleration_in_world(self) -> np.ndarray:
        """Point acceleration of the ship origin in world axes [m/s^2]."""
        v, w = self.twist_ship_in_ship.linear, self.twist_ship_in_ship.angular
        a = self.acceleration_ship_in_ship.linear
        return self.pose_ship_in_world.rotation @ (a + np.cross(w, v))


class ShipSamples(NamedTuple):
    """A block of ship-state readings as arrays (C-ordered), one row per sample: what a
    healthy sensor delivered at a block's controller samples, or an estimator's estimates of
    them (:meth:`~stewart_pin.estimation.base.ShipMotionEstimator.readings_block`).

    Attributes:
        rotations: (m, 3, 3) ship-to-world rotations.
        positions: (m, 3) ship origins in the world [m].
        twists: (m, 6) body twists (linear, angular; ship axes) [m/s, rad/s].
        accelerations: (m, 6) body accelerations [m/s^2, rad/s^2].
        stamps: (m,) the stamps [s] (as an estimated reading's).
        nan: (m,) bool: the sample is non-finite (an estimator's output: the raw sample went
            on flagged, as an estimated reading's).
    """

    rotations: np.ndarray
    positions: np.ndarray
    twists: np.ndarray
    accelerations: np.ndarray
    stamps: np.ndarray
    nan: np.ndarray

    def state(self, i: int) -> ShipState:
        """Sample ``i`` as a ship state (unchecked: a flagged sample may hold NaN)."""
        return ShipState.from_arrays_checked(
            self.rotations[i], self.positions[i], self.twists[i], self.accelerations[i]
        )


@dataclass(frozen=True)
class PlatformState:
    """The platform's motion relative to the ship (see the module docstring for frames).

    Attributes:
        pose_platform_in_ship: Placement of the platform frame in the ship frame.
        twist: (t_dot [m/s], omega [rad/s]) in ship axes, as a :class:`pin.Motion`.
        acceleration: (t_ddot [m/s^2], omega_dot [rad/s^2]) in ship axes.
    """

    pose_platform_in_ship: pin.SE3
    twist: pin.Motion = field(default_factory=pin.Motion.Zero)
    acceleration: pin.Motion = field(default_factory=pin.Motion.Zero)

    @classmethod
    def from_arrays(
        cls,
        rotation_platform_to_ship: np.ndarray,
        translation_platform_in_ship: np.ndarray,
        twist: np.ndarray,
        acceleration: np.ndarray,
    ) -> PlatformState:
        """A platform state from arrays the caller will not write to (rotation (3, 3),
        translation (3,) [m], twist and acceleration (6,) in ship axes); its Pinocchio values
        are built on first access."""
        state = object.__new__(_PlatformStateOfArrays)
        state.__dict__["_arrays"] = (
            rotation_platform_to_ship, translation_platform_in_ship, twist, acceleration
        )  # fmt: skip
        return state

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(rotation_platform_to_ship, translation_platform_in_ship [m], twist (6,),
        acceleration (6,))``: the state's values as C-ordered arrays (as
        :meth:`ShipState.arrays`)."""
        pose = self.pose_platform_in_ship
        return (np.ascontiguousarray(pose.rotation), pose.translation, self.twist.vector,
                self.acceleration.vector)  # fmt: skip


def _same_values(a: Any, b: Any, base: type) -> bool:
    """Equality of two states of ``base`` (either held as arrays): their fields equal."""
    names = [f.name for f in fields(base)]
    return all(getattr(a, n) == getattr(b, n) for n in names)


def _built(state: Any, name: str, build: Callable[[], Any]) -> Any:
    """``state``'s cached ``name``, built by ``build`` on first access."""
    cache = state.__dict__
    value = cache.get(name)
    if value is None:
        value = build()
        cache[name] = value
    return value


def _hold(state: Any, pose: pin.SE3, twist: pin.Motion, acceleration: pin.Motion) -> None:
    """Fill a state held as arrays from Pinocchio values (copies: nothing shared)."""
    cache = state.__dict__
    cache["_arrays"] = (
        np.ascontiguousarray(pose.rotation).copy(), pose.translation.copy(),
        twist.vector.copy(), acceleration.vector.copy(),
    )  # fmt: skip
    cache["_pose"], cache["_twist"], cache["_acceleration"] = (
        pin.SE3(pose), pin.Motion(twist), pin.Motion(acceleration)
    )


class _ShipStateOfArrays(ShipState):
    """A :class:`ShipState` held as its arrays (:meth:`ShipState.from_arrays_checked`); the
    same values, its Pinocchio objects built on first access."""

    _arrays: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        # (what ``dataclasses.replace`` calls: the state of these values, held as arrays)
        plain = ShipState(*args, **kwargs)
        _hold(self, plain.pose_ship_in_world, plain.twist_ship_in_ship,
              plain.acceleration_ship_in_ship)  # fmt: skip

    @property
    def pose_ship_in_world(self) -> pin.SE3:  # type: ignore[override]
        a = self._arrays
        return _built(self, "_pose", lambda: pin.SE3(a[0], a[1]))

    @property
    def twist_ship_in_ship(self) -> pin.Motion:  # type: ignore[override]
        return _built(self, "_twist", lambda: pin.Motion(self._arrays[2]))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ShipState):
            return NotImplemented
        return _same_values(self, other, ShipState)

    __hash__ = None  # type: ignore[assignment]

    @property
    def acceleration_ship_in_ship(self) -> pin.Motion:  # type: ignore[override]
        return _built(self, "_acceleration", lambda: pin.Motion(self._arrays[3]))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self._arrays


class _PlatformStateOfArrays(PlatformState):
    """A :class:`PlatformState` held as its arrays (:meth:`PlatformState.from_arrays`); the
    same values, its Pinocchio objects built on first access."""

    _arrays: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        # (what ``dataclasses.replace`` calls: the state of these values, held as arrays)
        plain = PlatformState(*args, **kwargs)
        _hold(self, plain.pose_platform_in_ship, plain.twist, plain.acceleration)

    @property
    def pose_platform_in_ship(self) -> pin.SE3:  # type: ignore[override]
        a = self._arrays
        return _built(self, "_pose", lambda: pin.SE3(a[0], a[1]))

    @property
    def twist(self) -> pin.Motion:  # type: ignore[override]
        return _built(self, "_twist", lambda: pin.Motion(self._arrays[2]))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PlatformState):
            return NotImplemented
        return _same_values(self, other, PlatformState)

    __hash__ = None  # type: ignore[assignment]

    @property
    def acceleration(self) -> pin.Motion:  # type: ignore[override]
        return _built(self, "_acceleration", lambda: pin.Motion(self._arrays[3]))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self._arrays
