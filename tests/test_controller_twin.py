"""C++ and numpy controllers agree tick by tick; torques never leave the actuator limits."""

import mujoco
import numpy as np

from swrl_rlpd.envs.controller import (
    ControllerConfig,
    HybridController,
    NumpyHybridController,
)
from swrl_rlpd.envs.robot import TAU_MAX, RobotIndices, load_robot_spec

Q_START = np.array([0.2, -0.4, 0.1, -2.1, 0.2, 1.8, 0.5])


def _scene():
    spec = load_robot_spec()
    # A tilted plate for the fingers to hit, so the comparison covers contact too.
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0.42, 0.17, 0.44], size=[0.3, 0.3, 0.01],
                            euler=[0.2, 0.1, 0.0])
    return spec.compile()


def _data(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.qpos[RobotIndices.from_model(model).arm_qpos] = Q_START
    mujoco.mj_forward(model, data)
    return data


def _rot(axis, angle):
    quat = np.empty(4)
    mujoco.mju_axisAngle2Quat(quat, np.asarray(axis, float) / np.linalg.norm(axis), angle)
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3), quat


def _rel_diff(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-9)


def _drive(ctrls, datas, model, rng):
    """Same commands to both; compare every tick. Returns the C++ torques and the ticks in contact."""
    rot_o, _ = _rot([1, 2, 3], 0.7)
    for c in ctrls:
        c.set_object_frame([0.3, -0.1, 0.25], rot_o)
        c.reset_reference()
        c.set_selection([1, 0, 1, 1, 1, 0])
    pos0, rot0 = ctrls[0].tcp_pose()
    torques, contact_ticks = [], 0
    for step in range(60):
        # Random jumps (some far enough to saturate the torques), forces in the force axes.
        _, dq = _rot(rng.normal(size=3), rng.uniform(0, 0.3))
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rot0.reshape(9))
        mujoco.mju_mulQuat(quat, dq, quat)
        pos = pos0 + rng.uniform(-0.08, 0.08, 3) * (3.0 if step % 15 == 7 else 1.0)
        vel = rng.normal(0, 0.05, 6)
        force = rng.normal(0, 15, 6)
        if step == 30:
            kp, kd = rng.uniform(100, 2000, 6), rng.uniform(10, 90, 6)
            for c in ctrls:
                c.set_gains(kp, kd)
                c.set_gripper(0.01)
        n_ticks = int(rng.integers(1, 15))
        for c in ctrls:
            c.set_target(pos, quat, vel, force, n_ticks)
        for _ in range(10):
            for c in ctrls:
                c.step(1)
            tau_c, tau_n = ctrls[0].torque, ctrls[1].torque
            assert _rel_diff(tau_n, tau_c) < 1e-8
            assert np.all(np.abs(tau_c) <= TAU_MAX) and np.all(np.abs(tau_n) <= TAU_MAX)
            assert np.isclose(ctrls[0].manipulability, ctrls[1].manipulability, rtol=1e-8)
            torques.append(tau_c)
            contact_ticks += datas[0].ncon > 0
    for a, b in zip(datas[0].qpos, datas[1].qpos):
        assert abs(a - b) < 1e-8
    return np.array(torques), contact_ticks


def test_cpp_and_numpy_torques_agree_tick_by_tick():
    model = _scene()
    datas = [_data(model), _data(model)]
    config = ControllerConfig(nullspace_kp=8.0, nullspace_kd=2.0)
    ctrls = [HybridController(model, datas[0], config), NumpyHybridController(model, datas[1], config)]
    torques, contact_ticks = _drive(ctrls, datas, model, np.random.default_rng(3))
    # The run really exercised the clamp and the contact.
    assert np.any(np.isclose(np.abs(torques), TAU_MAX))
    assert np.any(np.abs(torques) < 0.5 * TAU_MAX)
    assert contact_ticks > 0, "the fingers never reached the plate"
    # Same law on one and the same state.
    assert _rel_diff(ctrls[1].compute_torque(), ctrls[0].compute_torque()) < 1e-8


def test_compute_torque_agrees_on_random_states_and_frames():
    model = _scene()
    data = _data(model)
    rng = np.random.default_rng(7)
    cpp, twin = HybridController(model, data), NumpyHybridController(model, data)
    ix = cpp.indices
    lo, hi = model.jnt_range[[model.joint(f"fr3_joint{i}").id for i in range(1, 8)]].T
    for _ in range(20):
        rot_o, _ = _rot(rng.normal(size=3), rng.uniform(0, np.pi))
        s = rng.integers(0, 2, 6).astype(float)
        # The reference: the TCP pose of one random configuration ...
        data.qpos[ix.arm_qpos] = rng.uniform(lo, hi)
        origin = rng.normal(0, 0.3, 3)
        for c in (cpp, twin):
            c.set_object_frame(origin, rot_o)
            c.set_selection(s)
            c.reset_reference()
        # ... the law evaluated at another, moving one.
        data.qpos[ix.arm_qpos] = rng.uniform(lo, hi)
        data.qvel[ix.arm_dof] = rng.normal(0, 0.5, 7)
        tau_c, tau_n = cpp.compute_torque(), twin.compute_torque()
        assert _rel_diff(tau_n, tau_c) < 1e-8
        assert np.all(np.abs(tau_c) <= TAU_MAX)
