"""The plant's continuous-time model and its linearisation at an operating point.

State (36): the platform's pose relative to the ship as a perturbation ``delta`` on the manifold
(``pose = integrate_pose(pose_0, delta)``: translation in ship axes [m], then the rotation
vector of ``R R_0^T`` in ship axes [rad]), the twist ``xi`` (t_dot [m/s], omega [rad/s], ship
axes), the hydraulic state (P1, P2 [Pa], spool [mA], spool rate [mA/s], six legs each). Inputs:
the six valve commands [mA] and the ship's coordinates ``q, q', q''`` (18; see
:mod:`.operating_point`). The rates are those the simulator integrates
(:class:`~stewart_pin.dynamics.StewartDynamics` mass and bias, leg Jacobian,
:meth:`~stewart_pin.hydraulics.HydraulicPlant.derivative`):

    delta' = xi (exact at rest: the rotation's correction is second order),
    M_p xi' + b_p = J^T f(P, l, l'),   hydraulics' = h(state, l - l_min, J xi, u).

Exact rows: ``d delta' / d xi = I`` and the spool rows (linear in the spool states and the
command). Everything else by central differences with a per-column step sweep
(:mod:`.finite_differences`), about the scales in :data:`STATE_SCALES`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..dynamics import StewartDynamics
from ..hydraulics import HydraulicPlant
from ..kinematics import integrate_pose
from ..model import StewartModel
from ..simulation.spec import RunSpec
from ..states import ShipState
from .finite_differences import FiniteDifference, jacobian
from .operating_point import Equilibrium, OperatingPoint, equilibrium, friction_params

__all__ = [
    "PlantModel",
    "PlantLinearisation",
    "STATE_NAMES",
    "N_PLANT",
    "P1",
    "P2",
    "POSE",
    "SPOOL",
    "STATE_SCALES",
]

N_PLANT = 36
POSE, TWIST, HYD = slice(0, 6), slice(6, 12), slice(12, 36)
P1, P2, SPOOL, SPOOL_RATE = slice(12, 18), slice(18, 24), slice(24, 30), slice(30, 36)

_DOF = ("x", "y", "z", "rx", "ry", "rz")
STATE_NAMES: tuple[str, ...] = (
    *(f"pose.{d}" for d in _DOF),
    *(f"twist.{d}" for d in _DOF),
    *(f"P1.leg{i + 1}" for i in range(6)),
    *(f"P2.leg{i + 1}" for i in range(6)),
    *(f"spool.leg{i + 1}" for i in range(6)),
    *(f"spool_rate.leg{i + 1}" for i in range(6)),
)
"""Names of the plant's 36 states."""
SHIP_INPUT_NAMES: tuple[str, ...] = tuple(
    f"{kind}{d}" for kind in ("q.", "qd.", "qdd.") for d in ("x", "y", "z", "roll", "pitch", "yaw")
)

STATE_SCALES = np.concatenate(
    [
        np.full(3, 1e-3), np.full(3, 1e-3),  # pose [m, rad]
        np.full(3, 1e-3), np.full(3, 1e-3),  # twist [m/s, rad/s]
        np.full(12, 1e5),  # pressures [Pa]
        np.full(6, 1e-2), np.full(6, 1.0),  # spool [mA], spool rate [mA/s]
    ]
)  # fmt: skip
"""Typical sizes of the state perturbations; the sweep multiplies them by 1e-1 ... 1e-5. The
twist's scale keeps the steps far below the friction's 5 mm/s, the spool's below the holding
current (the valve's critical centre has a kink at zero opening)."""
INPUT_SCALES = np.full(6, 1e-2)
SHIP_SCALES = np.full(18, 1e-3)


def residual_pose(pose_ship_in_world: pin.SE3, pose_platform_in_ship: pin.SE3, target: pin.SE3):
    """The residual the simulator records: the platform's world position minus the target's
    (world axes) [m] and roll, pitch, yaw of ``R_target^T R`` [rad]."""
    pose = pose_ship_in_world * pose_platform_in_ship
    out = np.empty(6)
    out[:3] = pose.translation - target.translation
    out[3:] = pin.rpy.matrixToRpy(target.rotation.T @ pose.rotation)
    return out


@dataclass(frozen=True)
class PlantLinearisation:
    """``x' = A x + B_u u + B_w w`` about an equilibrium (see the module docstring).

    Attributes:
        A: (36, 36). B_u: (36, 6), per mA. B_w: (36, 18), per ship coordinate, rate and
            acceleration.
        C_residual: (6, 36), D_residual: (6, 18): the residual (:func:`residual_pose`).
        equilibrium: The operating point's rest state.
        rate_at_rest: (36,) the nonlinear rates at the equilibrium (should be ~0).
        differences: The finite-difference Jacobians (steps and error estimates).
    """

    A: np.ndarray
    B_u: np.ndarray
    B_w: np.ndarray
    C_residual: np.ndarray
    D_residual: np.ndarray
    equilibrium: Equilibrium
    rate_at_rest: np.ndarray
    differences: dict[str, FiniteDifference]


class PlantModel:
    """The plant's rates at a perturbed state, for one run spec and operating point.

    Args:
        spec: The run spec (platform, plant payload, hydraulics, step).
        point: The operating point.
    """

    def __init__(self, spec: RunSpec, point: OperatingPoint | None = None) -> None:
        self.spec = spec
        self.point = point or OperatingPoint()
        self.stewart = StewartModel(spec.platform.with_payload(spec.plant_payload))
        self.dynamics = StewartDynamics(self.stewart)
        self.hydraulics = HydraulicPlant(spec.hydraulics)
        self.equilibrium = equilibrium(spec, self.point, self.dynamics, self.hydraulics)
        # the friction's slope of the chosen regime (the rest state is the same: v = 0)
        self._rates_plant = HydraulicPlant(friction_params(spec.hydraulics, self.point.friction))
        self._length_min = spec.platform.legs.length_min
        self.target = pin.SE3(
            np.eye(3), np.array([0.0, 0.0, -spec.platform.geometry.neutral_height])
        )

    # ------------------------------------------------------------------ perturbed states
    def state_at(self, x: np.ndarray) -> tuple[pin.SE3, np.ndarray, np.ndarray]:
        """(pose, twist, hydraulic state) of the perturbation ``x`` (36,)."""
        eq = self.equilibrium
        pose = integrate_pose(eq.pose_platform_in_ship, x[POSE])
        return pose, np.array(x[TWIST]), eq.hydraulics + x[HYD]

    def ship_at(self, w: np.ndarray) -> ShipState:
        """The ship state of the perturbation ``w`` = (dq, q', q'') (18,)."""
        return self.point.ship_state(w[:6], w[6:12], w[12:18])

    def legs(self, pose: pin.SE3, xi: np.ndarray):
        """(lengths, rates, J) of the legs."""
        from ..kinematics import legs_and_jacobians

        legs, jac, _ = legs_and_jacobians(self.spec.platform.geometry, pose, xi)
        return legs.lengths, jac @ xi, jac

    def rates(self, x: np.ndarray, u: np.ndarray, w: np.ndarray) -> np.ndarray:
        """The (36,) rate of the perturbation ``x`` under command ``u`` [mA] and ship ``w``."""
        pose, xi, hyd = self.state_at(x)
        ship = self.ship_at(w)
        mass_inv, bias, tmap = self.dynamics.mass_and_bias(
            pose,
            xi,
            pin.SE3ToXYZQUAT(ship.pose_ship_in_world),
            ship.twist_ship_in_ship.vector,
            ship.acceleration_ship_in_ship.vector,
        )
        jac = tmap.jacobian
        lengths = tmap.legs.lengths
        dhyd, force = self._rates_plant.derivative(
            hyd, lengths - self._length_min, jac @ xi, np.asarray(u, dtype=float)
        )
        out = np.empty(N_PLANT)
        out[POSE] = xi
        out[TWIST] = mass_inv @ (jac.T @ force - bias)
        out[HYD] = dhyd
        return out

    def residual(self, x: np.ndarray, w: np.ndarray) -> np.ndarray:
        """The (6,) residual of :func:`residual_pose` at the perturbation."""
        pose, _, _ = self.state_at(x)
        return residual_pose(self.ship_at(w).pose_ship_in_world, pose, self.target)

    # ------------------------------------------------------------------ linearisation
    def linearise(self) -> PlantLinearisation:
        """The Jacobians about the equilibrium (see the module docstring)."""
        x0, w0 = np.zeros(N_PLANT), np.zeros(18)
        u0 = np.array(self.equilibrium.hold_current, dtype=float)

        def moved(size, j, h):
            e = np.zeros(size)
            e[j] = h
            return e

        fx = jacobian(lambda j, h: self.rates(moved(N_PLANT, j, h), u0, w0), STATE_SCALES)
        fu = jacobian(lambda j, h: self.rates(x0, u0 + moved(6, j, h), w0), INPUT_SCALES)
        fw = jacobian(lambda j, h: self.rates(x0, u0, moved(18, j, h)), SHIP_SCALES)
        gx = jacobian(lambda j, h: self.residual(moved(N_PLANT, j, h), w0), STATE_SCALES)
        gw = jacobian(lambda j, h: self.residual(x0, moved(18, j, h)), SHIP_SCALES)
        A, B_u = fx.matrix.copy(), fu.matrix.copy()
        # exact rows: the pose moves with the twist; the spool is a linear second-order lag
        A[POSE, :] = 0.0
        A[POSE, TWIST] = np.eye(6)
        B_u[POSE, :] = 0.0
        p = self.spec.hydraulics
        A[SPOOL, :] = 0.0
        A[SPOOL_RATE, :] = 0.0
        B_u[SPOOL, :] = 0.0
        B_u[SPOOL_RATE, :] = 0.0
        if p.spool_dynamics:
            w = 2.0 * np.pi * p.spool_bandwidth
            A[SPOOL, SPOOL_RATE] = np.eye(6)
            A[SPOOL_RATE, SPOOL] = -(w**2) * np.eye(6)
            A[SPOOL_RATE, SPOOL_RATE] = -2.0 * p.spool_damping * w * np.eye(6)
            B_u[SPOOL_RATE, :] = w**2 * np.eye(6)
        return PlantLinearisation(
            A=A,
            B_u=B_u,
            B_w=fw.matrix,
            C_residual=gx.matrix,
            D_residual=gw.matrix,
            equilibrium=self.equilibrium,
            rate_at_rest=self.rates(x0, u0, w0),
            differences={"A": fx, "B_u": fu, "B_w": fw, "C": gx, "D": gw},
        )
