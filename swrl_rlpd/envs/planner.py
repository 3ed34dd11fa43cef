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

from swrl_rlpd.envs.controller.interface import TARGET_SIZE
from swrl_rlpd.envs.subspaces import ROTATION, Subspaces


# The pose loop of `accel_toward` (EnvConfig.sr_action "target", the tilted demonstrator): with the
# rotations' 1 rad/s^2 scale it reaches 95 % of a 0.3 rad step in about 2.4 s of an 8 s episode
# without overshoot, and a larger step saturates the acceleration on the way.
TARGET_BANDWIDTH = 2.0  # rad/s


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
        # per S_R component: (is rotation, {O} axis, accel scale * dt, offset clamp, rate clamp);
        # n_R <= 3, so plain Python floats beat numpy here
        self._components = []
        for index in subspaces.redundant:
            rot = index >= ROTATION
            self._components.append(
                (
                    rot,
                    index - ROTATION if rot else index,
                    (rot_accel_scale if rot else trans_accel_scale) * dt,
                    max_rot_offset if rot else max_trans_offset,
                    max_rot_rate if rot else max_trans_rate,
                )
            )
        self._accel_scales = [rot_accel_scale if c[0] else trans_accel_scale for c in self._components]
        self.offset_limits = [c[3] for c in self._components]
        self.offset = [0.0] * len(self._components)
        self.rate = [0.0] * len(self._components)
        # the same offsets and rates per {O} axis (zero where the axis is not in S_R), kept by
        # integrate so reference reads them directly
        self._trans, self._trans_rate = [0.0] * 3, [0.0] * 3
        self._rotvec, self._rot_rate = [0.0] * 3, [0.0] * 3
        self._q_off = np.zeros(4)
        self._q_joint = np.zeros(4)
        self._q_tmp = self.grasp_quat.copy()  # the grasp turned by the S_R rotation ...
        self._q_tmp_rotvec = [0.0] * 3  # ... of this rotation vector
        self._axis_buf = np.zeros(3)
        # the outputs are views of one array in the controller's step_to layout
        self.target = np.zeros(TARGET_SIZE)
        self.pos, self.quat, self.vel, self.wrench = (
            self.target[0:3], self.target[3:7], self.target[7:13], self.target[13:19],
        )

    def accel_toward(self, targets) -> list[float]:
        """The S_R accelerations in [-1, 1] that drive each offset to `targets` (rad or m, clamped
        to the offset limits): a PD loop critically damped at TARGET_BANDWIDTH rad/s, in physical
        units and divided by each component's acceleration scale, so a rotation and a translation
        settle alike. One step of it, fed to `integrate`."""
        out = []
        gain, damping = TARGET_BANDWIDTH**2, 2.0 * TARGET_BANDWIDTH
        for k, (_, _, _, max_offset, _) in enumerate(self._components):
            target = min(max_offset, max(-max_offset, float(targets[k])))
            accel = (gain * (target - self.offset[k]) - damping * self.rate[k]) / self._accel_scales[k]
            out.append(min(1.0, max(-1.0, accel)))
        return out

    def targets_from_action(self, action) -> list[float]:
        """S_R pose targets for an action in [-1, 1]: each component's fraction of its offset clamp."""
        return [float(a) * limit for a, limit in zip(action, self.offset_limits)]

    def integrate(self, accel) -> None:
        """Advance the S_R offsets by one policy step under accelerations `accel` in [-1, 1]."""
        dt = self.dt
        for k, (rot, axis, scale_dt, max_offset, max_rate) in enumerate(self._components):
            rate = min(max_rate, max(-max_rate, self.rate[k] + float(accel[k]) * scale_dt))
            offset = self.offset[k] + rate * dt
            if abs(offset) > max_offset:  # at the clamp the offset stops instead of pushing on
                offset, rate = math.copysign(max_offset, offset), 0.0
            self.offset[k], self.rate[k] = offset, rate
            if rot:
                self._rotvec[axis], self._rot_rate[axis] = offset, rate
            else:
                self._trans[axis], self._trans_rate[axis] = offset, rate
        rotvec = self._rotvec
        if rotvec == self._q_tmp_rotvec:
            return  # the S_R rotation has not changed, nor has the grasp it turns
        self._q_tmp_rotvec = rotvec.copy()
        angle = math.sqrt(rotvec[0] ** 2 + rotvec[1] ** 2 + rotvec[2] ** 2)
        if angle > 1e-12:
            self._axis_buf[:] = rotvec
            self._axis_buf /= angle
            mujoco.mju_axisAngle2Quat(self._q_off, self._axis_buf, angle)
            mujoco.mju_mulQuat(self._q_tmp, self._q_off, self.grasp_quat)
        else:
            self._q_tmp[:] = self.grasp_quat

    def reference(self, q: float, qdot: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(pos, quat wxyz, twist) in {O} for the object at joint position q moving at qdot."""
        trans, trans_rate, rot_rate = self._trans, self._trans_rate, self._rot_rate
        gp = self.grasp_pos
        lx, ly, lz = gp[0] + trans[0], gp[1] + trans[1], gp[2] + trans[2]
        if self.revolute:
            c, s = math.cos(q), math.sin(q)
            px, py = c * lx - s * ly, s * lx + c * ly
            self._q_joint[0], self._q_joint[3] = math.cos(q / 2), math.sin(q / 2)
            mujoco.mju_mulQuat(self.quat, self._q_joint, self._q_tmp)
            self.pos[:] = (px, py, lz)
            # d/dt of Rz(q) p is qdot z x p; the offset rates turn with the handle
            self.vel[:] = (
                -qdot * py + c * trans_rate[0] - s * trans_rate[1],
                qdot * px + s * trans_rate[0] + c * trans_rate[1],
                trans_rate[2],
                c * rot_rate[0] - s * rot_rate[1],
                s * rot_rate[0] + c * rot_rate[1],
                qdot + rot_rate[2],
            )
        else:
            self.quat[:] = self._q_tmp
            self.pos[:] = (lx, ly, lz + q)
            self.vel[:] = (trans_rate[0], trans_rate[1], trans_rate[2] + qdot, rot_rate[0], rot_rate[1], rot_rate[2])
        return self.pos, self.quat, self.vel

    def force(self, tcp_pos: np.ndarray, magnitude: float) -> np.ndarray:
        """The S_K wrench in {O}: along z for a prismatic joint, along w x r (the tangent at the
        current TCP position r) for a revolute one."""
        if self.revolute:
            tx, ty = -tcp_pos[1], tcp_pos[0]
            norm = math.hypot(tx, ty)
            if norm > 1e-9:
                self.wrench[:] = (magnitude * tx / norm, magnitude * ty / norm, 0.0, 0.0, 0.0, 0.0)
            else:
                self.wrench[:] = 0.0
        else:
            self.wrench[:] = (0.0, 0.0, magnitude, 0.0, 0.0, 0.0)
        return self.wrench
