"""Checks of the structural properties of a mechanical model (Property 1 and 2 of the paper).

Usable on any model that supplies a mass matrix ``M(x)``, a Coriolis matrix ``C(x, v)`` and a
way to move along the velocity (``integrate(x, v, h)``): an open-chain Pinocchio model
(:func:`pinocchio_functions`), the closed chain in task space or in leg space
(:func:`stewart_task_space_functions`, :func:`stewart_joint_space_functions`).

* Property 1 (Eq. 12): M symmetric positive definite, with bounds ``m1 |z|^2 <= z^T M z <=
  m2 |z|^2`` (the extreme eigenvalues).
* Property 2 (Eq. 13): ``dM/dt - 2C`` skew-symmetric. ``dM/dt`` is computed independently of C,
  by central finite differences of M along the motion: ``(M(x(h)) - M(x(-h))) / 2h``.

The reported residuals are relative: ``|M - M^T| / |M|`` and ``|N + N^T| / |dM/dt|`` with
``N = dM/dt - 2C`` (Frobenius norms).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

__all__ = [
    "PropertyReport",
    "check_properties",
    "pinocchio_functions",
    "stewart_task_space_functions",
    "stewart_joint_space_functions",
]


@dataclass(frozen=True)
class PropertyReport:
    """Residuals of Property 1 and Property 2 at one state.

    Attributes:
        symmetry_residual: |M - M^T|_F / |M|_F.
        min_eigenvalue: m1 of Eq. (12) (smallest eigenvalue of M).
        max_eigenvalue: m2 of Eq. (12).
        skew_residual: |N + N^T|_F / |dM/dt|_F with N = dM/dt - 2C.
        mdot_norm: |dM/dt|_F (the scale the skew residual is relative to).
        tolerance_symmetry, tolerance_skew: The tolerances used for the verdicts.
    """

    symmetry_residual: float
    min_eigenvalue: float
    max_eigenvalue: float
    skew_residual: float
    mdot_norm: float
    tolerance_symmetry: float
    tolerance_skew: float

    @property
    def positive_definite(self) -> bool:
        return self.min_eigenvalue > 0.0

    @property
    def property_1(self) -> bool:
        """Symmetric positive definite."""
        return self.symmetry_residual <= self.tolerance_symmetry and self.positive_definite

    @property
    def property_2(self) -> bool:
        """dM/dt - 2C skew-symmetric."""
        return self.skew_residual <= self.tolerance_skew

    @property
    def ok(self) -> bool:
        return self.property_1 and self.property_2


def check_properties(
    mass: Callable[[Any], np.ndarray],
    coriolis: Callable[[Any, np.ndarray], np.ndarray],
    integrate: Callable[[Any, np.ndarray, float], Any],
    state: Any,
    velocity: np.ndarray,
    *,
    step: float = 1e-6,
    tolerance_symmetry: float = 1e-12,
    tolerance_skew: float = 1e-6,
) -> PropertyReport:
    """Property 1 and 2 at ``state`` moving with ``velocity``.

    The default ``tolerance_skew`` of 1e-6 (relative) sits far above the central-difference
    error of dM/dt (about ``step^2 |d3M|`` plus rounding ``eps |M| / step``, ~1e-9 relative
    here) and far below what a wrong C gives (order one).
    """
    velocity = np.asarray(velocity, dtype=float)
    m = mass(state)
    norm_m = np.linalg.norm(m)
    symmetry = float(np.linalg.norm(m - m.T) / norm_m)
    eig = np.linalg.eigvalsh(0.5 * (m + m.T))
    m_plus = mass(integrate(state, velocity, step))
    m_minus = mass(integrate(state, velocity, -step))
    m_dot = (m_plus - m_minus) / (2.0 * step)
    n = m_dot - 2.0 * coriolis(state, velocity)
    mdot_norm = float(np.linalg.norm(m_dot))
    skew = float(np.linalg.norm(n + n.T) / max(mdot_norm, 1e-300))
    return PropertyReport(
        symmetry_residual=symmetry,
        min_eigenvalue=float(eig[0]),
        max_eigenvalue=float(eig[-1]),
        skew_residual=skew,
        mdot_norm=mdot_norm,
        tolerance_symmetry=tolerance_symmetry,
        tolerance_skew=tolerance_skew,
    )


def pinocchio_functions(model: pin.Model):
    """(mass, coriolis, integrate) for an open-chain Pinocchio model, state = q."""
    data = model.createData()

    def mass(q):
        m = pin.crba(model, data, q).copy()
        return np.triu(m) + np.triu(m, 1).T

    def coriolis(q, v):
        return pin.computeCoriolisMatrix(model, data, q, v).copy()

    def integrate(q, v, h):
        return pin.integrate(model, q, v * h)

    return mass, coriolis, integrate


def _integrate_pose(pose_and_ship, xi, h):
    from .kinematics import integrate_pose

    pose, ship = pose_and_ship
    return integrate_pose(pose, xi * h), ship


def stewart_task_space_functions(dynamics):
    """(mass, coriolis, integrate) of the closed chain in task space; state = (pose, ship)."""

    def mass(state):
        pose, ship = state
        return dynamics.task_space_terms(pose, np.zeros(6), ship).mass

    def coriolis(state, xi):
        pose, ship = state
        return dynamics.task_space_terms(pose, xi, ship).coriolis

    return mass, coriolis, _integrate_pose


def stewart_joint_space_functions(dynamics):
    """(mass, coriolis, integrate) of the closed chain in leg space; state = (pose, ship).

    The velocity is the leg rates ``l_dot``; the pose moves with ``xi = J^-1 l_dot``.
    """
    from .kinematics import leg_jacobian

    geometry = dynamics.stewart.params.geometry

    def mass(state):
        pose, ship = state
        return dynamics.joint_space_terms(pose, np.zeros(6), ship).mass

    def coriolis(state, l_dot):
        pose, ship = state
        xi = np.linalg.solve(leg_jacobian(geometry, pose), l_dot)
        return dynamics.joint_space_terms(pose, xi, ship).coriolis

    def integrate(state, l_dot, h):
        pose, ship = state
        xi = np.linalg.solve(leg_jacobian(geometry, pose), l_dot)
        return _integrate_pose((pose, ship), xi, h)

    return mass, coriolis, integrate
