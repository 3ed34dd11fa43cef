"""The grasp set-up done at reset: the grasp orientation on the handle and a damped-least-squares IK
that puts the arm at the pre-grasp pose, so the controller only has to move in and close.

The Franka Hand is symmetric under a half turn about its approach axis, so every handle has two
grasps (finger y along +c or -c). Reset keeps the one whose IK along the first part of the task
(`ObjectDecl.path_probe`) stays furthest from the arm's joint limits. `usable_start` is the test a
start must pass (the env redraws random cases that fail it; the evaluation sets keep only cases that
pass it).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from swrl_rlpd.envs.objects import Handle
from swrl_rlpd.envs.robot import Q_MAX, Q_MIN, RobotIndices, normalise_q

READY_Q = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])
_LIMIT_MARGIN = 0.05  # rad kept from the limits while solving


def grasp_rotations(handle: Handle) -> list[np.ndarray]:
    """The two TCP rotations in {O} that grasp this handle (columns: TCP x, y, z)."""
    z = np.asarray(handle.approach, dtype=float)
    rotations = []
    for sign in (1.0, -1.0):
        y = sign * np.asarray(handle.closing, dtype=float)
        rotations.append(np.column_stack([np.cross(y, z), y, z]))
    return rotations


def move_along_joint(joint_type: str, pos: np.ndarray, rot: np.ndarray, q: float) -> tuple[np.ndarray, np.ndarray]:
    """A pose in {O} carried by the object joint to position q."""
    if joint_type == "slide":
        return pos + np.array([0.0, 0.0, q]), rot
    c, s = math.cos(q), math.sin(q)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return rz @ pos, rz @ rot


def solve_ik(model, data, robot: RobotIndices, pos_w, rot_w, q_init, iterations: int = 90, damping: float = 0.05,
             posture_gain: float = 0.2):
    """Arm joints that put the TCP at (pos_w, rot_w) in the world; returns (q, residual norm).

    Leaves data.qpos at the solution (the fingers and the object untouched)."""
    jac = np.zeros((6, model.nv))
    quat_target, quat_cur, quat_err = np.zeros(4), np.zeros(4), np.zeros(4)
    mujoco.mju_mat2Quat(quat_target, np.ascontiguousarray(rot_w).reshape(9))
    lo, hi = Q_MIN + _LIMIT_MARGIN, Q_MAX - _LIMIT_MARGIN
    q = np.clip(np.asarray(q_init, dtype=float), lo, hi)
    err = np.zeros(6)
    damping_eye = damping**2 * np.eye(6)
    for it in range(iterations):
        data.qpos[robot.arm_qpos] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        err[:3] = pos_w - data.site_xpos[robot.tcp_site]
        mujoco.mju_mat2Quat(quat_cur, data.site_xmat[robot.tcp_site])
        mujoco.mju_negQuat(quat_err, quat_cur)
        mujoco.mju_mulQuat(quat_err, quat_target, quat_err)
        mujoco.mju_quat2Vel(err[3:], quat_err, 1.0)
        # the last third of the iterations converges on the pose alone
        pull = posture_gain if it < 2 * iterations // 3 else 0.0
        if pull == 0.0 and err @ err < 1e-10:
            break
        mujoco.mj_jacSite(model, data, jac[:3], jac[3:], robot.tcp_site)
        j = jac[:, robot.arm_dof]
        j_pinv = j.T @ np.linalg.inv(j @ j.T + damping_eye)
        step = j_pinv @ err
        if pull:  # the null-space pull toward READY_Q keeps the elbow up and the joints mid-range
            posture = pull * (READY_Q - q)
            step += posture - j_pinv @ (j @ posture)
        q = np.clip(q + step, lo, hi)
    data.qpos[robot.arm_qpos] = q
    mujoco.mj_kinematics(model, data)
    return q, float(np.linalg.norm(err))


def choose_grasp(model, data, robot: RobotIndices, frame_pos, frame_rot, joint_type: str, handle: Handle,
                 path_probe: tuple[float, ...], limit: float = 0.92, tolerance: float = 1e-3):
    """(rotation in {O}, arm q at the grasp) of the grasp that gets furthest along the probed path
    before its IK misses the pose or comes within `limit` (normalised) of a joint limit; ties go to
    the grasp that stays further from the limits on the way."""
    best = None
    pos = np.asarray(handle.position, dtype=float)
    for rot in grasp_rotations(handle):
        q_seed, q_grasp, reached, worst = READY_Q, None, 0, 0.0
        for q_obj in path_probe or (0.0,):
            p, r = move_along_joint(joint_type, pos, rot, q_obj)
            q_seed, residual = solve_ik(model, data, robot, frame_pos + frame_rot @ p, frame_rot @ r, q_seed)
            if q_grasp is None:
                q_grasp = q_seed
            margin = float(np.abs(normalise_q(q_seed)).max())
            if residual > tolerance or margin > limit:
                break
            reached, worst = reached + 1, max(worst, margin)
        score = (reached, -worst)
        if best is None or score > best[0]:
            best = (score, rot, q_grasp)
    return best[1], best[2]


def usable_start(n_finger_contacts: int, q_norm, min_finger_contacts: int, near_limit_threshold: float) -> bool:
    """Whether the articulation can start from this grasp: the fingers hold the handle (at least
    `min_finger_contacts` finger-object contacts) and every normalised arm joint position is below
    `near_limit_threshold` (a start beyond it ends on a joint limit before the object moves)."""
    return n_finger_contacts >= min_finger_contacts and float(np.abs(q_norm).max()) < near_limit_threshold
