"""The per-step calls added for the env: step_to (set_target + step in one), read_state (arm q,
torque, TCP pose in {O} into one buffer) and the contact report over given geom-pair classes, the same in C++
and the numpy twin, and equal to what they stand for; bad input is refused."""

import mujoco
import numpy as np
import pytest

from swrl_rlpd.envs.articulated_env import ArticulatedEnv, EnvConfig
from swrl_rlpd.envs.controller import HybridController, NumpyHybridController
from swrl_rlpd.envs.controller.interface import STATE_SIZE
from swrl_rlpd.envs.rewards import collision_penalty, contact_classes
from swrl_rlpd.envs.robot import load_robot_spec


@pytest.fixture(scope="module")
def pushed_drawer():
    """The grasped default drawer with the arm pushed down into the drawer and the floor: contacts of
    every class, some of them without constraint rows."""
    env = ArticulatedEnv("drawer", config=EnvConfig(randomise=False))
    env.reset(seed=0)
    m, d = env.model, env.data
    for j in (1, 3):
        d.qpos[env.robot.arm_qpos[j]] += 0.3
    mujoco.mj_forward(m, d)
    return env


def _expected_report(data, classes):
    contacts = [data.contact[i] for i in range(data.ncon)]
    kinds = [classes[c.geom[0], c.geom[1]] for c in contacts]
    counted = sum(k == 1 for k in kinds)
    forces = [data.efc_force[c.efc_address] for c, k in zip(contacts, kinds) if k == 2 and c.efc_address >= 0]
    return counted, forces


@pytest.mark.parametrize("cls", [HybridController, NumpyHybridController])
def test_contact_report_counts_and_forces_per_class(pushed_drawer, cls):
    env = pushed_drawer
    scene = env.scene
    classes = contact_classes(scene.robot_geom, scene.finger_geom, scene.object_geom)
    ctrl = cls(env.model, env.data)
    ctrl.set_contact_classes(classes)
    counted, forces = ctrl.contact_report()
    exp_counted, exp_forces = _expected_report(env.data, classes)
    kinds = {classes[g[0], g[1]] for g in env.data.contact.geom}
    assert {1, 2} <= kinds and exp_counted > 0 and len(exp_forces) > 0  # the state exercises both
    assert counted == exp_counted
    assert forces == exp_forces
    # a different classification changes the report: everything counted, no forces
    ctrl.set_contact_classes(np.ones_like(classes))
    assert ctrl.contact_report() == (env.data.ncon, [])


def test_contact_classes_and_penalty():
    robot = np.array([1, 1, 1, 0, 0, 0], dtype=bool)
    finger = np.array([0, 1, 1, 0, 0, 0], dtype=bool)
    obj = np.array([0, 0, 0, 1, 1, 0], dtype=bool)  # geom 5 is the world
    classes = contact_classes(robot, finger, obj)
    assert classes[1, 3] == classes[4, 2] == 1  # finger-object: the grasp
    assert classes[0, 3] == classes[0, 5] == classes[1, 2] == classes[2, 5] == 2  # robot vs anything else
    assert classes[3, 5] == classes[3, 4] == 0  # object vs world: no robot involved
    assert (classes == classes.T).all()
    assert collision_penalty([]) == 0.0
    assert collision_penalty([1.0, -3.0]) == pytest.approx(np.log(2.0) + np.log(4.0))


@pytest.mark.parametrize("cls", [HybridController, NumpyHybridController])
def test_read_state_matches_the_single_readouts(pushed_drawer, cls):
    env = pushed_drawer
    ctrl = cls(env.model, env.data)
    ctrl.set_object_frame(env.frame_pos, env.frame_rot)
    ctrl.step(3)
    out = np.full(STATE_SIZE, np.nan)
    ctrl.read_state(out)
    pos, rot = ctrl.tcp_pose()
    assert np.array_equal(out[:7], env.data.qpos[env.robot.arm_qpos])
    assert np.array_equal(out[7:14], ctrl.torque) and np.abs(out[7:14]).max() > 0
    assert np.array_equal(out[14:17], pos) and np.array_equal(out[17:26], rot.reshape(9))


@pytest.mark.parametrize("cls", [HybridController, NumpyHybridController])
def test_bad_buffers_and_classes_are_refused(pushed_drawer, cls):
    env = pushed_drawer
    ctrl = cls(env.model, env.data)
    with pytest.raises(RuntimeError, match="set_contact_classes"):
        ctrl.contact_report()
    for bad in (np.zeros(STATE_SIZE, np.float32), np.zeros(STATE_SIZE - 1), np.zeros(2 * STATE_SIZE)[::2],
                [0.0] * STATE_SIZE):
        with pytest.raises(ValueError, match="out must be"):
            ctrl.read_state(bad)
    n = env.model.ngeom
    for bad in (np.zeros((n, n - 1), int), np.full((n, n), 3), np.zeros((n, n))):
        with pytest.raises(ValueError, match="classes must"):
            ctrl.set_contact_classes(bad)


@pytest.mark.parametrize("cls", [HybridController, NumpyHybridController])
def test_step_to_equals_set_target_then_step(cls):
    model = load_robot_spec().compile()
    runs = []
    for packed in (False, True):
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
        mujoco.mj_forward(model, data)
        ctrl = cls(model, data)
        pos, quat, vel, force = [0.5, 0.05, 0.45], [0.0, 1.0, 0.0, 0.0], [0.01] * 6, [0.0, 0.0, 1.0, 0, 0, 0]
        for _ in range(3):
            if packed:
                ctrl.step_to(np.concatenate([pos, quat, vel, force]), 10)
            else:
                ctrl.set_target(pos, quat, vel, force, 10)
                ctrl.step(10)
        runs.append((data.qpos.copy(), data.qvel.copy(), ctrl.torque))
    for a, b in zip(*runs):
        assert np.array_equal(a, b)
    with pytest.raises(ValueError, match="target"):
        ctrl.step_to(np.zeros(18), 10)
    with pytest.raises(ValueError, match="quat"):
        ctrl.step_to(np.concatenate([pos, [0.0, 2.0, 0.0, 0.0], vel, force]), 10)
    with pytest.raises(ValueError, match="target"):
        ctrl.step_to(np.concatenate([pos, quat, vel, [np.nan] * 6]), 10)
    with pytest.raises(ValueError, match="n_ticks"):
        ctrl.step_to(np.concatenate([pos, quat, vel, force]), 0)
