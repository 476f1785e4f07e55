"""The closed-chain Pinocchio model of the platform on a moving ship (constants) and its data.

:class:`StewartModel` holds what does not change during a simulation: the Pinocchio tree built
from the URDF of :mod:`stewart_pin.urdf` with a free-flyer root ``ship_joint`` (the ship, whose
motion is prescribed), the six loop-closure constraints (3D point constraints between each rod
tip and its platform hinge: the spherical joints), the joint index layout, and the mapping from
platform states to tree states. :meth:`StewartModel.create_data` returns the workspace
(:class:`StewartData`), Pinocchio's Model/Data split.

Tree coordinates (``nq = 32``, ``nv = 30``): ship free flyer (7/6), then per leg
``universal_x, universal_y, prismatic`` (the prismatic coordinate is the leg length minus its
neutral length), then the platform free flyer relative to the ship (7/6), whose configuration is
``pose_platform_in_ship`` and whose velocity is the platform's body twist relative to the ship.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ._model_kernels import TreeMapBundle, tree_map_into, tree_map_packed
from .errors import NonFiniteError, UnreachablePoseError
from .kinematics import LegKinematics
from .packed import pack
from .params import PayloadParams, PlatformParams
from .states import PlatformState, ShipState
from .urdf import generate_urdf, leg_base_rotations

_IDENTITY_XYZQUAT = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
_ZERO_TWIST = np.zeros(6)

__all__ = [
    "StewartModel",
    "StewartData",
    "TreeBuffers",
    "TreeMap",
    "TreeState",
]


def payload_inertia(payload: PayloadParams) -> pin.Inertia:
    """The payload as a :class:`pin.Inertia` in the platform frame."""
    return pin.Inertia(
        float(payload.mass),
        np.asarray(payload.com_in_platform),
        np.asarray(payload.inertia_about_com),
    )


@dataclass(frozen=True)
class TreeMap:
    """The platform-to-tree velocity map at one state (see :meth:`StewartModel.tree_map`).

    Attributes:
        q: Tree configuration (ship rows from the ship pose given, identity by default).
        xi: Platform twist (t_dot, omega) in ship axes.
        G: (nv, 6) map, ``v_rel = G xi`` (ship rows zero).
        G_dot: (nv, 6) its time derivative along the motion.
        legs: The leg kinematics at this pose (lengths, unit vectors).
        jacobian: The leg Jacobian J (6x6); jacobian_dot: dJ/dt along the twist.
    """

    q: np.ndarray
    xi: np.ndarray
    G: np.ndarray  # noqa: N815
    G_dot: np.ndarray  # noqa: N815
    legs: LegKinematics
    jacobian: np.ndarray
    jacobian_dot: np.ndarray


class TreeBuffers:
    """Preallocated outputs of :meth:`StewartModel.fill_tree` (the hot paths' tree map).

    Every array is overwritten by the next fill: copy what must outlive it. ``v_rel = G xi``
    and ``drift = G_dot xi`` (ship rows zero) come with the map, and, for the Pinocchio passes
    on the moving ship, ``v_full`` (``v_rel`` with the ship's body twist in its rows),
    ``a_full`` (``drift`` with the ship's acceleration) and ``a_ship_only`` (the ship's
    acceleration alone).

    Attributes:
        q: (nq,) tree configuration. G, G_dot: (nv, 6).
        v_rel, drift, v_full, a_full, a_ship_only: (nv,).
        vectors, units, arms: (6, 3) leg vectors, unit vectors, platform hinge arms (ship axes).
        lengths: (6,) leg lengths [m]. jacobian, jacobian_dot: (6, 6).
        packed: with a model's ``constants`` (:meth:`StewartModel.create_tree_buffers`), the
            :class:`~stewart_pin._model_kernels.TreeMapBundle` these arrays are views of (the
            fill's one compiled call then takes ten arrays, not twenty-nine); else None.
    """

    def __init__(self, nq: int, nv: int, constants: tuple | None = None) -> None:
        """Zeroed buffers; ``constants`` are the model's leading fields of a
        :class:`~stewart_pin._model_kernels.TreeMapBundle` (base ... ship_v0), or None."""
        self.q = np.zeros(nq)
        self.G = np.zeros((nv, 6))  # noqa: N815
        self.G_dot = np.zeros((nv, 6))  # noqa: N815
        self.v_rel = np.zeros(nv)
        self.drift = np.zeros(nv)
        self.v_full = np.zeros(nv)
        self.a_full = np.zeros(nv)
        self.a_ship_only = np.zeros(nv)
        self.vectors = np.zeros((6, 3))
        self.lengths = np.zeros(6)
        self.units = np.zeros((6, 3))
        self.arms = np.zeros((6, 3))
        self.jacobian = np.zeros((6, 6))
        self.jacobian_dot = np.zeros((6, 6))
        self.packed = None
        if constants is not None:
            self.packed, views = pack(TreeMapBundle(
                *constants, self.q, self.G, self.G_dot, self.vectors, self.lengths, self.units,
                self.arms, self.jacobian, self.jacobian_dot, self.v_rel, self.drift,
                self.v_full, self.a_full, self.a_ship_only,
            ))  # fmt: skip
            (self.q, self.G, self.G_dot, self.vectors, self.lengths, self.units, self.arms,
             self.jacobian, self.jacobian_dot, self.v_rel, self.drift, self.v_full, self.a_full,
             self.a_ship_only) = views[len(constants):]  # fmt: skip

    def tree_map(self, xi: np.ndarray, translation: np.ndarray, copy: bool = True) -> TreeMap:
        """The filled buffers as a :class:`TreeMap` of the twist ``xi`` at a pose of
        ``translation`` (copies, unless ``copy`` is False: the map then shares the buffers)."""
        take = np.copy if copy else np.asarray
        legs = LegKinematics(
            take(self.lengths), take(self.units), take(self.vectors), take(self.arms),
            self.arms + translation,
        )  # fmt: skip
        return TreeMap(
            q=take(self.q), xi=xi, G=take(self.G), G_dot=take(self.G_dot), legs=legs,
            jacobian=take(self.jacobian), jacobian_dot=take(self.jacobian_dot),
        )  # fmt: skip


@dataclass(frozen=True)
class TreeState:
    """Configuration, velocity and acceleration of every tree joint (ship included)."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


class StewartData:
    """Workspace for one :class:`StewartModel`: Pinocchio data and the constraint datas."""

    def __init__(self, stewart: StewartModel) -> None:
        self.data = stewart.model.createData()
        self.loop_datas = pin.StdVec_RigidConstraintData()
        for cmodel in stewart.loop_constraints:
            self.loop_datas.append(cmodel.createData())


class StewartModel:
    """Constants of the closed-chain model; build once, share between workspaces.

    Args:
        params: Mechanical parameters (geometry, payload, legs, gravity).

    Attributes:
        params: The parameters the model was built from.
        model: The Pinocchio tree (gravity along the world's +z, which is down).
        loop_constraints: ``StdVec_RigidConstraintModel`` of the six CONTACT_3D loop closures.
        ship_joint_id, platform_joint_id: Joint indices.
        leg_joint_ids: (6, 3) joint indices ``universal_x, universal_y, prismatic`` per leg.
        leg_v_indices: (6, 3) velocity indices of those joints.
        neutral_leg_lengths: (6,) hinge-to-hinge lengths at the neutral pose [m].
        rotations_leg_base_to_ship: (6, 3, 3) universal-joint frames.
    """

    SHIP_JOINT = "ship_joint"
    PLATFORM_JOINT = "platform_joint"

    def __init__(self, params: PlatformParams | None = None) -> None:
        self.params = params or PlatformParams.paper()
        urdf_text = generate_urdf(self.params)
        model = pin.buildModelFromXML(urdf_text, pin.JointModelFreeFlyer(), self.SHIP_JOINT)
        model.gravity = pin.Motion(np.array([0.0, 0.0, self.params.gravity]), np.zeros(3))
        self.model = model
        self.urdf_text = urdf_text
        self.ship_joint_id = model.getJointId(self.SHIP_JOINT)
        self.platform_joint_id = model.getJointId(self.PLATFORM_JOINT)
        names = ("universal_x", "universal_y", "prismatic")
        self.leg_joint_ids = np.array(
            [[model.getJointId(f"leg{k + 1}_{n}") for n in names] for k in range(6)]
        )
        self.leg_q_indices = np.array(
            [[model.idx_qs[int(j)] for j in row] for row in self.leg_joint_ids]
        )
        self.leg_v_indices = np.array(
            [[model.idx_vs[int(j)] for j in row] for row in self.leg_joint_ids]
        )
        self.prismatic_v_indices = self.leg_v_indices[:, 2].copy()
        self.ship_q = slice(model.idx_qs[self.ship_joint_id], model.idx_qs[self.ship_joint_id] + 7)
        self.ship_v = slice(model.idx_vs[self.ship_joint_id], model.idx_vs[self.ship_joint_id] + 6)
        pq, pv = model.idx_qs[self.platform_joint_id], model.idx_vs[self.platform_joint_id]
        self.platform_q = slice(pq, pq + 7)
        self.platform_v = slice(pv, pv + 6)
        self.rod_tip_frame_ids = [model.getFrameId(f"leg{k + 1}_rod_tip") for k in range(6)]
        self.platform_hinge_frame_ids = [
            model.getFrameId(f"platform_hinge{k + 1}") for k in range(6)
        ]
        self.neutral_leg_lengths = self.params.geometry.neutral_leg_lengths()
        self.rotations_leg_base_to_ship = leg_base_rotations(self.params)
        self.loop_constraints = pin.StdVec_RigidConstraintModel()
        for k in range(6):
            prismatic = int(self.leg_joint_ids[k, 2])
            tip = pin.SE3(np.eye(3), np.array([0.0, 0.0, self.neutral_leg_lengths[k]]))
            hinge = pin.SE3(np.eye(3), self.params.geometry.platform_hinges_in_platform[k].copy())
            cmodel = pin.RigidConstraintModel(
                pin.ContactType.CONTACT_3D,
                model,
                prismatic,
                tip,
                self.platform_joint_id,
                hinge,
                pin.LOCAL,
            )
            cmodel.name = f"leg{k + 1}_spherical"
            self.loop_constraints.append(cmodel)

    # ------------------------------------------------------------------ construction helpers
    def create_data(self) -> StewartData:
        """A fresh workspace for this model."""
        return StewartData(self)

    def with_payload(self, payload: PayloadParams) -> StewartModel:
        """The same platform carrying another payload (a new model; this one is unchanged)."""
        return StewartModel(self.params.with_payload(payload))

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def geometry(self):
        return self.params.geometry

    def neutral_pose(self) -> pin.SE3:
        """``pose_platform_in_ship`` at the neutral position ``(I, (0, 0, -h))``."""
        return pin.SE3(np.eye(3), np.array([0.0, 0.0, -self.params.geometry.neutral_height]))

    # ------------------------------------------------------------------ platform -> tree
    def configuration(
        self, pose_platform_in_ship: pin.SE3, pose_ship_in_world: pin.SE3 | None = None
    ) -> np.ndarray:
        """Tree configuration ``q`` in which all six loops close (to rounding, ~1e-15 m).

        Raises:
            NonFiniteError: the pose holds NaN or infinity.
            UnreachablePoseError: a universal joint would have to pass its range.
        """
        return self.tree_map(pose_platform_in_ship, _ZERO_TWIST, pose_ship_in_world).q

    def tree_map(
        self,
        pose_platform_in_ship: pin.SE3,
        twist: pin.Motion | np.ndarray,
        pose_ship_in_world: pin.SE3 | None = None,
    ) -> TreeMap:
        """The linear map from the platform twist to the tree velocity, and its rate.

        Relative to the ship, every tree velocity is ``v_rel = G xi`` with ``xi = (t_dot,
        omega)`` the platform twist in ship axes; accelerations are ``a_rel = G xi_dot +
        G_dot xi``. Per leg ``k``, with ``p`` the rod tip in the leg's base frame
        (``p = Rx(a) Ry(b) (0, 0, L)``) and ``J_leg = [e_x x p, u2 x p, n]`` (``u2 = Rx(a) e_y``):
        ``G_k = J_leg^-1 R_k^T [I, -[r]x]``; the platform free flyer's block is
        ``diag(R^T, R^T)``. ``G_dot`` is differentiated analytically (tests compare it with
        finite differences).

        Raises:
            NonFiniteError: non-finite pose or twist.
            UnreachablePoseError: a universal joint past its range.
        """
        xi = twist.vector if isinstance(twist, pin.Motion) else np.asarray(twist, dtype=float)
        q_ship = (
            _IDENTITY_XYZQUAT
            if pose_ship_in_world is None
            else pin.SE3ToXYZQUAT(pose_ship_in_world)
        )
        return self.tree_map_raw(pose_platform_in_ship, xi, q_ship)

    def tree_map_raw(
        self, pose_platform_in_ship: pin.SE3, xi: np.ndarray, q_ship: np.ndarray
    ) -> TreeMap:
        """:meth:`tree_map` with the twist as an array and the ship as its free-flyer q."""
        xi = np.asarray(xi, dtype=float)
        scratch = self.__dict__.get("_scratch_tree")
        if scratch is None:  # (the model's own buffers, filled and copied out per call)
            scratch = self._scratch_tree = self.create_tree_buffers()
        b = self.fill_tree(
            scratch,
            pose_platform_in_ship.rotation,
            pose_platform_in_ship.translation,
            xi,
            np.asarray(q_ship, dtype=float),
        )
        return b.tree_map(xi, pose_platform_in_ship.translation)  # (copies)

    def create_tree_buffers(self) -> TreeBuffers:
        """Buffers for :meth:`fill_tree` (packed with this model's constants)."""
        geometry = self.params.geometry
        constants = (
            geometry.base_hinges_in_ship, geometry.platform_hinges_in_platform,
            self.rotations_leg_base_to_ship, self.neutral_leg_lengths, self.leg_q_indices,
            self.leg_v_indices, self.platform_q.start, self.platform_v.start, self.ship_v.start,
        )  # fmt: skip
        return TreeBuffers(self.model.nq, self.model.nv, constants)

    def fill_tree(
        self,
        buffers: TreeBuffers,
        rotation_platform_to_ship: np.ndarray,
        translation_platform_in_ship: np.ndarray,
        xi: np.ndarray,
        q_ship: np.ndarray,
        v_ship: np.ndarray = _ZERO_TWIST,
        a_ship: np.ndarray = _ZERO_TWIST,
    ) -> TreeBuffers:
        """:meth:`tree_map_raw` into preallocated buffers (no allocation; one compiled call).

        Also fills ``v_rel = G xi``, ``drift = G_dot xi`` and the velocities and accelerations
        with the ship's body twist ``v_ship`` and acceleration ``a_ship`` (see
        :class:`TreeBuffers`).

        Raises:
            NonFiniteError, UnreachablePoseError: as :meth:`tree_map`.
        """
        # (C-ordered: the loop's buffers are; Pinocchio's rotations are F-ordered, and one
        # layout compiles the kernel once)
        rotation_platform_to_ship = np.ascontiguousarray(rotation_platform_to_ship)
        if buffers.packed is not None:  # (buffers of this model's: one call on ten arrays)
            status = tree_map_packed(buffers.packed, rotation_platform_to_ship,
                                     translation_platform_in_ship, xi, q_ship, v_ship, a_ship)
            if status:
                _raise_for_status(status, _homogeneous(rotation_platform_to_ship,
                                  translation_platform_in_ship), xi, q_ship)  # fmt: skip
            return buffers
        geometry = self.params.geometry
        status = tree_map_into(
            geometry.base_hinges_in_ship,
            geometry.platform_hinges_in_platform,
            self.rotations_leg_base_to_ship,
            self.neutral_leg_lengths,
            rotation_platform_to_ship,
            translation_platform_in_ship,
            xi,
            q_ship,
            self.leg_q_indices,
            self.leg_v_indices,
            self.platform_q.start,
            self.platform_v.start,
            buffers.q,
            buffers.G,
            buffers.G_dot,
            buffers.vectors,
            buffers.lengths,
            buffers.units,
            buffers.arms,
            buffers.jacobian,
            buffers.jacobian_dot,
            buffers.v_rel,
            buffers.drift,
            v_ship,
            a_ship,
            self.ship_v.start,
            buffers.v_full,
            buffers.a_full,
            buffers.a_ship_only,
        )
        if status:
            _raise_for_status(status, _homogeneous(rotation_platform_to_ship,
                              translation_platform_in_ship), xi, q_ship)  # fmt: skip
        return buffers

    def tree_state(self, platform: PlatformState, ship: ShipState | None = None) -> TreeState:
        """Every tree joint's q, v, a for a platform state relative to the ship and a ship state.

        ``v = v_ship + G xi`` and ``a = a_ship + G xi_dot + G_dot xi`` with the map of
        :meth:`tree_map`; the ship's rows carry the ship's free-flyer velocity and acceleration.
        """
        ship = ship or ShipState.at_rest()
        xi_dot = platform.acceleration.vector
        if not np.all(np.isfinite(xi_dot)):
            raise NonFiniteError("platform acceleration holds a non-finite value")
        tmap = self.tree_map(
            platform.pose_platform_in_ship, platform.twist, ship.pose_ship_in_world
        )
        v = tmap.G @ tmap.xi
        a = tmap.G @ xi_dot + tmap.G_dot @ tmap.xi
        v[self.ship_v] = ship.twist_ship_in_ship.vector
        a[self.ship_v] = ship.acceleration_ship_in_ship.vector
        return TreeState(tmap.q, v, a)

    # ------------------------------------------------------------------ tree -> platform
    def platform_state(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray | None = None
    ) -> PlatformState:
        """The platform's state relative to the ship read from a tree state."""
        pose = pin.XYZQUATToSE3(q[self.platform_q])
        rotation = pose.rotation
        v_body = v[self.platform_v.start : self.platform_v.start + 3]
        w_body = v[self.platform_v.start + 3 : self.platform_v.stop]
        twist = pin.Motion(rotation @ v_body, rotation @ w_body)
        if a is None:
            return PlatformState(pose, twist)
        a_body = a[self.platform_v.start : self.platform_v.start + 3]
        alpha_body = a[self.platform_v.start + 3 : self.platform_v.stop]
        acceleration = pin.Motion(
            rotation @ (a_body + np.cross(w_body, v_body)), rotation @ alpha_body
        )
        return PlatformState(pose, twist, acceleration)

    def leg_lengths_from_q(self, q: np.ndarray) -> np.ndarray:
        """Hinge-to-hinge leg lengths read from the prismatic coordinates [m]."""
        return q[self.leg_q_indices[:, 2]] + self.neutral_leg_lengths

    # ------------------------------------------------------------------ loop residuals
    def loop_residuals(
        self,
        stewart_data: StewartData,
        q: np.ndarray,
        v: np.ndarray | None = None,
        a: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Loop-closure residuals from Pinocchio's own computations, each (6, 3), world axes.

        Position: the constraint models' ``calc`` (``c1Mc2`` translation, rod tip to hinge) [m].
        Velocity: the constraint Jacobian (``pin.getConstraintsJacobian``) times ``v`` [m/s].
        Acceleration: the difference of the two points' classical accelerations
        (``pin.getFrameClassicalAcceleration``) [m/s^2].
        """
        model, data = self.model, stewart_data.data
        v_ = np.zeros(model.nv) if v is None else v
        a_ = np.zeros(model.nv) if a is None else a
        pin.forwardKinematics(model, data, q, v_, a_)
        pin.updateFramePlacements(model, data)
        position = np.empty((6, 3))
        for k, (cmodel, cdata) in enumerate(
            zip(self.loop_constraints, stewart_data.loop_datas, strict=True)
        ):
            cmodel.calc(model, data, cdata)
            position[k] = cdata.oMc1.rotation @ cdata.c1Mc2.translation
        velocity = acceleration = None
        if v is not None:
            pin.computeJointJacobians(model, data, q)
            jac = pin.getConstraintsJacobian(
                model, data, self.loop_constraints, stewart_data.loop_datas
            )
            velocity = (jac @ v).reshape(6, 3)
        if a is not None:
            frame = pin.LOCAL_WORLD_ALIGNED
            acceleration = np.array(
                [
                    pin.getFrameClassicalAcceleration(model, data, tip, frame).linear
                    - pin.getFrameClassicalAcceleration(model, data, hinge, frame).linear
                    for tip, hinge in zip(
                        self.rod_tip_frame_ids, self.platform_hinge_frame_ids, strict=True
                    )
                ]
            )
        return position, velocity, acceleration


def _homogeneous(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """The 4x4 homogeneous matrix of a pose (for an error message)."""
    homogeneous = np.eye(4)
    homogeneous[:3, :3] = rotation
    homogeneous[:3, 3] = translation
    return homogeneous


def _raise_for_status(status: int, homogeneous: np.ndarray, xi, q_ship: np.ndarray) -> None:
    """The error for a tree-map kernel's status (1: non-finite, 2: unreachable)."""
    if status == 1:
        raise NonFiniteError(
            f"platform pose or twist holds a non-finite value:\n{homogeneous}\n"
            f"{np.asarray(xi).tolist()}"
        )
    if status == 2:
        raise UnreachablePoseError(
            "a leg would turn its universal joint past its range (|angle| <= 1.2 rad)"
        )
    raise NonFiniteError(f"ship pose holds a non-finite value: {np.asarray(q_ship).tolist()}")
