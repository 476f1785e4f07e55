"""Kinematics of the platform relative to the ship: IK, leg Jacobian and its rate, FK.

All quantities are in the ship frame (z down) unless their name says otherwise. A platform pose
is a :class:`pin.SE3` ``pose_platform_in_ship``; its twist is the paper's ``(t_dot, omega)`` in
ship axes (see :mod:`stewart_pin.states`). Leg ``i`` runs from base hinge ``B_i`` (ship frame) to
upper hinge ``A_i`` (platform frame):

* Eq. (2): ``l_vec_i = t + R A_i - B_i``, length ``l_i = |l_vec_i|``, unit vector ``n_i``.
* Eq. (4): ``l_dot = J (t_dot, omega)`` with row ``J_i = [n_i^T, (R A_i x n_i)^T]``. The paper
  prints the angular block as ``-(R A_i x L_n)^T``: with ``omega`` the platform's angular
  velocity, ``d/dt(R A_i) = omega x R A_i`` and ``n . (omega x r) = omega . (r x n)``, so the sign
  here is the right one (the tests check it against finite differences).

The hot functions avoid ``np.cross`` (slow on tiny arrays) and allocate little.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ._kinematics_kernels import leg_lengths_into, legs_into, legs_kernel
from .errors import (
    ForwardKinematicsError,
    NonFiniteError,
    SingularityError,
    StrokeLimitError,
)

__all__ = [
    "LegKinematics",
    "inverse_kinematics",
    "leg_jacobian",
    "leg_jacobian_at",
    "leg_jacobian_derivative",
    "legs_and_jacobians",
    "ForwardKinematicsResult",
    "forward_kinematics",
    "check_stroke",
    "check_conditioning",
    "integrate_pose",
    "difference_pose",
    "DEFAULT_MAX_CONDITION",
    # the compiled kernels (stewart_pin._kinematics_kernels)
    "legs_kernel",
    "legs_into",
    "leg_lengths_into",
]

_ZERO_TWIST = np.zeros(6)

DEFAULT_MAX_CONDITION = 1e4
"""cond(J) above which a pose is treated as singular (the neutral pose of the paper's layout
has cond(J) near 6; the workspace the paper uses stays below 20)."""


def _cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of two (N, 3) arrays (much faster than np.cross for small N)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _hinges(geometry):
    return geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform


@dataclass(frozen=True)
class LegKinematics:
    """The legs at one platform pose (all in the ship frame).

    Attributes:
        lengths: Hinge-to-hinge leg lengths l_i [m], shape (6,).
        unit_vectors: n_i, base to top, shape (6, 3).
        vectors: l_vec_i [m], shape (6, 3).
        arms: R A_i, the upper hinges relative to the platform origin in ship axes [m], (6, 3).
        upper_hinges_in_ship: t + R A_i [m], shape (6, 3).
    """

    lengths: np.ndarray
    unit_vectors: np.ndarray
    vectors: np.ndarray
    arms: np.ndarray
    upper_hinges_in_ship: np.ndarray

    def jacobian(self) -> np.ndarray:
        """Leg Jacobian J (6x6): l_dot = J (t_dot, omega)."""
        jac = np.empty((6, 6))
        jac[:, :3] = self.unit_vectors
        jac[:, 3:] = _cross_rows(self.arms, self.unit_vectors)
        return jac


def _legs(
    geometry, rotation_platform_to_ship: np.ndarray, translation: np.ndarray
) -> LegKinematics:
    # (C-ordered, as every caller of legs_kernel passes it: Pinocchio's rotations are
    # F-ordered, another array type, which would compile the kernel a second time)
    vectors, lengths, units, arms, _, _ = legs_kernel(
        geometry.base_hinges_in_ship,
        geometry.platform_hinges_in_platform,
        np.ascontiguousarray(rotation_platform_to_ship, dtype=float),
        np.asarray(translation, dtype=float),
        _ZERO_TWIST,
    )
    return LegKinematics(lengths, units, vectors, arms, arms + translation)


def legs_and_jacobians(geometry, pose_platform_in_ship: pin.SE3, twist: np.ndarray):
    """Fast path: ``(LegKinematics, J, dJ/dt)`` in one compiled pass (no stroke check).

    Raises:
        NonFiniteError: non-finite pose or twist.
    """
    _check_pose(pose_platform_in_ship)
    xi = np.asarray(twist, dtype=float)
    if not np.all(np.isfinite(xi)):
        raise NonFiniteError(f"platform twist holds a non-finite value: {xi.tolist()}")
    translation = pose_platform_in_ship.translation
    vectors, lengths, units, arms, jac, jac_dot = legs_kernel(
        geometry.base_hinges_in_ship,
        geometry.platform_hinges_in_platform,
        np.ascontiguousarray(pose_platform_in_ship.rotation),  # (see _legs)
        translation,
        xi,
    )
    return LegKinematics(lengths, units, vectors, arms, arms + translation), jac, jac_dot


def _check_pose(pose: pin.SE3) -> None:
    if not np.all(np.isfinite(pose.homogeneous)):
        raise NonFiniteError(f"platform pose holds a non-finite value:\n{pose.homogeneous}")


def inverse_kinematics(geometry, pose_platform_in_ship: pin.SE3) -> LegKinematics:
    """Eq. (2) and (14): leg vectors, lengths and unit vectors for a platform pose.

    No stroke check here: see :func:`check_stroke` (the reference generator uses both).

    Raises:
        NonFiniteError: the pose holds NaN or infinity.
    """
    _check_pose(pose_platform_in_ship)
    return _legs(geometry, pose_platform_in_ship.rotation, pose_platform_in_ship.translation)


def leg_jacobian_at(geometry, rotation_platform_to_ship, translation) -> np.ndarray:
    """Leg Jacobian J (6x6) at a pose given by its rotation and translation."""
    return _legs(
        geometry, np.asarray(rotation_platform_to_ship), np.asarray(translation)
    ).jacobian()


def leg_jacobian(geometry, pose_platform_in_ship: pin.SE3) -> np.ndarray:
    """Eq. (4): J (6x6) such that l_dot = J (t_dot, omega), twist in ship axes."""
    return inverse_kinematics(geometry, pose_platform_in_ship).jacobian()


def leg_jacobian_derivative(legs: LegKinematics, twist: pin.Motion | np.ndarray) -> np.ndarray:
    """dJ/dt (6x6) along a motion with platform twist ``(t_dot, omega)`` in ship axes.

    With ``r_i = R A_i`` and ``n_i = l_vec_i / l_i``: ``r_dot = omega x r``,
    ``l_vec_dot = t_dot + omega x r``, ``n_dot = (l_vec_dot - n (n . l_vec_dot)) / l``, and
    ``d/dt (r x n) = r_dot x n + r x n_dot``.
    """
    xi = twist.vector if isinstance(twist, pin.Motion) else np.asarray(twist, dtype=float)
    v, w = xi[:3], xi[3:]
    w_rows = np.broadcast_to(w, legs.arms.shape)
    arms_dot = _cross_rows(w_rows, legs.arms)
    vectors_dot = arms_dot + v
    along = np.einsum("ij,ij->i", legs.unit_vectors, vectors_dot)
    units_dot = (vectors_dot - legs.unit_vectors * along[:, None]) / legs.lengths[:, None]
    jac_dot = np.empty((6, 6))
    jac_dot[:, :3] = units_dot
    jac_dot[:, 3:] = _cross_rows(arms_dot, legs.unit_vectors) + _cross_rows(legs.arms, units_dot)
    return jac_dot


def check_stroke(legs_params, lengths: np.ndarray) -> None:
    """Raise :class:`StrokeLimitError` if a leg length leaves ``[length_min, length_max]``."""
    lengths = np.asarray(lengths, dtype=float)
    if not np.all(np.isfinite(lengths)):
        raise NonFiniteError(f"leg lengths hold a non-finite value: {lengths.tolist()}")
    bad = np.flatnonzero((lengths < legs_params.length_min) | (lengths > legs_params.length_max))
    if bad.size:
        detail = ", ".join(f"leg {i + 1}: {lengths[i]:.4f} m" for i in bad)
        raise StrokeLimitError(
            f"{detail} outside the stroke [{legs_params.length_min}, {legs_params.length_max}] m",
            leg_lengths=lengths,
            legs=bad,
        )


def check_conditioning(jacobian: np.ndarray, max_condition: float = DEFAULT_MAX_CONDITION) -> float:
    """cond(J); raise :class:`SingularityError` above ``max_condition``."""
    cond = float(np.linalg.cond(jacobian))
    if not np.isfinite(cond) or cond > max_condition:
        raise SingularityError(
            f"the leg Jacobian is singular or ill-conditioned here: cond(J) = {cond:.3g} "
            f"(allowed up to {max_condition:.3g})"
        )
    return cond


def integrate_pose(pose_platform_in_ship: pin.SE3, delta: np.ndarray) -> pin.SE3:
    """Move a pose by ``delta = (dt, dtheta)`` in ship axes (the twist convention of J).

    ``t' = t + dt`` and ``R' = exp(dtheta) R``: the exact integral over unit time of a constant
    twist in this convention, for the translation of the origin and the rotation.
    """
    delta = np.asarray(delta, dtype=float)
    rotation = pin.exp3(delta[3:]) @ pose_platform_in_ship.rotation
    return pin.SE3(rotation, pose_platform_in_ship.translation + delta[:3])


def difference_pose(pose_a: pin.SE3, pose_b: pin.SE3) -> np.ndarray:
    """``delta`` such that ``integrate_pose(pose_a, delta) == pose_b``."""
    return np.concatenate(
        [
            pose_b.translation - pose_a.translation,
            pin.log3(pose_b.rotation @ pose_a.rotation.T),
        ]
    )


@dataclass(frozen=True)
class ForwardKinematicsResult:
    """What the forward kinematics found.

    Attributes:
        pose_platform_in_ship: The assembly found.
        converged: Whether the residual met the tolerance.
        iterations: Newton iterations used.
        residual: Largest leg-length error at the pose returned [m].
        rejected: Why a pose that meets the tolerance was not accepted (the rule it broke:
            the base-plane side or the conditioning), ``""`` otherwise.
    """

    pose_platform_in_ship: pin.SE3
    converged: bool
    iterations: int
    residual: float
    rejected: str = ""


ASSEMBLIES = ("above", "any")
"""Assembly rules of :func:`forward_kinematics`: ``"above"``, every upper hinge above the base
plane (z < 0 in the z-down ship frame), as the ship platform is built; ``"any"``, either side
(a general 6-6 platform's assembly modes come in mirror pairs through the base plane when both
hinge sets are planar, and some have legs crossing it)."""


def _assembly_rule(legs: LegKinematics, jac: np.ndarray, assembly: str, max_condition: float):
    """``""`` if the pose is an acceptable assembly, else the rule it breaks."""
    cond = float(np.linalg.cond(jac))
    if not cond < max_condition:
        return (
            f"the leg Jacobian is ill-conditioned there: cond(J) = {cond:.3g} >= "
            f"max_condition {max_condition:.3g} (a singular assembly)"
        )
    if assembly == "above":
        heights = legs.upper_hinges_in_ship[:, 2]
        if heights.max() >= 0.0:
            leg = int(np.argmax(heights))
            return (
                f"upper hinge {leg + 1} is at z = {heights[leg]:.4g} m, not above the base "
                "plane (z < 0, ship frame z down); pass assembly='any' to accept assemblies "
                "on either side"
            )
    return ""


def forward_kinematics(
    geometry,
    leg_lengths: np.ndarray,
    guess: pin.SE3 | None = None,
    *,
    tolerance: float = 1e-12,
    max_iterations: int = 50,
    max_condition: float = DEFAULT_MAX_CONDITION,
    raise_on_failure: bool = True,
    assembly: str = "above",
) -> ForwardKinematicsResult:
    """Platform pose from six leg lengths by Newton's method on SE3, from a guess.

    Each step solves ``J delta = l - IK(pose)`` and moves the pose by :func:`integrate_pose`;
    steps are limited to 0.2 m and 0.3 rad so that a far guess does not jump to a mirror
    assembly through a singularity. Converged means every leg's length error is at most
    ``tolerance`` [m] at a pose whose Jacobian's condition number is below ``max_condition``
    and that obeys the ``assembly`` rule (:data:`ASSEMBLIES`): ``"above"`` (the default, as the
    ship platform requires) accepts only poses with every upper hinge above the base plane,
    ``"any"`` either side. A pose that meets the tolerance but breaks a rule is not an answer;
    the error (or the result's ``rejected``) says which rule.

    Raises:
        NonFiniteError: the leg lengths hold NaN or infinity.
        ForwardKinematicsError: no convergence (unless ``raise_on_failure`` is False), a
            converged pose rejected by a rule (named), or the iteration met a singular
            Jacobian. The message gives the residual and iterations.
    """
    if assembly not in ASSEMBLIES:
        raise ForwardKinematicsError(f"assembly {assembly!r} is not one of {list(ASSEMBLIES)}")
    target = np.asarray(leg_lengths, dtype=float)
    if target.shape != (6,):
        raise ForwardKinematicsError(f"expected six leg lengths, got shape {target.shape}")
    if not np.all(np.isfinite(target)):
        raise NonFiniteError(f"leg lengths hold a non-finite value: {target.tolist()}")
    if guess is None:
        guess = pin.SE3(np.eye(3), np.array([0.0, 0.0, -geometry.neutral_height]))
    _check_pose(guess)
    pose = guess
    residual = np.inf
    iterations = 0
    rejected = ""
    history: list[float] = []  # the residual at each iteration [m]
    for iterations in range(max_iterations + 1):
        legs = inverse_kinematics(geometry, pose)
        error = target - legs.lengths
        residual = float(np.abs(error).max())
        history.append(residual)
        jac = legs.jacobian()
        if residual <= tolerance:
            rejected = _assembly_rule(legs, jac, assembly, max_condition)
            if not rejected:
                return ForwardKinematicsResult(pose, True, iterations, residual)
            break
        if iterations == max_iterations:
            break
        try:
            delta = np.linalg.solve(jac, error)
        except np.linalg.LinAlgError:
            raise ForwardKinematicsError(
                f"singular Jacobian after {iterations} iterations (residual {residual:.3g} m)"
            ) from None
        scale = min(
            1.0,
            0.2 / max(np.linalg.norm(delta[:3]), 1e-300),
            0.3 / max(np.linalg.norm(delta[3:]), 1e-300),
        )
        pose = integrate_pose(pose, scale * delta)
    result = ForwardKinematicsResult(pose, False, iterations, residual, rejected)
    if raise_on_failure and rejected:
        raise ForwardKinematicsError(
            f"forward kinematics converged (residual {residual:.3g} m after {iterations} "
            f"iterations) to a pose it rejects: {rejected}"
        )
    if raise_on_failure:
        raise ForwardKinematicsError(
            f"forward kinematics did not converge: {_why_not_converged(history)}; residual "
            f"{residual:.3g} m after {iterations} iterations (tolerance {tolerance:.1e} m)"
        )
    return result


def _why_not_converged(history: list[float]) -> str:
    """Why Newton's iteration stopped short, from its residuals [m]: it diverged (ended above
    where it started, or non-finite), it was still converging when the step limit stopped it
    (the residual fell at each of the last three iterations), or it stalled."""
    first, last = history[0], history[-1]
    if not np.isfinite(last) or last > first:
        return (
            f"it diverged (the residual grew from {first:.3g} m to {last:.3g} m): try a closer "
            "guess"
        )
    tail = history[-4:]
    if len(tail) >= 2 and all(b < a for a, b in zip(tail[:-1], tail[1:], strict=True)):
        return (
            f"the step limit stopped it while the residual still fell ({tail[0]:.3g} to "
            f"{last:.3g} m over the last {len(tail) - 1} iterations): raise max_iterations, or "
            "give a closer guess"
        )
    return (
        f"it stalled (the residual {first:.3g} m at the start, {last:.3g} m at the step limit, "
        "no longer falling): the lengths may have no assembly near the guess; try a closer one"
    )
