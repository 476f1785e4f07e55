"""The operating point of a linearisation: the ship at rest in a given attitude, the platform on
its reference, the oil holding the load.

The ship's six coordinates ``q = (x, y, z, roll, pitch, yaw)`` [m, rad] (those of the ship-motion
sources, :mod:`stewart_pin.ship.motion`, about the point ``centre`` of the ship frame) are held
at ``ship_coordinates``; the platform sits where the reference generator puts it (the world pose
of the neutral platform when the ship is level), at rest; the chamber pressures are the ones
that hold the actuator forces of that pose (:meth:`HydraulicPlant.hold_state`), the spools at
the current that makes up the leakage. A tilted or heaved ship is how a pose other than neutral
is chosen.

``friction`` says how the cylinder friction ``F = b v + F_c tanh(v / v_s)`` is linearised:

* ``"rest"``: its slope at ``v = 0``, ``b + F_c / v_s`` (the exact linearisation of the model;
  valid while the piston speeds stay well below ``v_s``, 5 mm/s by default);
* ``"sliding"``: the slope while the piston slides, ``b`` (the Coulomb part is a force of fixed
  sign then; what a small oscillation on top of a ship-driven leg motion sees);
* a number ``sigma`` [m/s]: the Gaussian equivalent linearisation for a zero-mean piston speed
  of standard deviation ``sigma`` (offshore practice for drag-like terms):
  ``b + F_c / v_s E[sech^2(v / v_s)]``, which tends to ``b + sqrt(2 / pi) F_c / sigma`` for
  ``sigma >> v_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import OperatingPointError, StewartPinError
from ..hydraulics import HydraulicPlant
from ..hydraulics.params import HydraulicParams
from ..kinematics import check_conditioning, check_stroke, leg_jacobian
from ..reference import ReferenceGenerator
from ..ship.motion import state_from_coordinates
from ..simulation.spec import RunSpec
from ..states import ShipState

__all__ = ["OperatingPoint", "Equilibrium", "equilibrium", "friction_params"]

_FRICTION_MODES = ("rest", "sliding")


@dataclass(frozen=True)
class OperatingPoint:
    """Where to linearise (see the module docstring).

    Attributes:
        ship_coordinates: The ship's (x, y, z, roll, pitch, yaw) at rest [m, rad].
        centre: The point of the ship frame the coordinates refer to [m].
        friction: ``"rest"``, ``"sliding"`` or a piston-speed standard deviation [m/s].
    """

    ship_coordinates: tuple[float, ...] = (0.0,) * 6
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    friction: str | float = "rest"

    def __post_init__(self) -> None:
        q = np.asarray(self.ship_coordinates, dtype=float).reshape(-1)
        if q.shape != (6,) or not np.isfinite(q).all():
            raise OperatingPointError(
                f"ship_coordinates: expected six finite numbers (m, rad), got "
                f"{self.ship_coordinates!r}"
            )
        c = np.asarray(self.centre, dtype=float).reshape(-1)
        if c.shape != (3,) or not np.isfinite(c).all():
            raise OperatingPointError(f"centre: expected three finite numbers (m), got {c}")
        object.__setattr__(self, "ship_coordinates", tuple(float(v) for v in q))
        object.__setattr__(self, "centre", tuple(float(v) for v in c))
        f = self.friction
        if isinstance(f, str):
            if f not in _FRICTION_MODES:
                raise OperatingPointError(
                    f"friction: {f!r} is not one of {_FRICTION_MODES} or a piston-speed "
                    "standard deviation in m/s"
                )
        elif isinstance(f, bool) or not isinstance(f, (int, float)) or not (
            math.isfinite(f) and f > 0.0
        ):
            raise OperatingPointError(
                f"friction: a piston-speed standard deviation must be a positive number of m/s, "
                f"got {f!r}"
            )

    def ship_state(self, dq=None, dqd=None, dqdd=None) -> ShipState:
        """The ship state at the coordinates plus ``dq`` moving at ``dqd``, ``dqdd``."""
        q = np.asarray(self.ship_coordinates) + (0.0 if dq is None else np.asarray(dq))
        zero = np.zeros(6)
        return state_from_coordinates(
            q, zero if dqd is None else dqd, zero if dqdd is None else dqdd, self.centre
        )


def _sech2_mean(sigma: float, v_s: float) -> float:
    """E[sech^2(v / v_s)] for v ~ N(0, sigma^2): the trapezoid rule over +-8 sigma with a
    spacing of a fortieth of the narrower of the two widths (both integrands resolved; a
    Gauss-Hermite rule misses the sech^2 spike once sigma >> v_s)."""
    width = min(sigma, v_s) / 40.0
    v = np.linspace(-8.0 * sigma, 8.0 * sigma, int(16.0 * sigma / width) + 1)
    u = np.minimum(np.abs(v) / v_s, 350.0)  # (cosh overflows past ~710)
    density = np.exp(-0.5 * (v / sigma) ** 2) / (sigma * math.sqrt(2.0 * math.pi))
    f = density / np.cosh(u) ** 2
    return float((v[1] - v[0]) * (f.sum() - 0.5 * (f[0] + f[-1])))


def friction_params(hydraulics: HydraulicParams, friction: str | float) -> HydraulicParams:
    """Hydraulic parameters whose friction at ``v = 0`` has the slope the mode asks for.

    ``"rest"``: unchanged. Otherwise the Coulomb part is dropped and the viscous coefficient
    carries the equivalent slope (see the module docstring); only the slope at the operating
    point (at rest) matters to the linearisation.
    """
    if friction == "rest":
        return hydraulics
    b, fc = hydraulics.viscous_friction, hydraulics.coulomb_friction
    vs = hydraulics.friction_velocity
    extra = 0.0 if friction == "sliding" else fc / vs * _sech2_mean(float(friction), vs)
    return hydraulics.replace(viscous_friction=b + extra, coulomb_friction=0.0)


@dataclass(frozen=True)
class Equilibrium:
    """The plant at rest at an operating point.

    Attributes:
        ship: The ship's state (at rest).
        pose_platform_in_ship: The platform's pose.
        hydraulics: The (24,) hydraulic state (P1, P2, spool, spool rate).
        forces: The actuator forces holding the pose [N].
        leg_lengths: The legs' lengths [m].
        hold_current: The valve currents holding the load [mA].
    """

    ship: ShipState
    pose_platform_in_ship: pin.SE3
    hydraulics: np.ndarray
    forces: np.ndarray
    leg_lengths: np.ndarray
    hold_current: np.ndarray


def equilibrium(spec: RunSpec, point: OperatingPoint, dynamics, plant: HydraulicPlant):
    """The plant's rest state at ``point`` (``dynamics``: a StewartDynamics of the plant model).

    Raises:
        OperatingPointError: the pose is out of the stroke or singular, or the valves cannot
            hold its load at rest.
    """
    ship = point.ship_state()
    generator = ReferenceGenerator(spec.platform, check_stroke=False)
    desired = generator.platform_state(ship)
    pose = desired.pose_platform_in_ship
    lengths = generator(ship).leg_lengths
    try:
        check_stroke(spec.platform.legs, lengths)
        check_conditioning(leg_jacobian(spec.platform.geometry, pose))
        forces = dynamics.inverse_dynamics(desired, ship)
        hyd, u_hold = plant.hold_state(forces, lengths - spec.platform.legs.length_min)
    except StewartPinError as failure:
        raise OperatingPointError(
            f"the operating point (ship at {list(point.ship_coordinates)} m, rad) is outside "
            f"the workspace: {failure}"
        ) from failure
    return Equilibrium(ship, pose, hyd, np.asarray(forces), np.asarray(lengths), u_hold)
