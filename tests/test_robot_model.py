"""The FR3 + Franka Hand MJCF against FR3_FACTS.md: kinematics vs Craig DH, limits, names, gripper."""

import mujoco
import numpy as np
import pytest

from swrl_rlpd.envs import robot
from swrl_rlpd.envs.robot import (
    Q_MAX,
    Q_MIN,
    RobotIndices,
    dh_forward_kinematics,
    load_robot_spec,
)

CONFIGS = [
    robot.HOME_Q,
    np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4]),
    np.array([0.5, -0.3, 0.8, -2.0, 0.4, 2.2, 1.0]),
    np.array([-1.5818, -0.6729, 1.7251, -1.0752, -0.6264, 1.8316, 0.5998]),
    np.array([2.5, 1.2, -2.0, -0.5, 2.2, 4.0, -2.8]),
]


@pytest.fixture(scope="module")
def model():
    return load_robot_spec().compile()


def _rot_angle_deg(r1, r2):
    cos = np.clip((np.trace(r1.T @ r2) - 1.0) / 2.0, -1.0, 1.0)
    return np.degrees(np.arccos(cos))


@pytest.mark.parametrize("q", CONFIGS, ids=[f"q{i}" for i in range(len(CONFIGS))])
def test_flange_and_tcp_match_craig_dh(model, q):
    data = mujoco.MjData(model)
    ix = RobotIndices.from_model(model)
    data.qpos[ix.arm_qpos] = q
    mujoco.mj_kinematics(model, data)
    t_flange, t_tcp = dh_forward_kinematics(q)
    assert np.linalg.norm(data.site_xpos[ix.flange_site] - t_flange[:3, 3]) < 1e-6
    assert np.linalg.norm(data.site_xpos[ix.tcp_site] - t_tcp[:3, 3]) < 1e-6
    # The quaternions in the MJCF carry 7 digits: rotations agree to ~1e-5 degrees.
    assert _rot_angle_deg(data.site_xmat[ix.flange_site].reshape(3, 3), t_flange[:3, :3]) < 1e-4
    assert _rot_angle_deg(data.site_xmat[ix.tcp_site].reshape(3, 3), t_tcp[:3, :3]) < 1e-4


def test_tcp_is_offset_along_flange_z_and_hand_is_rotated_minus_45_deg(model):
    t_flange, t_tcp = dh_forward_kinematics(robot.HOME_Q)
    offset = t_flange[:3, :3].T @ (t_tcp[:3, 3] - t_flange[:3, 3])
    assert np.allclose(offset, [0, 0, 0.1034], atol=1e-12)
    rel = t_flange[:3, :3].T @ t_tcp[:3, :3]
    assert np.isclose(np.degrees(np.arctan2(rel[1, 0], rel[0, 0])), -45.0)
    # At home the TCP points straight down (FR3_FACTS section 7).
    assert np.allclose(t_tcp[:3, 3], [0.5545, 0.0, 0.5211], atol=1e-4)
    assert np.allclose(t_tcp[:3, 2], [0, 0, -1], atol=1e-5)


def test_limits_actuators_and_names_follow_the_facts(model):
    ix = RobotIndices.from_model(model)
    assert np.allclose(model.jnt_range[[model.joint(n).id for n in robot.ARM_JOINTS]], np.c_[Q_MIN, Q_MAX])
    assert np.allclose(model.actuator_ctrlrange[ix.arm_actuators], np.c_[-robot.TAU_MAX, robot.TAU_MAX])
    assert np.allclose(model.actuator_ctrlrange[ix.gripper_actuator], [0.0, 0.04])
    assert np.allclose(model.dof_armature[ix.arm_dof], [0.195] * 4 + [0.074] * 3)
    assert np.allclose(model.dof_frictionloss[ix.arm_dof], [1.137] * 4 + [0.763, 0.44, 0.248])
    assert np.allclose(model.dof_damping[ix.arm_dof], 0.21)
    assert model.opt.timestep == 0.001
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    link_mass = sum(model.body(f"fr3_link{i}").mass[0] for i in range(1, 8))
    assert np.isclose(link_mass, 15.494813, atol=1e-5)
    assert np.isclose(model.body("hand").mass[0], 0.73)
    for side in ("left_pad", "right_pad"):
        assert all(model.geom(f"{side}{i}").id >= 0 for i in range(1, 6))
    assert np.isclose(model.body("fr3_link0").pos[2], 0.0)


def test_home_keyframe_has_no_contacts_and_open_fingers(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    ix = RobotIndices.from_model(model)
    assert np.allclose(data.qpos[ix.arm_qpos], robot.HOME_Q)
    assert np.allclose(data.qpos[ix.finger_qpos], 0.04)
    assert data.ncon == 0


def test_normalise_q_maps_limits_to_unit_interval():
    assert np.allclose(robot.normalise_q(Q_MIN), -1.0)
    assert np.allclose(robot.normalise_q(Q_MAX), 1.0)
    assert np.allclose(robot.normalise_q(0.5 * (Q_MIN + Q_MAX)), 0.0)
    with pytest.raises(ValueError, match="7 arm joint"):
        robot.normalise_q(np.zeros(6))


def test_indices_report_a_missing_robot():
    empty = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(ValueError, match="fr3_joint1"):
        RobotIndices.from_model(empty)


def test_gripper_holds_a_rim_by_contact_alone():
    """Close on a free 0.5 kg rod of 1 cm diameter (a valve rim section) under gravity: friction holds it."""
    spec = load_robot_spec()
    # At home the hand's y axis (the finger travel) is world x, so the rod lies along world y.
    rod = spec.worldbody.add_body(name="rod", pos=[0.5545, 0.0, 0.5211])
    rod.add_freejoint()
    rod.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, -0.05, 0, 0, 0.05, 0], size=[0.005, 0, 0], mass=0.5)
    m = spec.compile()
    data = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, data, m.key("home").id)
    ix = RobotIndices.from_model(m)
    rod_qpos = m.jnt_qposadr[m.body("rod").jntadr[0]]
    data.qpos[rod_qpos:rod_qpos + 7] = [0.5545, 0.0, 0.5211, 1, 0, 0, 0]
    data.qpos[ix.finger_qpos] = 0.0055  # just open around the rod, so it has no time to fall
    data.ctrl[ix.gripper_actuator] = 0.0
    start = data.qpos[rod_qpos:rod_qpos + 3].copy()
    for _ in range(1500):
        data.qpos[ix.arm_qpos] = robot.HOME_Q  # the arm is pinned: this tests the hand alone
        data.qvel[ix.arm_dof] = 0.0
        mujoco.mj_forward(m, data)
        data.ctrl[ix.arm_actuators] = data.qfrc_bias[ix.arm_dof]  # no jerk within the step
        mujoco.mj_step(m, data)
    opening = data.qpos[ix.finger_qpos]
    assert np.allclose(opening, 0.005, atol=1e-3)  # stopped by the rod, not closed
    assert abs(opening[0] - opening[1]) < 1e-4  # the fingers stay coupled
    assert np.linalg.norm(data.qpos[rod_qpos:rod_qpos + 3] - start) < 2e-3  # held, not dropped
    pads = {m.geom(f"{side}{i}").id for side in robot.PAD_PREFIXES for i in range(1, 6)}
    rod_geom = m.body("rod").geomadr[0]
    touching = [c for c in data.contact[: data.ncon] if {c.geom1, c.geom2} & pads and rod_geom in (c.geom1, c.geom2)]
    assert len(touching) >= 4
