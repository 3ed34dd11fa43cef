"""The held grasp as a constraint on (arm q1..q7, object joint coordinate): the TSR chain of CBiRRT.

The TCP pose must equal the handle's grasp pose carried by the object joint to the state's object
coordinate. The grasp is the one the env's reset actually made (the TCP pose in the handle frame
measured after the fingers closed), so the start state lies on the manifold exactly. All six TCP
components are constrained, including those SwRL leaves to S_R: the planner plans the full task
space. The kinematics are the env's own MuJoCo scene, on a private MjData.

Residual F(x) in R^6: TCP position minus grasp position (m, world), then the orientation error
0.5 * sum_i r_grasp_i x r_tcp_i over the rotation columns (rad to first order; zero at the grasp).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import ompl.base as ob

from swrl_rlpd.envs.controller.interface import CONTACT_FORCES
from swrl_rlpd.envs.grasp import move_along_joint
from swrl_rlpd.envs.rewards import contact_classes

N_ARM = 7
DIM = N_ARM + 1  # arm joints, then the object joint coordinate
CODIM = 6


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class HeldGrasp:
    """Kinematics of the arm holding the handle, built from a reset env (`env.unwrapped`)."""

    def __init__(self, env):
        self.model = env.model
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = env.data.qpos  # fingers and any other object joints stay as reset left them
        self.robot = env.robot
        self.joint_qpos = env.scene.joint_qpos
        self.revolute = env.decl.joint_type == "hinge"
        self.joint_type = env.decl.joint_type
        self.frame_pos, self.frame_rot = env.frame_pos.copy(), env.frame_rot.copy()
        self.axis_w = self.frame_rot[:, 2]  # the object joint axis in the world
        joint = self.model.dof_jntid[env.scene.joint_dof]
        # (low, high) of the object joint, high = where the env ends the episode at the stop; an
        # unlimited joint (the handwheel) has none
        self.object_range = None
        if self.model.jnt_limited[joint]:
            low, high = self.model.jnt_range[joint]
            self.object_range = (float(low), float(high) - env.config.object_limit_tolerance)
        self.start = np.concatenate([env.data.qpos[self.robot.arm_qpos], [env.data.qpos[self.joint_qpos]]])
        pos_w, rot_w = self.tcp_world(self.start)
        pos_o = self.frame_rot.T @ (pos_w - self.frame_pos)
        rot_o = self.frame_rot.T @ rot_w
        # the grasp in the handle frame at object coordinate 0
        self.grasp_pos, self.grasp_rot = move_along_joint(self.joint_type, pos_o, rot_o, -self.start[N_ARM])
        # contacts of these geom pairs are collisions; finger-object contacts are the grasp
        classes = contact_classes(env.scene.robot_geom, env.scene.finger_geom, env.scene.object_geom)
        self.collision_pairs = classes == CONTACT_FORCES
        self._jac = np.zeros((6, self.model.nv))

    def _set(self, x) -> None:
        self.data.qpos[self.robot.arm_qpos] = x[:N_ARM]
        self.data.qpos[self.joint_qpos] = x[N_ARM]
        mujoco.mj_kinematics(self.model, self.data)

    def tcp_world(self, x) -> tuple[np.ndarray, np.ndarray]:
        self._set(x)
        site = self.robot.tcp_site
        return self.data.site_xpos[site].copy(), self.data.site_xmat[site].reshape(3, 3).copy()

    def grasp_world(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        """The grasp pose (world) with the object joint at theta."""
        pos, rot = move_along_joint(self.joint_type, self.grasp_pos, self.grasp_rot, theta)
        return self.frame_pos + self.frame_rot @ pos, self.frame_rot @ rot

    def residual(self, x, out: np.ndarray) -> None:
        pos, rot = self.tcp_world(x)
        gpos, grot = self.grasp_world(x[N_ARM])
        out[:3] = pos - gpos
        out[3:] = 0.5 * np.cross(grot.T, rot.T).sum(axis=0)

    def jacobian(self, x, out: np.ndarray) -> None:
        _, rot = self.tcp_world(x)
        gpos, grot = self.grasp_world(x[N_ARM])
        j = self._arm_jacobian()
        # d/dt (g_i x r_i) with r_i' = w x r_i and g_i' = w_g x g_i, summed over the three columns
        dots = np.einsum("ij,ij->j", grot, rot)
        d_tcp = 0.5 * (dots.sum() * np.eye(3) - rot @ grot.T)
        d_grasp = -0.5 * (dots.sum() * np.eye(3) - grot @ rot.T)
        out[:3, :N_ARM] = j[:3]
        out[3:, :N_ARM] = d_tcp @ j[3:]
        if self.revolute:  # the grasp turns about the joint axis through {O}'s origin
            out[:3, N_ARM] = -np.cross(self.axis_w, gpos - self.frame_pos)
            out[3:, N_ARM] = d_grasp @ self.axis_w
        else:
            out[:3, N_ARM] = -self.axis_w
            out[3:, N_ARM] = 0.0

    def _arm_jacobian(self) -> np.ndarray:
        """The TCP's world Jacobian (v, w) over the arm joints at the state last set."""
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_jacSite(self.model, self.data, self._jac[:3], self._jac[3:], self.robot.tcp_site)
        return self._jac[:, self.robot.arm_dof]

    def tcp_twist(self, x, qdot) -> np.ndarray:
        """The TCP twist (v, w, world) of arm joint velocities qdot at state x."""
        self._set(x)
        return self._arm_jacobian() @ np.asarray(qdot, dtype=float)

    def in_collision(self, x) -> bool:
        """Whether any robot geom penetrates anything other than the grasp (finger vs object)."""
        self._set(x)
        mujoco.mj_collision(self.model, self.data)
        n = self.data.ncon
        if n == 0:
            return False
        contact = self.data.contact
        pairs = self.collision_pairs[contact.geom1[:n], contact.geom2[:n]]
        return bool(np.any(pairs & (contact.dist[:n] < 0.0)))

    def constraint_error(self, x) -> float:
        """|F(x)|, the norm OMPL compares with the constraint tolerance."""
        out = np.zeros(CODIM)
        self.residual(np.asarray(x, dtype=float), out)
        return float(math.sqrt(out @ out))


class GraspConstraint(ob.Constraint):
    """OMPL's view of `HeldGrasp`: ambient dimension 8, co-dimension 6 (a 2-D manifold: the object
    joint and the arm's self-motion)."""

    def __init__(self, held: HeldGrasp, tolerance: float):
        super().__init__(DIM, CODIM, tolerance)
        self.held = held

    def function(self, x, out):
        self.held.residual(x, out)

    def jacobian(self, x, out):
        self.held.jacobian(x, out)
