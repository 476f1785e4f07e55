"""Closed-chain dynamics of the platform on a moving ship (section 2.2 of the paper).

Everything is computed by Pinocchio on the tree of :mod:`stewart_pin.model` and projected onto
the platform's six relative degrees of freedom through the loop-closure map ``G`` of
:meth:`StewartModel.tree_map` (``v_rel = G xi``; Kane's method / the principle of virtual work:
loop-closure forces do no work along ``G``).

Task space (Eq. 5, our signs): with ``xi = (t_dot, omega)`` in ship axes,

    M_p xi_dot + C_p xi + G_p + h_b = J^T f

* ``M_p = G^T M_rr G``, ``M_rr`` the relative-joint block of the tree's mass matrix (``crba``);
* ``C_p = G^T M_rr G_dot + G^T C_rr G``, ``C_rr`` Pinocchio's Coriolis matrix of the relative
  motion alone (``computeCoriolisMatrix`` with the ship's velocity rows zero), so that
  ``M_p_dot - 2 C_p`` is skew-symmetric;
* ``G_p = G^T g_r(q)`` the gravity force the actuators must supply (it depends on the ship's
  orientation). The paper writes ``-G_p``: its G is minus ours;
* ``h_b = G^T [rnea_r(q, v, (a_ship, 0)) - rnea_r(q, v_rel, 0)]``: everything the ship's motion
  adds (the paper's ``M_b qdd_b + C_b qd_b``), one vector, from one RNEA pass: the motion
  without the ship is ``rnea_r(q, v_rel, 0) = C_rr v_rel + g_r`` from the other two passes;
* ``f`` the six actuator forces along the legs (positive pushes the platform away from the
  base), and ``J`` the leg Jacobian.

Joint (leg-length) space (Eq. 6 / 8): with ``l_dot = J xi``,
``M_l = J^-T M_p J^-1``, ``C_l = J^-T (C_p - M_p J^-1 J_dot) J^-1``, ``G_l = J^-T G_p``,
``h_l = J^-T h_b``, and ``M_l l_ddot + C_l l_dot + G_l + h_l = f``.

Inverse dynamics needs one RNEA: ``f = J^-T G^T rnea_r(q, v, a)``. Forward dynamics solves the
task-space equation for ``xi_dot`` (:meth:`StewartDynamics.forward_dynamics`), or, as an
independent second way, Pinocchio's ``constraintDynamics`` with the six loop closures and the
ship's motion imposed by a 6D constraint on the ship joint
(:meth:`StewartDynamics.constrained_forward_dynamics`), which also returns the force at every
spherical joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ._dynamics_kernels import mass_bias_kernel, projection_kernel
from .errors import DynamicsError, NonFiniteError, SingularityError
from .model import StewartModel, TreeMap
from .params import PayloadParams
from .states import PlatformState, ShipState

__all__ = [
    "StewartDynamics",
    "TaskSpaceTerms",
    "JointSpaceTerms",
    "ConstrainedDynamicsResult",
    "payload_parameters",
]


def payload_parameters(payload: PayloadParams) -> np.ndarray:
    """Pinocchio's 10 dynamic parameters of the payload about the platform origin.

    ``(m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz)`` with the inertia taken
    about the platform frame's origin (``pin.Inertia.toDynamicParameters``).
    """
    inertia = pin.Inertia(
        float(payload.mass),
        np.asarray(payload.com_in_platform),
        np.asarray(payload.inertia_about_com),
    )
    return inertia.toDynamicParameters()


@dataclass(frozen=True)
class TaskSpaceTerms:
    """Eq. (5) at one state: ``M xi_dot + C xi + gravity + coupling = J^T f`` (SI units).

    Attributes:
        mass: M_p (6x6) [kg, kg m, kg m^2 blocks].
        coriolis: C_p (6x6).
        gravity: G_p (6,) [N, N m], what the actuators must supply against gravity.
        coupling: h_b (6,), the ship's motion's contribution (paper: M_b qdd_b + C_b qd_b).
        jacobian: J (6x6), ``l_dot = J xi``.
        jacobian_dot: dJ/dt (6x6).
        tree: The tree map at this state.
    """

    mass: np.ndarray
    coriolis: np.ndarray
    gravity: np.ndarray
    coupling: np.ndarray
    jacobian: np.ndarray
    jacobian_dot: np.ndarray
    tree: TreeMap


@dataclass(frozen=True)
class JointSpaceTerms:
    """Eq. (6) / (8): ``M l_ddot + C l_dot + gravity + coupling = f`` in leg space (SI).

    Attributes:
        mass: M_l (6x6) [kg].
        coriolis: C_l (6x6) [kg/s].
        gravity: G_l (6,) [N].
        coupling: h_l (6,) [N].
        leg_lengths: l (6,) [m].
        leg_rates: l_dot (6,) [m/s].
        jacobian: J (6x6); jacobian_dot: dJ/dt.
    """

    mass: np.ndarray
    coriolis: np.ndarray
    gravity: np.ndarray
    coupling: np.ndarray
    leg_lengths: np.ndarray
    leg_rates: np.ndarray
    jacobian: np.ndarray
    jacobian_dot: np.ndarray


@dataclass(frozen=True)
class ConstrainedDynamicsResult:
    """Pinocchio's constrained forward dynamics at one state.

    Attributes:
        a: Tree acceleration (nv,).
        platform_acceleration: (t_ddot, omega_dot) in ship axes.
        spherical_joint_forces: (6, 3) force of each loop constraint [N], in the constraint's
            LOCAL frame (rod-tip frame), as Pinocchio reports it.
        ship_wrench: (6,) the wrench the ship exerts on the mechanism through its joint, in the
            ship frame (linear [N], angular [N m]).
    """

    a: np.ndarray
    platform_acceleration: np.ndarray
    spherical_joint_forces: np.ndarray
    ship_wrench: np.ndarray


_AT_REST = ShipState.at_rest()


def _check(name: str, array: np.ndarray) -> None:
    if not np.all(np.isfinite(array)):
        raise NonFiniteError(f"{name} holds a non-finite value: {np.asarray(array).tolist()}")


def _relative_blocks(stewart: StewartModel) -> np.ndarray:
    """The diagonal blocks ``(start, size)`` of the relative joints (each leg, the platform),
    checked against Pinocchio's mass matrix: the projections skip the entries between blocks,
    which must be exactly zero (the legs and the platform hang from the ship separately)."""
    blocks = [(int(rows[0]), 3) for rows in stewart.leg_v_indices]
    blocks.append((stewart.platform_v.start, 6))
    model = stewart.model
    data = model.createData()
    q = stewart.configuration(stewart.neutral_pose())
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    rng = np.random.default_rng(0)
    v = rng.normal(size=model.nv)
    v[stewart.ship_v] = 0.0
    coriolis = pin.computeCoriolisMatrix(model, data, q, v)
    for rows in stewart.leg_v_indices:
        if rows.tolist() != list(range(int(rows[0]), int(rows[0]) + 3)):
            raise DynamicsError("a leg's joints do not have contiguous velocity indices")
    inside = np.zeros((model.nv, model.nv), dtype=bool)
    for start, size in blocks:
        inside[start : start + size, start : start + size] = True
    relative = np.zeros_like(inside)
    relative[stewart.ship_v.stop :, stewart.ship_v.stop :] = True
    outside = relative & ~inside
    if np.any(mass[outside] != 0.0) or np.any(coriolis[outside] != 0.0):
        raise DynamicsError("the relative mass matrix is not block diagonal per leg and platform")
    if inside.sum() != sum(size * size for _, size in blocks):
        raise DynamicsError("the leg and platform blocks overlap")
    return np.array(blocks, dtype=np.int64)


class StewartDynamics:
    """Dynamics of one :class:`StewartModel` (owns its Pinocchio workspace; not thread-safe)."""

    def __init__(self, stewart: StewartModel) -> None:
        self.stewart = stewart
        self.model = stewart.model
        self.data = stewart.model.createData()
        nv = self.model.nv
        self._rel = slice(stewart.ship_v.stop, nv)  # legs and platform: contiguous after the ship
        self._ship = stewart.ship_v
        self._zero_nv = np.zeros(nv)
        self._prismatic = stewart.prismatic_v_indices
        self.tree = stewart.create_tree_buffers()
        """The tree map of the last hot-path evaluation (overwritten by the next)."""
        self._no_gravity = np.zeros(nv)  # (tree_terms without gravity returns it: not written)
        self._terms_matrices = np.zeros((5, 6, 6))  # M_p, C_p, M_l, C_l, J^-1
        self._terms_vectors = np.zeros((4, 6))
        self._blocks = _relative_blocks(stewart)
        self._platform_joint = stewart.platform_joint_id
        # constrained dynamics: six loop closures + the ship joint held to the prescribed motion
        self._cmodels = pin.StdVec_RigidConstraintModel()
        for cmodel in stewart.loop_constraints:
            self._cmodels.append(cmodel)
        ship_constraint = pin.RigidConstraintModel(
            pin.ContactType.CONTACT_6D,
            self.model,
            stewart.ship_joint_id,
            pin.SE3.Identity(),
            0,
            pin.SE3.Identity(),
            pin.LOCAL,
        )
        ship_constraint.name = "ship_motion"
        self._cmodels.append(ship_constraint)
        self._cdatas = pin.StdVec_RigidConstraintData()
        for cmodel in self._cmodels:
            self._cdatas.append(cmodel.createData())
        self._cdata_ship = self._cdatas[6]
        self._cdata_loops = [self._cdatas[k] for k in range(6)]
        self._constraint_data = self.model.createData()
        pin.initConstraintDynamics(self.model, self._constraint_data, self._cmodels, self._cdatas)
        self.proximal_settings = pin.ProximalSettings(1e-14, 1e-12, 3)

    # ------------------------------------------------------------------ helpers
    def _rnea_along(
        self, platform: PlatformState, ship: ShipState | None
    ) -> tuple[TreeMap, np.ndarray]:
        """The tree map and ``rnea(q, v, a)`` of the tree moving with ``platform`` on ``ship``
        (``self.data`` then holds that pass, e.g. for the body regressors)."""
        ship = ship or _AT_REST
        tmap = self.stewart.tree_map(
            platform.pose_platform_in_ship, platform.twist, ship.pose_ship_in_world
        )
        xi_dot = platform.acceleration.vector
        _check("platform acceleration", xi_dot)
        v = self._full_velocity(tmap, ship)
        a = tmap.G @ xi_dot + tmap.G_dot @ tmap.xi
        a[self._ship] = ship.acceleration_ship_in_ship.vector
        return tmap, pin.rnea(self.model, self.data, tmap.q, v, a)

    def _full_velocity(self, tmap: TreeMap, ship: ShipState) -> np.ndarray:
        v = tmap.G @ tmap.xi
        v[self._ship] = ship.twist_ship_in_ship.vector
        return v

    # ------------------------------------------------------------------ task space
    def _projected(self, pose_platform_in_ship, twist, ship, joint_space: bool):
        """The public path of :meth:`terms_raw`: a fresh :class:`TreeMap` with the terms."""
        ship = ship or _AT_REST
        xi = twist.vector if isinstance(twist, pin.Motion) else np.asarray(twist, dtype=float)
        out = self.terms_raw(
            pose_platform_in_ship.rotation,
            pose_platform_in_ship.translation,
            xi,
            pin.SE3ToXYZQUAT(ship.pose_ship_in_world),
            ship.twist_ship_in_ship.vector,
            ship.acceleration_ship_in_ship.vector,
            joint_space,
        )
        tmap = self.tree.tree_map(xi, pose_platform_in_ship.translation)
        return tmap, tuple(array.copy() for array in out)

    def tree_terms(
        self,
        rotation_platform_to_ship: np.ndarray,
        translation_platform_in_ship: np.ndarray,
        xi: np.ndarray,
        q_ship: np.ndarray,
        v_ship: np.ndarray,
        a_ship: np.ndarray,
        separate_gravity: bool = True,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The Pinocchio passes of :meth:`terms_raw`: the tree map into :attr:`tree`, then
        ``(crba(q), C(q, v_rel), g(q), rnea(q, v, (a_ship, 0)))`` on the whole tree (what
        :func:`~stewart_pin._dynamics_kernels.projection_kernel` projects).

        With ``separate_gravity=False`` the third entry is zeros (one Pinocchio pass fewer):
        the projected coupling ``h`` then holds ``G + h``, for a caller that only needs the
        sum (the adaptive robust controller).
        """
        model, data = self.model, self.data
        b = self.stewart.fill_tree(
            self.tree, rotation_platform_to_ship, translation_platform_in_ship, xi, q_ship,
            v_ship, a_ship,
        )  # fmt: skip
        q = b.q
        mass = pin.crba(model, data, q)
        coriolis = pin.computeCoriolisMatrix(model, data, q, b.v_rel)
        if separate_gravity:
            gravity = pin.computeGeneralizedGravity(model, data, q)
        else:
            gravity = self._no_gravity
        with_ship = pin.rnea(model, data, q, b.v_full, b.a_ship_only)
        return mass, coriolis, gravity, with_ship

    @property
    def blocks(self) -> np.ndarray:
        """(n, 2) diagonal blocks ``(start, size)`` of the relative joints (see
        :func:`~stewart_pin._dynamics_kernels.projection_kernel`)."""
        return self._blocks

    @property
    def projection_buffers(self) -> tuple[np.ndarray, np.ndarray]:
        """``(matrices (5, 6, 6), vectors (4, 6))`` that :meth:`terms_raw` fills (see
        :func:`~stewart_pin._dynamics_kernels.projection_kernel`: M_p, C_p, M_l, C_l, J^-1 and
        G_p, h_p, G_l, h_l), for a compiled caller that runs the projection itself."""
        return self._terms_matrices, self._terms_vectors

    def terms_raw(
        self,
        rotation_platform_to_ship: np.ndarray,
        translation_platform_in_ship: np.ndarray,
        xi: np.ndarray,
        q_ship: np.ndarray,
        v_ship: np.ndarray,
        a_ship: np.ndarray,
        joint_space: bool = True,
    ) -> tuple:
        """Task- and leg-space terms from raw arrays (the controllers' hot path).

        ``q_ship`` is the ship's free-flyer configuration (x, y, z, qx, qy, qz, qw), ``v_ship``
        and ``a_ship`` its body twist and acceleration. Returns ``(M_p, C_p, G_p, h_p, M_l, C_l,
        G_l, h_l)``, the leg-space ones zero unless ``joint_space``: views of buffers that the
        next call overwrites (copy what must outlive it), as are the tree map in :attr:`tree`
        and ``J^-1`` (in :attr:`projection_buffers`, when ``joint_space``).

        Pinocchio passes: one CRBA, one Coriolis matrix, one generalized gravity, one RNEA (the
        motion without the ship, ``rnea_r(q, v_rel, 0) = C_rr v_rel + g_r``, is formed from the
        first two); the projections run in one compiled kernel.

        Raises:
            NonFiniteError, UnreachablePoseError: a bad state.
            SingularityError: a singular leg Jacobian.
        """
        mass, coriolis, gravity, with_ship = self.tree_terms(
            rotation_platform_to_ship, translation_platform_in_ship, xi, q_ship, v_ship, a_ship
        )
        b = self.tree
        matrices, vectors = self._terms_matrices, self._terms_vectors
        ok = projection_kernel(
            b.G,
            b.G_dot,
            mass,
            coriolis,
            gravity,
            with_ship,
            b.v_rel,
            b.jacobian,
            b.jacobian_dot,
            joint_space,
            self._blocks,
            matrices,
            vectors,
        )
        if not ok:
            raise SingularityError("the leg Jacobian is singular at this pose")
        return (matrices[0], matrices[1], vectors[0], vectors[1], matrices[2], matrices[3],
                vectors[2], vectors[3])  # fmt: skip

    def task_space_terms(
        self,
        pose_platform_in_ship: pin.SE3,
        twist: pin.Motion | np.ndarray,
        ship: ShipState | None = None,
    ) -> TaskSpaceTerms:
        """M_p, C_p, G_p and the ship-coupling vector at a state (see the module docstring).

        Pinocchio passes: one CRBA, one Coriolis matrix, one generalized gravity, one RNEA
        (:meth:`tree_terms`); the projections through ``G`` run in one compiled kernel.
        """
        tmap, (mass_p, coriolis_p, gravity_p, coupling_p, *_) = self._projected(
            pose_platform_in_ship, twist, ship, False
        )
        return TaskSpaceTerms(
            mass=mass_p,
            coriolis=coriolis_p,
            gravity=gravity_p,
            coupling=coupling_p,
            jacobian=tmap.jacobian,
            jacobian_dot=tmap.jacobian_dot,
            tree=tmap,
        )

    # ------------------------------------------------------------------ joint space
    def joint_space_terms(
        self,
        pose_platform_in_ship: pin.SE3,
        twist: pin.Motion | np.ndarray,
        ship: ShipState | None = None,
    ) -> JointSpaceTerms:
        """M_l, C_l, G_l and the coupling vector in leg space (Eq. 6 / 8)."""
        tmap, out = self._projected(pose_platform_in_ship, twist, ship, True)
        return JointSpaceTerms(
            mass=out[4],
            coriolis=out[5],
            gravity=out[6],
            coupling=out[7],
            leg_lengths=tmap.legs.lengths,
            leg_rates=tmap.jacobian @ tmap.xi,
            jacobian=tmap.jacobian,
            jacobian_dot=tmap.jacobian_dot,
        )

    # ------------------------------------------------------------------ inverse dynamics
    def inverse_dynamics(
        self, platform: PlatformState, ship: ShipState | None = None
    ) -> np.ndarray:
        """The six actuator forces [N] that produce a platform trajectory on a moving ship.

        ``f = J^-T G^T rnea_r(q, v, a)`` with the tree state of :meth:`StewartModel.tree_state`.
        """
        tmap, tau = self._rnea_along(platform, ship)
        wrench = tmap.G[self._rel].T @ tau[self._rel]
        return np.linalg.solve(tmap.jacobian.T, wrench)

    # ------------------------------------------------------------------ forward dynamics
    def forward_dynamics(
        self,
        pose_platform_in_ship: pin.SE3,
        twist: pin.Motion | np.ndarray,
        forces: np.ndarray,
        ship: ShipState | None = None,
    ) -> np.ndarray:
        """Platform acceleration (t_ddot, omega_dot) in ship axes for given actuator forces [N].

        Solves ``M_p xi_dot = J^T f - b_p`` with the terms of :meth:`mass_and_bias` (one RNEA
        and one CRBA). Use :meth:`StewartModel.tree_state` for every tree joint's
        acceleration.

        Raises:
            NonFiniteError: non-finite forces or state.
            DynamicsError: a singular mass matrix.
        """
        ship = ship or _AT_REST
        forces = np.asarray(forces, dtype=float)
        _check("actuator forces", forces)
        xi = twist.vector if isinstance(twist, pin.Motion) else np.asarray(twist, dtype=float)
        mass_inv, bias, tmap = self.mass_and_bias(
            pose_platform_in_ship,
            xi,
            pin.SE3ToXYZQUAT(ship.pose_ship_in_world),
            ship.twist_ship_in_ship.vector,
            ship.acceleration_ship_in_ship.vector,
        )
        return mass_inv @ (tmap.jacobian.T @ forces - bias)

    def mass_and_bias(
        self,
        pose_platform_in_ship: pin.SE3,
        xi: np.ndarray,
        q_ship: np.ndarray,
        v_ship: np.ndarray,
        a_ship: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, TreeMap]:
        """``(M_p^-1, b_p, tree map)`` with ``M_p xi_dot + b_p = J^T f`` (the simulator's path).

        ``b_p = G^T rnea_r(q, v, a_ship + G_dot xi)`` holds Coriolis, gravity and the ship
        coupling in one RNEA pass; one CRBA gives ``M_p``, inverted in a compiled kernel. The
        ship enters as raw free-flyer vectors (``q_ship`` as x, y, z, qx, qy, qz, qw; body twist
        and its derivative) to skip building a ShipState.

        Raises:
            DynamicsError: a singular task-space mass matrix.
        """
        mass_inv, bias_p = self.mass_and_bias_raw(
            pose_platform_in_ship.rotation, pose_platform_in_ship.translation, xi, q_ship, v_ship,
            a_ship,
        )  # fmt: skip
        tmap = self.tree.tree_map(np.asarray(xi, dtype=float), pose_platform_in_ship.translation)
        return mass_inv, bias_p, tmap

    def mass_and_bias_raw(
        self,
        rotation_platform_to_ship: np.ndarray,
        translation_platform_in_ship: np.ndarray,
        xi: np.ndarray,
        q_ship: np.ndarray,
        v_ship: np.ndarray,
        a_ship: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`mass_and_bias` from raw arrays, without the tree map (the simulator's hot
        path: one compiled tree map into :attr:`tree`, one RNEA, one CRBA, one compiled
        projection)."""
        mass, bias = self.tree_mass_and_bias(
            rotation_platform_to_ship, translation_platform_in_ship, xi, q_ship, v_ship, a_ship
        )
        mass_inv, bias_p, ok = mass_bias_kernel(self.tree.G, mass, bias, self._blocks)
        if not ok:
            raise DynamicsError("singular task-space mass matrix")
        return mass_inv, bias_p

    def tree_mass_and_bias(
        self,
        rotation_platform_to_ship: np.ndarray,
        translation_platform_in_ship: np.ndarray,
        xi: np.ndarray,
        q_ship: np.ndarray,
        v_ship: np.ndarray,
        a_ship: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The Pinocchio passes of :meth:`mass_and_bias_raw`: the tree map into :attr:`tree`,
        then ``(crba(q), rnea(q, v, a_ship + G_dot xi))`` on the whole tree (what
        :func:`~stewart_pin._dynamics_kernels.mass_bias_kernel` projects)."""
        self.stewart.fill_tree(
            self.tree, rotation_platform_to_ship, translation_platform_in_ship, xi, q_ship,
            v_ship, a_ship,
        )  # fmt: skip
        return self.tree_mass_and_bias_mapped()

    def tree_mass_and_bias_mapped(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`tree_mass_and_bias`'s Pinocchio passes on :attr:`tree` as it is filled (by
        :meth:`~stewart_pin.model.StewartModel.fill_tree`, or by the compiled loop's interval
        kernel at its stop for the pass): ``(crba(q), rnea(q, v_full, a_full))``."""
        model, data, b = self.model, self.data, self.tree
        bias = pin.rnea(model, data, b.q, b.v_full, b.a_full)
        mass = pin.crba(model, data, b.q)
        return mass, bias

    def constrained_forward_dynamics(
        self,
        q: np.ndarray,
        v: np.ndarray,
        forces: np.ndarray,
        ship: ShipState | None = None,
    ) -> ConstrainedDynamicsResult:
        """Pinocchio's ``constraintDynamics`` with the loops closed and the ship's motion imposed.

        ``q, v`` are a full tree state (ship rows included; they must agree with ``ship``'s
        pose and twist). The ship joint is held by a 6D constraint whose desired acceleration is
        the ship's acceleration; the actuator forces act on the prismatic joints.
        """
        ship = ship or _AT_REST
        forces = np.asarray(forces, dtype=float)
        _check("actuator forces", forces)
        _check("configuration", q)
        _check("velocity", v)
        tau = self._zero_nv.copy()
        tau[self._prismatic] = forces
        # the ship joint's frame coincides with the contact frame: its desired acceleration,
        # in LOCAL coordinates, is the free-flyer acceleration itself
        self._cdata_ship.contact_acceleration_desired = pin.Motion(
            ship.acceleration_ship_in_ship.vector
        )
        a = pin.constraintDynamics(
            self.model,
            self._constraint_data,
            q,
            v,
            tau,
            self._cmodels,
            self._cdatas,
            self.proximal_settings,
        )
        lam = self._constraint_data.lambda_c
        spherical = lam[:18].reshape(6, 3).copy()
        ship_wrench = lam[18:24].copy()
        pv = self.stewart.platform_v
        pose = pin.XYZQUATToSE3(q[self.stewart.platform_q])
        w_body, v_body = v[pv.start + 3 : pv.stop], v[pv.start : pv.start + 3]
        a_body = a[pv.start : pv.start + 3]
        platform_acc = np.concatenate(
            [
                pose.rotation @ (a_body + np.cross(w_body, v_body)),
                pose.rotation @ a[pv.start + 3 : pv.stop],
            ]
        )
        return ConstrainedDynamicsResult(a.copy(), platform_acc, spherical, ship_wrench)

    # ------------------------------------------------------------------ payload regressor
    def payload_regressor(
        self, platform: PlatformState, ship: ShipState | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Leg-space regressor of the payload: ``f = f_rest + Y theta`` (``theta`` 10-vector).

        Returns ``(Y, f_rest)``: ``Y`` (6x10) maps the payload's dynamic parameters
        (:func:`payload_parameters`, about the platform origin, platform axes) to the actuator
        forces that carry it; ``f_rest`` (6,) is what the legs' own bodies need. The model's
        own payload is removed from ``f_rest``, so the split is exact for any payload.
        """
        tmap, tau = self._rnea_along(platform, ship)
        body = pin.jointBodyRegressor(self.model, self.data, self._platform_joint)  # (6, 10)
        rotation = platform.pose_platform_in_ship.rotation
        wrench_body_to_ship = np.zeros((6, 6))
        wrench_body_to_ship[:3, :3] = rotation
        wrench_body_to_ship[3:, 3:] = rotation
        jac_inv_t = np.linalg.inv(tmap.jacobian.T)
        regressor = jac_inv_t @ wrench_body_to_ship @ body
        theta_model = self.model.inertias[self._platform_joint].toDynamicParameters()
        total = jac_inv_t @ (tmap.G[self._rel].T @ tau[self._rel])
        return regressor, total - regressor @ theta_model
