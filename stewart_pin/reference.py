"""The reference a compensating controller tracks (Eq. 14), and what a controller measures.

The platform is to stay still in the inertial frame at ``pose_platform_in_world`` (by default
where it sits at the neutral pose when the ship is at its initial pose). From the ship's state
as the motion sensor reports it, the platform's desired pose relative to the ship is
``X_sp = X_ws^-1 X_wp``; its desired twist and acceleration relative to the ship follow from
the ship's body twist ``(v_s, w_s)`` and its derivative ``(dv_s, dw_s)`` (both in ship axes):

    t_dot  = -v_s - w_s x t                      omega     = -w_s
    t_ddot = -dv_s - dw_s x t - w_s x t_dot      omega_dot = -dw_s

and the desired leg lengths and their rates are ``l_d = IK(X_sp)``, ``l_dot_d = J xi_d``,
``l_ddot_d = J xi_dot_d + J_dot xi_d``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ._reference_kernels import reference_block_kernel, reference_kernel
from .kinematics import check_stroke
from .params import PlatformParams
from .states import PlatformState, ShipState

__all__ = [
    "Reference",
    "ReferenceBlock",
    "Measurement",
    "ReferenceGenerator",
    # the compiled kernels (stewart_pin._reference_kernels)
    "reference_kernel",
    "reference_block_kernel",
]


@dataclass(frozen=True)
class Reference:
    """Desired leg motion and the desired platform state it comes from.

    Attributes:
        leg_lengths: l_d (6,) [m].
        leg_rates: dl_d/dt (6,) [m/s].
        leg_accelerations: d2l_d/dt2 (6,) [m/s^2].
        platform: Desired platform state relative to the ship (pose, twist, acceleration).
    """

    leg_lengths: np.ndarray
    leg_rates: np.ndarray
    leg_accelerations: np.ndarray
    platform: PlatformState


@dataclass(frozen=True)
class Measurement:
    """What a real controller measures at one sample.

    Attributes:
        time: Sample time [s].
        leg_lengths: Hinge-to-hinge leg lengths from the displacement sensors (6,) [m].
        chamber_pressures: (6, 2) cap-side P1 and rod-side P2 pressures [Pa].
        ship: The ship's state as the motion sensor reports it.
        supply_pressure: Measured supply pressure [Pa] (nan when not measured).
        valve_currents: The valves' spool positions as currents (6,) [mA], from the spool
            position feedback servo valves carry; None when not measured.
    """

    time: float
    leg_lengths: np.ndarray
    chamber_pressures: np.ndarray
    ship: ShipState
    supply_pressure: float = float("nan")
    valve_currents: np.ndarray | None = None

    @classmethod
    def of(
        cls,
        time: float,
        leg_lengths: np.ndarray,
        chamber_pressures: np.ndarray,
        ship: ShipState,
        supply_pressure: float,
        valve_currents: np.ndarray | None,
    ) -> Measurement:
        """The same as the constructor with every field given, without the frozen
        dataclass's six ``object.__setattr__`` calls (a simulator builds one per sample)."""
        measurement = object.__new__(cls)
        measurement.__dict__.update(
            time=time, leg_lengths=leg_lengths, chamber_pressures=chamber_pressures, ship=ship,
            supply_pressure=supply_pressure, valve_currents=valve_currents,
        )  # fmt: skip
        return measurement


class ReferenceBlock:
    """The references of a run of ship states, computed at once
    (:meth:`ReferenceGenerator.block`); :meth:`at` builds one :class:`Reference`."""

    def __init__(self, arrays: tuple[np.ndarray, ...]) -> None:
        (self.rotations, self.translations, self.twists, self.accelerations, self.leg_lengths,
         self.leg_rates, self.leg_accelerations) = arrays  # fmt: skip

    def __len__(self) -> int:
        return self.leg_lengths.shape[0]

    def at(self, k: int) -> Reference:
        """The reference of the ``k``-th ship state (the same as the generator's call; its
        platform state held as views of the block's arrays, its Pinocchio values built on
        first access: :meth:`PlatformState.from_arrays`)."""
        platform = PlatformState.from_arrays(
            self.rotations[k], self.translations[k], self.twists[k], self.accelerations[k]
        )
        reference = object.__new__(Reference)  # (the frozen dataclass's fields, set at once)
        reference.__dict__.update(
            leg_lengths=self.leg_lengths[k], leg_rates=self.leg_rates[k],
            leg_accelerations=self.leg_accelerations[k], platform=platform,
        )  # fmt: skip
        return reference


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs ~20 us on 3-vectors)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


class ReferenceGenerator:
    """Turns the (measured) ship state into the desired leg motion that holds the platform still.

    Args:
        params: The platform's parameters (geometry and stroke).
        pose_platform_in_world: Where the platform should stay; default: the neutral pose with
            the ship frame on the world frame.
        check_stroke: Raise :class:`~stewart_pin.errors.StrokeLimitError` when the reference
            leaves the stroke (the supervisor may rather clip: set False and check yourself).
    """

    def __init__(
        self,
        params: PlatformParams,
        pose_platform_in_world: pin.SE3 | None = None,
        check_stroke: bool = True,
    ) -> None:
        self.params = params
        self._pose_platform_in_world = pose_platform_in_world or pin.SE3(
            np.eye(3), np.array([0.0, 0.0, -params.geometry.neutral_height])
        )
        self.check_stroke = check_stroke
        self._base = params.geometry.base_hinges_in_ship
        self._top = params.geometry.platform_hinges_in_platform
        self._rotation_wp = self._pose_platform_in_world.rotation.copy()
        self._position_wp = self._pose_platform_in_world.translation.copy()

    @property
    def pose_platform_in_world(self) -> pin.SE3:
        """Where the platform is to stay (fixed at construction)."""
        return pin.SE3(self._pose_platform_in_world)

    def platform_state(self, ship: ShipState) -> PlatformState:
        """Desired platform state relative to the ship for a world-fixed platform."""
        pose = ship.pose_ship_in_world.actInv(self.pose_platform_in_world)
        v_s, w_s = ship.twist_ship_in_ship.linear, ship.twist_ship_in_ship.angular
        dv_s, dw_s = ship.acceleration_ship_in_ship.linear, ship.acceleration_ship_in_ship.angular
        t = pose.translation
        t_dot = -v_s - _cross(w_s, t)
        t_ddot = -dv_s - _cross(dw_s, t) - _cross(w_s, t_dot)
        return PlatformState(pose, pin.Motion(t_dot, -w_s), pin.Motion(t_ddot, -dw_s))

    def __call__(self, ship: ShipState) -> Reference:
        """The reference for one ship state (one compiled pass; the same formulas as
        :meth:`platform_state` followed by the leg kinematics)."""
        pose_ship = ship.pose_ship_in_world
        rotation, t, xi, xi_dot, lengths, rates, accelerations = reference_kernel(
            self._base,
            self._top,
            self._rotation_wp,
            self._position_wp,
            pose_ship.rotation,
            pose_ship.translation,
            ship.twist_ship_in_ship.vector,
            ship.acceleration_ship_in_ship.vector,
        )
        if self.check_stroke:
            check_stroke(self.params.legs, lengths)
        platform = PlatformState(pin.SE3(rotation, t), pin.Motion(xi), pin.Motion(xi_dot))
        return Reference(lengths, rates, accelerations, platform)

    def block(
        self,
        rotations_ship_to_world: np.ndarray,
        positions_ship_in_world: np.ndarray,
        twists_ship_in_ship: np.ndarray,
        accelerations_ship_in_ship: np.ndarray,
    ) -> ReferenceBlock:
        """The references of n ship states at once (one compiled pass; a simulator computes a
        block of samples ahead): arrays (n, 3, 3), (n, 3), (n, 6), (n, 6) of the ship's pose,
        body twist and acceleration.

        Raises:
            StrokeLimitError: with ``check_stroke``, a reference leaves the stroke.
        """
        arrays = reference_block_kernel(
            self._base,
            self._top,
            self._rotation_wp,
            self._position_wp,
            np.ascontiguousarray(rotations_ship_to_world, dtype=float),
            np.ascontiguousarray(positions_ship_in_world, dtype=float),
            np.ascontiguousarray(twists_ship_in_ship, dtype=float),
            np.ascontiguousarray(accelerations_ship_in_ship, dtype=float),
        )
        if self.check_stroke:
            for lengths in arrays[4]:
                check_stroke(self.params.legs, lengths)
        return ReferenceBlock(arrays)
