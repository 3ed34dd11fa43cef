"""The same hybrid force/motion law and reference interpolation as hybrid_controller.cpp, in numpy.

It exists to check the C++ torques tick by tick and to measure what C++ buys. Same slerp, same
rotation-vector error, same damping rule; where C++ takes MuJoCo's half solves (mj_solveM2) for
speed, this file takes the plain mj_solveM, which equals it up to rounding.
"""

from __future__ import annotations

import mujoco
import numpy as np

from swrl_rlpd.envs.controller.interface import (
    CONTACT_COUNTED,
    CONTACT_FORCES,
    CONTACT_IGNORED,
    STATUS_BAD_STATE,
    STATUS_BAD_TORQUE,
    STATUS_OK,
    STATUS_WARNING,
    ControllerBase,
)

_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


def _conj(q: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_negQuat(out, q)
    return out


def _slerp(q0: np.ndarray, q1: np.ndarray, t: float) -> np.ndarray:
    dq = _quat_mul(_conj(q0), q1)
    if dq[0] < 0:
        dq = -dq
    s = np.sqrt(dq[1] ** 2 + dq[2] ** 2 + dq[3] ** 2)
    if s < 1e-12:
        return q0.copy()
    half = t * np.arctan2(s, dq[0])
    k = np.sin(half) / s
    return _quat_mul(q0, np.array([np.cos(half), dq[1] * k, dq[2] * k, dq[3] * k]))


def _quat_log(q: np.ndarray) -> np.ndarray:
    """The rotation vector of q (shortest way round): MuJoCo's quaternion-to-velocity over dt = 1."""
    out = np.empty(3)
    mujoco.mju_quat2Vel(out, q, 1.0)
    return out


class _Reference:
    def __init__(self, pos, quat, vel, force):
        self.pos, self.quat, self.vel, self.force = (np.array(x, dtype=float) for x in (pos, quat, vel, force))


class NumpyCore:
    """Drop-in for the pybind11 HybridCore (same methods, same trust in its inputs)."""

    def __init__(self, model, data, arm_qpos, arm_dof, arm_actuators, gripper_actuator, tcp_site,
                 tau_min, tau_max, q_min, q_max):
        self.m, self.d = model, data
        self.arm_qpos, self.arm_dof, self.arm_act = (np.array(x) for x in (arm_qpos, arm_dof, arm_actuators))
        self.gripper_act, self.site = gripper_actuator, tcp_site
        self.tau_min, self.tau_max = np.array(tau_min), np.array(tau_max)
        self.q_min, self.q_max = np.array(q_min), np.array(q_max)
        self.pos_o, self.rot_o = np.zeros(3), np.eye(3)
        self.s, self.kp, self.kd = np.ones(6), np.zeros(6), np.zeros(6)
        self.null_kp = self.null_kd = 0.0
        self.posture = np.zeros(7)
        self.w_threshold = self.max_damping = 0.0
        self.gripper = 0.04
        zero = _Reference(np.zeros(3), [1, 0, 0, 0], np.zeros(6), np.zeros(6))
        self.start = self.target = self.current = zero
        self.n_ticks = self.tick = 1
        self.tau = np.zeros(7)
        self.w = 0.0
        self.contact_classes = None
        nv = model.nv
        self.jac = np.zeros((6, nv))
        self.jminv = np.zeros((6, nv))

    def set_object_frame(self, pos, rot):
        self.pos_o, self.rot_o = np.array(pos), np.array(rot).reshape(3, 3)

    def set_selection(self, s):
        self.s = np.array(s)

    def set_gains(self, kp, kd):
        self.kp, self.kd = np.array(kp), np.array(kd)

    def set_nullspace(self, kp, kd, posture):
        self.null_kp, self.null_kd, self.posture = kp, kd, np.array(posture)

    def set_singularity(self, threshold, max_damping):
        self.w_threshold, self.max_damping = threshold, max_damping

    def set_gripper(self, width):
        self.gripper = width

    def set_target(self, pos, quat, vel, force, n_ticks):
        self.start = self.current
        self.target = _Reference(pos, quat, vel, force)
        self.n_ticks, self.tick = n_ticks, 0

    def reset_reference(self):
        mujoco.mj_kinematics(self.m, self.d)
        p, r = self._tcp_in_object()
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, r.reshape(9))
        self.start = self.target = self.current = _Reference(p, quat, np.zeros(6), np.zeros(6))
        self.n_ticks = self.tick = 1

    def step(self, n_ticks):
        m, d = self.m, self.d
        counts = [d.warning[w].number for w in _WARNINGS]

        def warned():
            return [d.warning[w].number for w in _WARNINGS] != counts

        for t in range(n_ticks):
            mujoco.mj_step1(m, d)
            if warned():
                return self._fail(STATUS_WARNING, t)
            if not self._state_finite():
                return self._fail(STATUS_BAD_STATE, t)
            self._advance_reference()
            tau = self._law()
            if tau is None:
                return self._fail(STATUS_BAD_TORQUE, t)
            self.tau = tau
            d.ctrl[self.arm_act] = tau
            d.ctrl[self.gripper_act] = self.gripper
            mujoco.mj_step2(m, d)
            if warned():
                return self._fail(STATUS_WARNING, t)
            if not self._state_finite():
                return self._fail(STATUS_BAD_STATE, t)
        return STATUS_OK, n_ticks

    def compute_torque(self):
        mujoco.mj_fwdPosition(self.m, self.d)
        mujoco.mj_fwdVelocity(self.m, self.d)
        tau = self._law()
        return np.zeros(7) if tau is None else tau

    def torque(self):
        return self.tau.copy()

    def manipulability(self):
        return self.w

    def joint_limit_margins(self):
        q = self.d.qpos[self.arm_qpos]
        return np.minimum(q - self.q_min, self.q_max - q)

    def tcp_pose(self):
        mujoco.mj_kinematics(self.m, self.d)
        return self._tcp_in_object()

    def read_state(self, out):
        pos, rot = self.tcp_pose()
        out[:7] = self.d.qpos[self.arm_qpos]
        out[7:14] = self.tau
        out[14:17] = pos
        out[17:26] = rot.reshape(9)

    def set_contact_classes(self, classes):
        self.contact_classes = np.array(classes)

    def contact_report(self):
        if self.contact_classes is None:
            raise RuntimeError("contact_report needs set_contact_classes(...) first")
        d = self.d
        if d.ncon == 0:
            return 0, []
        geom = d.contact.geom
        paired = (geom >= 0).all(axis=1)  # flex contacts carry no geom pair
        kind = np.where(paired, self.contact_classes[geom[:, 0], geom[:, 1]], CONTACT_IGNORED)
        address = d.contact.efc_address[kind == CONTACT_FORCES]
        return int(np.count_nonzero(kind == CONTACT_COUNTED)), d.efc_force[address[address >= 0]].tolist()

    def _fail(self, status, tick):
        self.tau = np.zeros(7)
        self.d.ctrl[self.arm_act] = 0.0
        return status, tick

    def _state_finite(self):
        d = self.d
        return bool(np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all() and np.isfinite(d.qacc).all())

    def _tcp_in_object(self):
        pw = self.d.site_xpos[self.site]
        rw = self.d.site_xmat[self.site].reshape(3, 3)
        return self.rot_o.T @ (pw - self.pos_o), self.rot_o.T @ rw

    def _advance_reference(self):
        if self.tick < self.n_ticks:
            self.tick += 1
        a = self.tick / self.n_ticks
        s, g = self.start, self.target
        self.current = _Reference(
            s.pos + a * (g.pos - s.pos),
            _slerp(s.quat, g.quat, a),
            s.vel + a * (g.vel - s.vel),
            s.force + a * (g.force - s.force),
        )

    def _law(self):
        m, d = self.m, self.d
        p, r = self._tcp_in_object()
        mujoco.mj_jacSite(m, d, self.jac[:3], self.jac[3:], self.site)
        jac_o = np.vstack([self.rot_o.T @ self.jac[:3], self.rot_o.T @ self.jac[3:]])
        mujoco.mj_solveM(m, d, self.jminv, jac_o)
        jarm = jac_o[:, self.arm_dof]
        xarm = self.jminv[:, self.arm_dof]
        a = xarm @ jarm.T
        a = 0.5 * (a + a.T)
        jjt = jarm @ jarm.T
        try:
            self.w = float(np.prod(np.diag(np.linalg.cholesky(jjt))))
        except np.linalg.LinAlgError:
            self.w = 0.0
        damping = 0.0
        if self.w < self.w_threshold:
            damping = self.max_damping * (1.0 - self.w / self.w_threshold) ** 2
        try:
            chol = np.linalg.cholesky(a + damping * np.eye(6))
        except np.linalg.LinAlgError:
            chol = np.linalg.cholesky(a + self.max_damping * np.eye(6))

        ref = self.current
        q_cur = np.empty(4)
        mujoco.mju_mat2Quat(q_cur, r.reshape(9))
        err = np.concatenate([ref.pos - p, _quat_log(_quat_mul(ref.quat, _conj(q_cur)))])
        verr = ref.vel - jarm @ d.qvel[self.arm_dof]
        tau0 = self.null_kp * (self.posture - d.qpos[self.arm_qpos]) - self.null_kd * d.qvel[self.arm_dof]
        # Lambda (S (Kp e + Kd v) - J M^-1 tau0): the motion term and the null-space projection in one solve.
        w = self.s * (self.kp * err + self.kd * verr) - xarm @ tau0
        f = np.linalg.solve(chol.T, np.linalg.solve(chol, w)) + (1.0 - self.s) * ref.force
        tau = tau0 + d.qfrc_bias[self.arm_dof] + jarm.T @ f
        if not np.isfinite(tau).all():
            return None
        return np.clip(tau, self.tau_min, self.tau_max)


class NumpyHybridController(ControllerBase):
    """The controller with its per-tick work in Python/numpy (for checks and speed comparison)."""

    def _make_core(self, model, data, *args):
        return NumpyCore(model, data, *args)
