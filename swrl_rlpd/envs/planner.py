"""Geometric-subspace planner: the TCP reference on the handle for the measured object joint position,
with the S_R-policy's accelerations integrated on top.

Revolute joint: the grasp pose turns with the joint about {O} z (a circle of the handle radius);
prismatic joint: it slides along {O} z (a line). The S_R offsets (translation along the bar axis,
rotations about the bar and closing axes) live in the handle frame, so they turn with the handle.
Every rotation component is motion-controlled, so composing them in the handle frame instead of {O}
changes nothing for the controller's selection.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from swrl_rlpd.envs.subspaces import ROTATION, Subspaces


class GeometricPlanner:
    def __init__(
        self,
        joint_type: str,
        subspaces: Subspaces,
        grasp_pos,
        grasp_quat,
        dt: float,
        rot_accel_scale: float,
        trans_accel_scale: float,
        max_rot_offset: float,
        max_trans_offset: float,
        max_rot_rate: float,
        max_trans_rate: float,
    ):
        if joint_type not in ("hinge", "slide"):
            raise ValueError(f"joint_type must be 'hinge' or 'slide', got {joint_type!r}")
        self.revolute = joint_type == "hinge"
        self.grasp_pos = np.asarray(grasp_pos, dtype=float).copy()
        self.grasp_quat = np.asarray(grasp_quat, dtype=float).copy()
        self.dt = dt
        redundant = np.array(subspaces.redundant)
        self._is_rot = redundant >= ROTATION
        self._axis = np.where(self._is_rot, redundant - ROTATION, redundant)
        self._scale = np.where(self._is_rot, rot_accel_scale, trans_accel_scale)
        self._max_offset = np.where(self._is_rot, max_rot_offset, max_trans_offset)
        self._max_rate = np.where(self._is_rot, max_rot_rate, max_trans_rate)
        self.offset = np.zeros(len(redundant))
        self.rate = np.zeros(len(redundant))
        # scratch buffers, reused every step
        self._trans = np.zeros(3)
        self._trans_rate = np.zeros(3)
        self._rotvec = np.zeros(3)
        self._rot_rate = np.zeros(3)
        self._q_off = np.zeros(4)
        self._q_joint = np.zeros(4)
        self._q_tmp = np.zeros(4)
        self.pos = np.zeros(3)
        self.quat = np.zeros(4)
        self.vel = np.zeros(6)
        self.wrench = np.zeros(6)

    def reset(self) -> None:
        self.offset[:] = 0.0
        self.rate[:] = 0.0

    def integrate(self, accel: np.ndarray) -> None:
        """Advance the S_R offsets by one policy step under accelerations `accel` in [-1, 1]."""
        np.clip(self.rate + accel * self._scale * self.dt, -self._max_rate, self._max_rate, out=self.rate)
        self.offset += self.rate * self.dt
        hit = np.abs(self.offset) > self._max_offset
        if hit.any():  # at the clamp the offset stops instead of pushing on
            np.clip(self.offset, -self._max_offset, self._max_offset, out=self.offset)
            self.rate[hit] = 0.0

    def reference(self, q: float, qdot: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(pos, quat wxyz, twist) in {O} for the object at joint position q moving at qdot."""
        trans, trans_rate, rotvec, rot_rate = self._trans, self._trans_rate, self._rotvec, self._rot_rate
        for arr in (trans, trans_rate, rotvec, rot_rate):
            arr[:] = 0.0
        for k in range(len(self.offset)):
            if self._is_rot[k]:
                rotvec[self._axis[k]] += self.offset[k]
                rot_rate[self._axis[k]] += self.rate[k]
            else:
                trans[self._axis[k]] += self.offset[k]
                trans_rate[self._axis[k]] += self.rate[k]
        angle = float(np.linalg.norm(rotvec))
        if angle > 1e-12:
            mujoco.mju_axisAngle2Quat(self._q_off, rotvec / angle, angle)
        else:
            self._q_off[:] = (1.0, 0.0, 0.0, 0.0)
        mujoco.mju_mulQuat(self._q_tmp, self._q_off, self.grasp_quat)
        local = self.grasp_pos + trans
        if self.revolute:
            c, s = math.cos(q), math.sin(q)
            self.pos[:] = (c * local[0] - s * local[1], s * local[0] + c * local[1], local[2])
            self._q_joint[:] = (math.cos(q / 2), 0.0, 0.0, math.sin(q / 2))
            mujoco.mju_mulQuat(self.quat, self._q_joint, self._q_tmp)
            v = (c * trans_rate[0] - s * trans_rate[1], s * trans_rate[0] + c * trans_rate[1], trans_rate[2])
            w = (c * rot_rate[0] - s * rot_rate[1], s * rot_rate[0] + c * rot_rate[1], rot_rate[2])
            # d/dt of Rz(q) p: qdot z x p, plus the rotated offset rates
            self.vel[:] = (
                -qdot * self.pos[1] + v[0], qdot * self.pos[0] + v[1], v[2],
                w[0], w[1], qdot + w[2],
            )
        else:
            self.pos[:] = local
            self.pos[2] += q
            self.quat[:] = self._q_tmp
            self.vel[:3] = trans_rate
            self.vel[2] += qdot
            self.vel[3:] = rot_rate
        return self.pos, self.quat, self.vel

    def force(self, tcp_pos: np.ndarray, magnitude: float) -> np.ndarray:
        """The S_K wrench in {O}: along z for a prismatic joint, along w x r (the tangent at the
        current TCP position r) for a revolute one."""
        self.wrench[:] = 0.0
        if self.revolute:
            tx, ty = -tcp_pos[1], tcp_pos[0]
            norm = math.hypot(tx, ty)
            if norm > 1e-9:
                self.wrench[0] = magnitude * tx / norm
                self.wrench[1] = magnitude * ty / norm
        else:
            self.wrench[2] = magnitude
        return self.wrench
