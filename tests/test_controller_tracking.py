"""The C++ controller with the physics in the loop: hold, circle tracking, force against a plate."""

import mujoco
import numpy as np

from swrl_rlpd.envs.controller import HybridController
from swrl_rlpd.envs.robot import RobotIndices, load_robot_spec

READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
POLICY_TICKS = 10  # references at 100 Hz, law at 1 kHz


def _start(model, q):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.qpos[RobotIndices.from_model(model).arm_qpos] = q
    mujoco.mj_forward(model, data)
    return data


def _quat(rot):
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rot).reshape(9))
    return quat


def _angle_deg(r1, r2):
    return np.degrees(np.arccos(np.clip((np.trace(r1.T @ r2) - 1.0) / 2.0, -1.0, 1.0)))


def test_holds_a_tcp_pose_under_gravity_for_two_seconds():
    model = load_robot_spec().compile()
    data = _start(model, np.array([0.3, -0.5, -0.2, -2.2, 0.3, 1.9, 0.4]))
    ctrl = HybridController(model, data)
    pos0, rot0 = ctrl.tcp_pose()
    pos_err, rot_err = [], []
    for _ in range(200):
        ctrl.step(POLICY_TICKS)
        pos, rot = ctrl.tcp_pose()
        pos_err.append(np.linalg.norm(pos - pos0))
        rot_err.append(_angle_deg(rot0, rot))
    assert data.time > 1.99
    assert max(pos_err) < 1e-3
    assert max(rot_err) < 0.5
    assert ctrl.manipulability > 0.01
    assert np.all(ctrl.joint_limit_margins > 0)


def test_tracks_a_10cm_circle_at_half_a_radian_per_second():
    model = load_robot_spec().compile()
    data = _start(model, READY)
    ctrl = HybridController(model, data)
    start, rot0 = ctrl.tcp_pose()
    quat0 = _quat(rot0)
    radius, omega = 0.05, 0.5
    centre = start - np.array([radius, 0.0, 0.0])
    errors = []
    for k in range(1, int(2 * np.pi / omega / 0.01) + 2):  # one full turn
        t = k * POLICY_TICKS * model.opt.timestep
        pos = centre + radius * np.array([np.cos(omega * t), np.sin(omega * t), 0.0])
        vel = radius * omega * np.array([-np.sin(omega * t), np.cos(omega * t), 0.0])
        ctrl.set_target(pos, quat0, np.r_[vel, 0, 0, 0], np.zeros(6), POLICY_TICKS)
        ctrl.step(POLICY_TICKS)
        tcp, rot = ctrl.tcp_pose()
        errors.append(np.linalg.norm(tcp - pos))
        assert _angle_deg(rot0, rot) < 0.5
    swept = np.linalg.norm(ctrl.tcp_pose()[0] - start)
    assert swept < 0.01  # back where it started: the circle was really driven round
    assert max(errors) < 5e-3


def test_force_control_against_a_rigid_plate():
    """S selects force along the plate normal; F_d = 20 N; the TCP sweeps an arc over the plate.

    The arc is about the base axis: joint 1 carries the motion and its friction has no component
    along the plate normal. (A straight line also moves joints 2-6, whose identified friction the
    open-loop force term cannot see: it shifts the force by ~11 % on this model.)
    """
    spec = load_robot_spec()
    top = 0.5211 - 0.008 - 0.002  # the fingertips reach 8 mm below the TCP at home: a 2 mm gap
    spec.worldbody.add_geom(
        name="plate", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0.5, 0.0, top - 0.01], size=[0.3, 0.3, 0.01],
        condim=1, priority=2,  # frictionless: the test is about the normal force
    )
    model = spec.compile()
    data = _start(model, np.array([0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853]))
    plate = model.geom("plate").id
    ctrl = HybridController(model, data)
    ctrl.set_object_frame([0.0, 0.0, top], np.eye(3))  # {O} on the plate surface, z = normal
    ctrl.reset_reference()
    pos0, rot0 = ctrl.tcp_pose()
    ctrl.set_selection([1, 1, 0, 1, 1, 1])
    wrench = np.array([0.0, 0.0, -20.0, 0.0, 0.0, 0.0])  # pushed onto the plate

    def normal_force():
        total, f6 = 0.0, np.zeros(6)
        for i in range(data.ncon):
            if plate in (data.contact[i].geom1, data.contact[i].geom2):
                mujoco.mj_contactForce(model, data, i, f6)
                total += f6[0]
        return total

    omega = 0.1  # rad/s about the base axis: 5.5 cm/s at the TCP
    forces, errors = [], []
    for k in range(1, 301):
        t = k * POLICY_TICKS * model.opt.timestep
        phi = omega * max(0.0, t - 1.0)  # press for 1 s, then sweep for 2 s
        rz = np.array([[np.cos(phi), -np.sin(phi), 0], [np.sin(phi), np.cos(phi), 0], [0, 0, 1.0]])
        pos = rz @ pos0
        w = omega if t > 1.0 else 0.0
        twist = np.r_[np.cross([0, 0, w], pos), 0, 0, w]
        ctrl.set_target(pos, _quat(rz @ rot0), twist, wrench, POLICY_TICKS if k > 1 else 100)
        ctrl.step(POLICY_TICKS)
        mujoco.mj_forward(model, data)  # contact forces of the current state
        forces.append(normal_force())
        tcp, _ = ctrl.tcp_pose()
        errors.append(np.linalg.norm((tcp - pos)[:2]))
    forces = np.array(forces)
    assert np.isclose(phi, 0.2)
    settled = forces[50:]  # 0.5 s after the start
    assert np.all(np.abs(settled - 20.0) < 2.0), (settled.min(), settled.max())
    assert max(errors[50:]) < 2e-3  # the tangential motion is tracked meanwhile


def test_reference_moves_linearly_and_by_slerp_over_n_ticks():
    model = load_robot_spec().compile()
    data = _start(model, READY)
    ctrl = HybridController(model, data)
    pos0, rot0 = ctrl.tcp_pose()
    turn = np.array([[np.cos(0.2), -np.sin(0.2), 0], [np.sin(0.2), np.cos(0.2), 0], [0, 0, 1.0]])
    goal_pos, goal_rot = pos0 + [0.0, 0.04, 0.0], turn @ rot0
    ctrl.set_target(goal_pos, _quat(goal_rot), np.zeros(6), np.zeros(6), 2000)
    ctrl.step(1000)  # half way through the interpolation
    pos, rot = ctrl.tcp_pose()
    assert abs(pos[1] - pos0[1] - 0.02) < 2e-3
    assert abs(_angle_deg(rot0, rot) - np.degrees(0.1)) < 0.5
    ctrl.step(1500)  # the reference has arrived and the arm has settled
    pos, rot = ctrl.tcp_pose()
    assert np.linalg.norm(pos - goal_pos) < 1e-3
    assert _angle_deg(goal_rot, rot) < 0.5
