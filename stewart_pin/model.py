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

from .errors import NonFiniteError, UnreachablePoseError
from .kinematics import LegKinematics, inverse_kinematics
from .params import PayloadParams, PlatformParams
from .states import PlatformState, ShipState
from .urdf import generate_urdf, leg_base_rotations

__all__ = ["StewartModel", "StewartData", "TreeState", "payload_inertia"]


def payload_inertia(payload: PayloadParams) -> pin.Inertia:
    """The payload as a :class:`pin.Inertia` in the platform frame."""
    return pin.Inertia(
        float(payload.mass),
        np.asarray(payload.com_in_platform),
        np.asarray(payload.inertia_about_com),
    )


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
    def _leg_angles(self, legs: LegKinematics):
        """Universal-joint angles and the leg vectors in each leg's base frame."""
        # d_k = R_k^T l_vec_k, batched
        d = np.einsum("kji,kj->ki", self.rotations_leg_base_to_ship, legs.vectors)
        angle_x = np.arctan2(-d[:, 1], d[:, 2])
        angle_y = np.arctan2(d[:, 0], np.hypot(d[:, 1], d[:, 2]))
        return d, angle_x, angle_y

    def configuration(
        self, pose_platform_in_ship: pin.SE3, pose_ship_in_world: pin.SE3 | None = None
    ) -> np.ndarray:
        """Tree configuration ``q`` in which all six loops close (to rounding, ~1e-15 m).

        Raises:
            NonFiniteError: the pose holds NaN or infinity.
            UnreachablePoseError: a universal joint would have to pass 90 deg.
        """
        legs = inverse_kinematics(self.params.geometry, pose_platform_in_ship)
        return self._configuration(legs, pose_platform_in_ship, pose_ship_in_world)

    def _configuration(self, legs, pose_platform_in_ship, pose_ship_in_world) -> np.ndarray:
        d, angle_x, angle_y = self._leg_angles(legs)
        if np.any(d[:, 2] <= 0.0) or np.any(np.abs(angle_y) > 1.2):
            raise UnreachablePoseError(
                "a leg would turn its universal joint past its range (|angle| <= 1.2 rad)"
            )
        q = np.empty(self.model.nq)
        q[self.ship_q] = pin.SE3ToXYZQUAT(pose_ship_in_world or pin.SE3.Identity())
        q[self.leg_q_indices[:, 0]] = angle_x
        q[self.leg_q_indices[:, 1]] = angle_y
        q[self.leg_q_indices[:, 2]] = legs.lengths - self.neutral_leg_lengths
        q[self.platform_q] = pin.SE3ToXYZQUAT(pose_platform_in_ship)
        return q

    def tree_state(self, platform: PlatformState, ship: ShipState | None = None) -> TreeState:
        """Every tree joint's q, v, a for a platform state relative to the ship and a ship state.

        The leg joints' rates solve, leg by leg, ``J_leg qd_leg = p_dot`` with ``p`` the rod tip
        in the leg's base frame (``p = Rx(a) Ry(b) (0, 0, L)``); their accelerations solve
        ``J_leg qdd_leg = p_ddot - Jdot_leg qd_leg``. The platform's free-flyer rates are its
        body twist ``(R^T t_dot, R^T omega)`` and that twist's derivative
        ``(R^T t_ddot - w_b x v_b, R^T omega_dot)``.
        """
        ship = ship or ShipState.at_rest()
        pose = platform.pose_platform_in_ship
        legs = inverse_kinematics(self.params.geometry, pose)
        q = self._configuration(legs, pose, ship.pose_ship_in_world)
        xi = platform.twist.vector
        xi_dot = platform.acceleration.vector
        if not (np.all(np.isfinite(xi)) and np.all(np.isfinite(xi_dot))):
            raise NonFiniteError("platform twist or acceleration holds a non-finite value")
        t_dot, omega = xi[:3], xi[3:]
        t_ddot, omega_dot = xi_dot[:3], xi_dot[3:]
        arms = legs.arms
        # velocity and acceleration of each upper hinge relative to the ship, ship axes
        w_rows = np.broadcast_to(omega, arms.shape)
        w_x_r = _cross(w_rows, arms)
        hinge_velocity = t_dot + w_x_r
        hinge_acceleration = (
            t_ddot + _cross(np.broadcast_to(omega_dot, arms.shape), arms) + _cross(w_rows, w_x_r)
        )
        rot = self.rotations_leg_base_to_ship
        p = np.einsum("kji,kj->ki", rot, legs.vectors)
        p_dot = np.einsum("kji,kj->ki", rot, hinge_velocity)
        p_ddot = np.einsum("kji,kj->ki", rot, hinge_acceleration)
        angle_x = q[self.leg_q_indices[:, 0]]
        ex = np.zeros_like(p)
        ex[:, 0] = 1.0
        u2 = np.zeros_like(p)
        u2[:, 1] = np.cos(angle_x)
        u2[:, 2] = np.sin(angle_x)
        n = p / legs.lengths[:, None]
        jac_leg = np.stack([_cross(ex, p), _cross(u2, p), n], axis=2)  # (6, 3, 3), columns
        qd_leg = np.linalg.solve(jac_leg, p_dot[:, :, None])[:, :, 0]
        a_dot, b_dot, l_dot = qd_leg[:, 0], qd_leg[:, 1], qd_leg[:, 2]
        u2_dot = np.zeros_like(p)
        u2_dot[:, 1] = -np.sin(angle_x) * a_dot
        u2_dot[:, 2] = np.cos(angle_x) * a_dot
        n_dot = (p_dot - n * np.einsum("ij,ij->i", n, p_dot)[:, None]) / legs.lengths[:, None]
        drift = (
            _cross(ex, p_dot) * a_dot[:, None]
            + (_cross(u2_dot, p) + _cross(u2, p_dot)) * b_dot[:, None]
            + n_dot * l_dot[:, None]
        )
        qdd_leg = np.linalg.solve(jac_leg, (p_ddot - drift)[:, :, None])[:, :, 0]
        v = np.empty(self.model.nv)
        a = np.empty(self.model.nv)
        v[self.ship_v] = ship.twist_ship_in_ship.vector
        a[self.ship_v] = ship.acceleration_ship_in_ship.vector
        v[self.leg_v_indices] = qd_leg
        a[self.leg_v_indices] = qdd_leg
        rotation_ship_to_platform = pose.rotation.T
        v_body = rotation_ship_to_platform @ t_dot
        w_body = rotation_ship_to_platform @ omega
        v[self.platform_v.start : self.platform_v.start + 3] = v_body
        v[self.platform_v.start + 3 : self.platform_v.stop] = w_body
        a[self.platform_v.start : self.platform_v.start + 3] = (
            rotation_ship_to_platform @ t_ddot - np.cross(w_body, v_body)
        )
        a[self.platform_v.start + 3 : self.platform_v.stop] = rotation_ship_to_platform @ omega_dot
        return TreeState(q, v, a)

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
        for k, (cmodel, cdata) in enumerate(zip(self.loop_constraints, stewart_data.loop_datas)):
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
                    for tip, hinge in zip(self.rod_tip_frame_ids, self.platform_hinge_frame_ids)
                ]
            )
        return position, velocity, acceleration


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out
