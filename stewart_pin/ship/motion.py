"""The ship-motion source interface and the conversion from six coordinates to a ship state.

Every source describes the motion by six generalised coordinates as analytic functions of time,

    q(t) = (x, y, z, roll, pitch, yaw)   [m, m, m, rad, rad, rad]

with their first and second time derivatives (this order, Pinocchio's (xyz, rpy), is the
library's; the paper writes (psi, theta, phi, x, y, z)). The coordinates are those of a frame
``C`` attached to the hull at the point ``c`` of the ship frame (the *centre*, default the ship
frame's origin), with the ship's orientation:

* ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (:func:`pinocchio.rpy.rpyToMatrix`), world and ship z down;
* the point ``c`` sits at ``c + (x, y, z)`` in the world (at rest the ship frame is on the world
  frame), so the rotations act *about* ``c``: a roll centre below the deck makes the ship frame
  sway and heave as it rolls. The ship frame origin is at ``p = (x, y, z) + c - R c``.

From ``q, q', q''`` the state is exact, never differenced:

* body angular velocity ``w = E(roll, pitch) (roll', pitch', yaw')`` (ZYX Euler-rate matrix, the
  same as ``pin.rpy.computeRpyJacobian(rpy, pin.LOCAL)``) and its analytic derivative ``w'``;
* body twist of ``C``: ``v_C = R^T p_C'``; body acceleration ``a_C = R^T p_C'' - w x v_C``,
  ``w'`` (the time derivative of the body twist, Pinocchio's free-flyer convention);
* transported to the ship frame, a constant offset ``-c`` from ``C``: ``v = v_C - w x c``,
  ``a = a_C - w' x c``.

A source may also start with a smooth ramp: its coordinates are multiplied by the quintic
smoothstep ``r(s) = 10 s^3 - 15 s^4 + 6 s^5``, ``s = t / T_ramp`` clipped to [0, 1], which is C2
(position, velocity and acceleration all start from zero); ``T_ramp = 0`` (the default) is no
ramp. Times before 0 are then at rest.

A source's spec is its ``Params`` (a :class:`~stewart_pin.ship.ship_params.MotionParams`
subclass): :meth:`ShipMotion.from_spec` reads a table with it and builds the source with
:meth:`ShipMotion.from_params`; :meth:`ShipMotion.params` gives the parameters that rebuild a
source, and :meth:`ShipMotion.to_spec` their table.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np
import pinocchio as pin

from ..errors import ParameterError, ShipMotionError, ShipSpecError
from ..states import ShipState
from ._motion_kernels import (
    SHIP_ACCELERATION,
    SHIP_POSITION,
    SHIP_ROTATION,
    SHIP_SIZE,
    SHIP_TWIST,
    ship_state_kernel,
)
from .ship_params import MotionParams, ship_spec_error

__all__ = [
    "DOFS",
    "ShipMotion",
    "MotionSamples",
    "RestMotion",
    "smooth_ramp",
    "coordinates_to_samples",
    "DOF_UNITS",
    "DOF_ALIASES",
    "dof_index",
    "state_from_coordinates",
    "state_from_coordinates_reference",
]

DOFS: tuple[str, ...] = ("x", "y", "z", "roll", "pitch", "yaw")
"""Names of the six coordinates, in the library's order."""

DOF_UNITS: dict[str, str] = {
    "x": "m",
    "y": "m",
    "z": "m",
    "roll": "rad",
    "pitch": "rad",
    "yaw": "rad",
}
DOF_ALIASES: dict[str, str] = {
    "surge": "x",
    "sway": "y",
    "heave": "z",
    **{name: name for name in DOFS},
}
"""The names a spec may give a coordinate (surge, sway, heave or the library's) -> the library's."""

M = TypeVar("M", bound="ShipMotion")


def dof_index(name: str, field: str) -> int:
    if name not in DOF_ALIASES:
        raise ShipMotionError(
            f"{field}: unknown degree of freedom {name!r}; allowed: {list(DOF_ALIASES)}"
        )
    return DOFS.index(DOF_ALIASES[name])


def smooth_ramp(times: np.ndarray, duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic smoothstep ``r``, ``r'``, ``r''`` over ``[0, duration]`` (C2 at both ends)."""
    t = np.asarray(times, dtype=float)
    if duration <= 0.0:
        one = np.ones_like(t)
        return one, np.zeros_like(t), np.zeros_like(t)
    s = np.clip(t / duration, 0.0, 1.0)
    inside = (t > 0.0) & (t < duration)
    r = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    rd = np.where(inside, 30.0 * s**2 * (1.0 - s) ** 2 / duration, 0.0)
    rdd = np.where(inside, 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / duration**2, 0.0)
    return r, rd, rdd


@dataclass(frozen=True)
class MotionSamples:
    """The ship's motion at many instants (arrays, first axis = time).

    Attributes:
        time: (n,) [s].
        position: (n, 3) ship-frame origin in the world [m].
        rpy: (n, 3) roll, pitch, yaw [rad] (``R = Rz(yaw) Ry(pitch) Rx(roll)``).
        rotation: (n, 3, 3) ship axes in the world.
        twist: (n, 6) body twist (linear m/s, angular rad/s), ship axes, Pinocchio order.
        acceleration: (n, 6) time derivative of the body twist (m/s^2, rad/s^2).
        coordinates: (n, 6) the source's coordinates (x, y, z, roll, pitch, yaw) of the centre.
        coordinate_rates: (n, 6) their first time derivatives.
        coordinate_accelerations: (n, 6) their second time derivatives.
    """

    time: np.ndarray
    position: np.ndarray
    rpy: np.ndarray
    rotation: np.ndarray
    twist: np.ndarray
    acceleration: np.ndarray
    coordinates: np.ndarray
    coordinate_rates: np.ndarray
    coordinate_accelerations: np.ndarray

    def __len__(self) -> int:
        return len(self.time)

    def state(self, index: int) -> ShipState:
        """The :class:`ShipState` of one sample."""
        return ShipState(
            pose_ship_in_world=pin.SE3(self.rotation[index].copy(), self.position[index].copy()),
            twist_ship_in_ship=pin.Motion(self.twist[index].copy()),
            acceleration_ship_in_ship=pin.Motion(self.acceleration[index].copy()),
        )

    def classical_acceleration_in_world(self) -> np.ndarray:
        """(n, 3) point acceleration of the ship origin in world axes [m/s^2]."""
        v, w, a = self.twist[:, :3], self.twist[:, 3:], self.acceleration[:, :3]
        return np.einsum("nij,nj->ni", self.rotation, a + _cross(w, v))


_NO_CENTRE = np.zeros(3)


def state_from_coordinates(q, qd, qdd, centre=_NO_CENTRE) -> ShipState:
    """The ship state of one instant from the coordinates ``q, q', q''`` (x, y, z, roll,
    pitch, yaw and their rates) of the motion centre ``centre`` (ship axes): the scalar twin of
    :func:`coordinates_to_samples`, compiled
    (:func:`~stewart_pin.ship._motion_kernels.ship_state_kernel`; the same formulas as
    :func:`state_from_coordinates_reference`, to rounding).

    Raises:
        NonFiniteError: a non-finite coordinate.
    """
    row, finite = ship_state_kernel(
        np.asarray(q, dtype=float), np.asarray(qd, dtype=float), np.asarray(qdd, dtype=float),
        np.array(centre, dtype=float),  # (a copy: a Params array is read-only, another type)
    )  # fmt: skip
    pose = pin.SE3(row[SHIP_ROTATION:SHIP_POSITION].reshape(3, 3), row[SHIP_POSITION:SHIP_TWIST])
    twist = pin.Motion(row[SHIP_TWIST:SHIP_ACCELERATION])
    acceleration = pin.Motion(row[SHIP_ACCELERATION:SHIP_SIZE])
    if finite:
        return ShipState.from_checked(pose, twist, acceleration)
    return ShipState(pose, twist, acceleration)  # (its check names the non-finite part)


def state_from_coordinates_reference(q, qd, qdd, centre=(0.0, 0.0, 0.0)) -> ShipState:
    """The scalar twin of :func:`coordinates_to_samples` for one instant, in NumPy and
    Pinocchio (the reference of :func:`state_from_coordinates`)."""
    x, y, z, r, p, yw = (float(v) for v in q)
    dx, dy_, dz, dr, dp, dy = (float(v) for v in qd)
    ddx, ddy_, ddz, ddr, ddp, ddy = (float(v) for v in qdd)
    cx, cy, cz = (float(v) for v in centre)
    sr, cr, sp, cp = math.sin(r), math.cos(r), math.sin(p), math.cos(p)
    R = pin.rpy.rpyToMatrix(r, p, yw)
    wx, wy, wz = dr - sp * dy, cr * dp + sr * cp * dy, -sr * dp + cr * cp * dy
    ax_ = ddr - sp * ddy - cp * dp * dy
    ay_ = cr * ddp - sr * dr * dp + sr * cp * ddy + cr * cp * dr * dy - sr * sp * dp * dy
    az_ = -sr * ddp - cr * dr * dp + cr * cp * ddy - sr * cp * dr * dy - cr * sp * dp * dy
    Rt = R.T
    vx, vy, vz = Rt @ np.array([dx, dy_, dz])
    lx, ly, lz = Rt @ np.array([ddx, ddy_, ddz])
    # a_C = R^T p'' - w x v_C ;  ship frame: v = v_C - w x c, a = a_C - w' x c
    acx = lx - (wy * vz - wz * vy)
    acy = ly - (wz * vx - wx * vz)
    acz = lz - (wx * vy - wy * vx)
    v = np.array([vx - (wy * cz - wz * cy), vy - (wz * cx - wx * cz), vz - (wx * cy - wy * cx)])
    a = np.array(
        [
            acx - (ay_ * cz - az_ * cy),
            acy - (az_ * cx - ax_ * cz),
            acz - (ax_ * cy - ay_ * cx),
        ]
    )
    c = np.array([cx, cy, cz])
    position = np.array([x, y, z]) + c - R @ c
    return ShipState(
        pose_ship_in_world=pin.SE3(R, position),
        twist_ship_in_ship=pin.Motion(v, np.array([wx, wy, wz])),
        acceleration_ship_in_ship=pin.Motion(a, np.array([ax_, ay_, az_])),
    )


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (n, 3) arrays (or with one (3,) operand); np.cross is slow."""
    a, b = np.broadcast_arrays(a, b)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def _rotations(rpy: np.ndarray) -> np.ndarray:
    """(n, 3, 3) ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    cr, sr = np.cos(rpy[:, 0]), np.sin(rpy[:, 0])
    cp, sp = np.cos(rpy[:, 1]), np.sin(rpy[:, 1])
    cy, sy = np.cos(rpy[:, 2]), np.sin(rpy[:, 2])
    R = np.empty((len(rpy), 3, 3))
    R[:, 0, 0] = cy * cp
    R[:, 0, 1] = cy * sp * sr - sy * cr
    R[:, 0, 2] = cy * sp * cr + sy * sr
    R[:, 1, 0] = sy * cp
    R[:, 1, 1] = sy * sp * sr + cy * cr
    R[:, 1, 2] = sy * sp * cr - cy * sr
    R[:, 2, 0] = -sp
    R[:, 2, 1] = cp * sr
    R[:, 2, 2] = cp * cr
    return R


def coordinates_to_samples(
    times: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    centre: np.ndarray | None = None,
) -> MotionSamples:
    """Exact ship-frame pose, body twist and body acceleration from ``q, q', q''`` (n, 6)."""
    q, qd, qdd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qdd))
    c = np.zeros(3) if centre is None else np.asarray(centre, dtype=float)
    rpy, rpy_d, rpy_dd = q[:, 3:], qd[:, 3:], qdd[:, 3:]
    R = _rotations(rpy)
    sr, cr = np.sin(rpy[:, 0]), np.cos(rpy[:, 0])
    sp, cp = np.sin(rpy[:, 1]), np.cos(rpy[:, 1])
    dr, dp, dy = rpy_d[:, 0], rpy_d[:, 1], rpy_d[:, 2]
    ddr, ddp, ddy = rpy_dd[:, 0], rpy_dd[:, 1], rpy_dd[:, 2]
    w = np.stack([dr - sp * dy, cr * dp + sr * cp * dy, -sr * dp + cr * cp * dy], axis=1)
    wd = np.stack(
        [
            ddr - sp * ddy - cp * dp * dy,
            cr * ddp - sr * dr * dp + sr * cp * ddy + cr * cp * dr * dy - sr * sp * dp * dy,
            -sr * ddp - cr * dr * dp + cr * cp * ddy - sr * cp * dr * dy - cr * sp * dp * dy,
        ],
        axis=1,
    )
    v_c = np.einsum("nji,nj->ni", R, qd[:, :3])
    a_c = np.einsum("nji,nj->ni", R, qdd[:, :3]) - _cross(w, v_c)
    position = q[:, :3] + c - np.einsum("nij,j->ni", R, c)
    v = v_c - _cross(w, c)
    a = a_c - _cross(wd, c)
    return MotionSamples(
        time=np.asarray(times, dtype=float).reshape(-1),
        position=position,
        rpy=rpy.copy(),
        rotation=R,
        twist=np.concatenate([v, w], axis=1),
        acceleration=np.concatenate([a, wd], axis=1),
        coordinates=q,
        coordinate_rates=qd,
        coordinate_accelerations=qdd,
    )


class ShipMotion(abc.ABC):
    """A ship-motion source: the ship's state at any time, exact and self-consistent.

    Subclasses implement :meth:`_coordinates` (the six coordinates and their derivatives, before
    the start ramp); a source built from a spec also sets ``type_name`` (its name in
    ``MOTION_TYPES``) and ``Params`` (its spec, a
    :class:`~stewart_pin.ship.ship_params.MotionParams` subclass) and implements
    :meth:`from_params` and :meth:`params`.

    Attributes:
        ramp: Duration of the C2 start ramp [s] (0: none).
        centre: The point ``c`` of the ship frame whose motion the coordinates describe and
            about which the rotations act [m], ship axes.
    """

    type_name: ClassVar[str] = ""
    Params: ClassVar[type[MotionParams]] = MotionParams
    random: ClassVar[bool] = False
    """A random source (an irregular sea): its spec's ``seed`` picks one realisation, and a
    campaign gives each case a seed of its own. Its ``Params`` then has a ``seed`` field."""

    @classmethod
    def takes_seed(cls, spec: Mapping[str, Any]) -> bool:
        """Whether the source ``spec`` (this class's table, as given) is random, so takes a
        per-case ``seed``: :attr:`random` unless the class decides per spec (the paper's
        scenarios: only the spectrum ones)."""
        return cls.random

    def __init__(self, *, ramp: float = 0.0, centre: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        common = MotionParams(type=self.type_name, ramp=ramp, centre=centre)
        self.ramp = float(common.ramp)
        self.centre = common.centre

    # ---------------------------------------------------------------- to implement
    @abc.abstractmethod
    def _coordinates(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(n, 6) coordinates, rates and accelerations at ``times`` (n,), before the ramp."""

    @classmethod
    def from_params(cls: type[M], params: MotionParams) -> M:
        """The source its validated parameters describe."""
        raise ShipMotionError(f"{cls.__name__} cannot be built from a spec")

    def params(self) -> MotionParams:
        """The parameters (resolved defaults included) that rebuild this source."""
        raise ShipMotionError(f"a {type(self).__name__} has no spec")

    def common_params(self) -> dict[str, Any]:
        """The keys every source's parameters take (``type``, ``ramp``, ``centre``), as
        keyword arguments of its ``Params``, for :meth:`params`."""
        return {"type": self.type_name, "ramp": self.ramp, "centre": self.centre}

    # ---------------------------------------------------------------- public API
    @classmethod
    def from_spec(cls: type[M], spec: Mapping[str, Any], path: str = "") -> M:
        """The source a table describes (its ``type`` may be left out), read by its
        ``Params``; errors are :class:`~stewart_pin.errors.ShipSpecError` naming
        ``path.<key>``."""
        if not isinstance(spec, Mapping):
            raise ShipSpecError(
                f"expected a table describing a {cls.type_name} source, got "
                f"{type(spec).__name__}", path,
            )  # fmt: skip
        params = cls.Params.from_dict({"type": cls.type_name, **spec}, path)
        if params.type != cls.type_name:
            where = f"{path}.type" if path else "type"
            raise ShipSpecError(f"{params.type!r} is not {cls.type_name!r}", where)
        try:
            return cls.from_params(params)
        except ParameterError as error:  # a check of the built source, named in the spec
            raise ship_spec_error(error, path) from None

    def coordinates(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(n, 6) coordinates ``q, q', q''`` of the centre at ``times``, ramp included."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        if t.ndim != 1:
            raise ShipMotionError(f"times must be a scalar or a 1-D array, got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            raise ShipMotionError("times hold a non-finite value")
        return self._ramped(t, *self._coordinates(t))

    def coordinates_steps(
        self, first: int, count: int, step: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`coordinates` at the ``count`` instants ``(first + j) step`` [s] (a loop's
        block of steps, ``j = 0 .. count - 1``). A source may evaluate such a grid faster
        than arbitrary times (:class:`~stewart_pin.ship.harmonic.HarmonicMotion`), to within
        rounding of :meth:`coordinates`; the others are :meth:`coordinates` itself."""
        t = self.step_times(first, count, step)
        return self._ramped(t, *self._coordinates_steps(first, count, float(step), t))

    @staticmethod
    def step_times(first: int, count: int, step: float) -> np.ndarray:
        """The instants ``(first + j) step`` [s], ``j < count``, of :meth:`coordinates_steps`.
        Raises ShipMotionError for a negative count or a non-finite or non-positive step."""
        step = float(step)
        if not (math.isfinite(step) and step > 0.0) or int(count) < 0:
            raise ShipMotionError(
                f"a grid of instants needs a finite step > 0 s and a count >= 0, got step "
                f"{step!r} s and count {count!r}"
            )
        t = (int(first) + np.arange(int(count))) * step
        if not np.all(np.isfinite(t)):
            raise ShipMotionError("times hold a non-finite value")
        return t

    def _coordinates_steps(
        self, first: int, count: int, step: float, times: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`_coordinates` at ``times``, the grid ``(first + j) step`` of
        :meth:`coordinates_steps` (a source that evaluates the grid faster overrides this)."""
        return self._coordinates(times)

    def _ramped(self, t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray):
        """The coordinates ``q, q', q''`` at ``t`` times the start ramp (when there is one)."""
        if self.ramp > 0.0:
            r, rd, rdd = (a[:, None] for a in smooth_ramp(t, self.ramp))
            q, qd, qdd = r * q, rd * q + r * qd, rdd * q + 2.0 * rd * qd + r * qdd
        return q, qd, qdd

    def sample(self, times) -> MotionSamples:
        """The motion at many times at once (vectorised; for plots and batch work)."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        q, qd, qdd = self.coordinates(t)
        return coordinates_to_samples(t, q, qd, qdd, self.centre)

    def sample_steps(self, first: int, count: int, step: float) -> MotionSamples:
        """:meth:`sample` at the instants ``(first + j) step`` [s], ``j < count`` (see
        :meth:`coordinates_steps`: to within rounding of :meth:`sample` of those times)."""
        t = self.step_times(first, count, step)
        q, qd, qdd = self._ramped(t, *self._coordinates_steps(first, count, float(step), t))
        return coordinates_to_samples(t, q, qd, qdd, self.centre)

    def state(self, t: float) -> ShipState:
        """The ship's pose, body twist and body acceleration at time ``t`` [s]."""
        q, qd, qdd = self.coordinates(np.array([float(t)]))
        return state_from_coordinates(q[0], qd[0], qdd[0], self.centre)

    def __call__(self, t: float) -> ShipState:
        return self.state(t)

    @property
    def spec(self) -> dict[str, Any]:
        """The spec (plain dict, SI numbers, TOML-ready) that rebuilds this source."""
        return self.to_spec()

    def to_spec(self) -> dict[str, Any]:
        """The spec of :meth:`params` (a plain, TOML-ready dict)."""
        return self.params().to_dict()

    def __repr__(self) -> str:
        try:
            return f"{type(self).__name__}({self.to_spec()!r})"
        except ShipMotionError:  # built from arrays: no spec
            return f"{type(self).__name__}(ramp={self.ramp}, centre={self.centre.tolist()})"


class RestMotion(ShipMotion):
    """The ship at rest on the world frame (spec ``{"type": "rest"}``)."""

    type_name = "rest"
    Params = MotionParams

    def _coordinates(self, times):
        z = np.zeros((len(times), 6))
        return z, z.copy(), z.copy()

    @classmethod
    def from_params(cls, params: MotionParams) -> RestMotion:
        return cls(ramp=params.ramp, centre=params.centre)

    def params(self) -> MotionParams:
        return MotionParams(**self.common_params())
