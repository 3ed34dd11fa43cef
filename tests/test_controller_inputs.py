"""Bad input is refused with a ValueError naming the argument and changes nothing; divergence is
reported as SimulationDiverged with zeroed, finite torques. Both for C++ and the numpy twin."""

import mujoco
import numpy as np
import pytest

from swrl_rlpd.envs.controller import (
    ControllerConfig,
    HybridController,
    NumpyHybridController,
    SimulationDiverged,
)
from swrl_rlpd.envs.robot import RobotIndices, load_robot_spec

CONTROLLERS = [HybridController, NumpyHybridController]
UNIT_QUAT = np.array([0.0, 1.0, 0.0, 0.0])


@pytest.fixture
def setup(request):
    model = load_robot_spec().compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    ctrl = request.param(model, data)
    ctrl.set_target([0.55, 0.01, 0.5], UNIT_QUAT, np.zeros(6), np.zeros(6), 10)
    ctrl.step(3)  # mid-interpolation, so a changed reference would show in the torque
    return model, data, ctrl


def _snapshot(data, ctrl):
    return (data.qpos.copy(), data.qvel.copy(), data.ctrl.copy(), data.time, ctrl.compute_torque(), ctrl.torque)


BAD_CALLS = [
    ("rot", lambda c: c.set_object_frame([0, 0, 0], np.diag([1.0, 1.0, 1.1]))),  # not orthonormal
    ("rot", lambda c: c.set_object_frame([0, 0, 0], np.diag([1.0, 1.0, -1.0]))),  # a reflection
    ("rot", lambda c: c.set_object_frame([0, 0, 0], np.eye(2))),
    ("pos", lambda c: c.set_object_frame([0, np.nan, 0], np.eye(3))),
    ("s", lambda c: c.set_selection([1, 1, 0, 1, 1])),
    ("s", lambda c: c.set_selection([1, 1, 0.5, 1, 1, 1])),
    ("kp", lambda c: c.set_gains(np.ones(5), np.ones(6))),
    ("kd", lambda c: c.set_gains(np.ones(6), np.ones(7))),
    ("kp", lambda c: c.set_gains([1, 1, -1, 1, 1, 1], np.ones(6))),
    ("kd", lambda c: c.set_gains(np.ones(6), [1, 1, np.inf, 1, 1, 1])),
    ("pos", lambda c: c.set_target([0.5, np.nan, 0.5], UNIT_QUAT, np.zeros(6), np.zeros(6), 10)),
    ("pos", lambda c: c.set_target([0.5, 0.5], UNIT_QUAT, np.zeros(6), np.zeros(6), 10)),
    ("quat", lambda c: c.set_target([0.5, 0, 0.5], [0, 2.0, 0, 0], np.zeros(6), np.zeros(6), 10)),
    ("quat", lambda c: c.set_target([0.5, 0, 0.5], [np.nan, 1, 0, 0], np.zeros(6), np.zeros(6), 10)),
    ("vel", lambda c: c.set_target([0.5, 0, 0.5], UNIT_QUAT, [0, 0, np.inf, 0, 0, 0], np.zeros(6), 10)),
    ("force", lambda c: c.set_target([0.5, 0, 0.5], UNIT_QUAT, np.zeros(6), [np.nan] * 6, 10)),
    ("force", lambda c: c.set_target([0.5, 0, 0.5], UNIT_QUAT, np.zeros(6), np.zeros(3), 10)),
    ("n_ticks", lambda c: c.set_target([0.5, 0, 0.5], UNIT_QUAT, np.zeros(6), np.zeros(6), 0)),
    ("n_ticks", lambda c: c.set_target([0.5, 0, 0.5], UNIT_QUAT, np.zeros(6), np.zeros(6), 2.5)),
    ("width", lambda c: c.set_gripper(0.05)),
    ("width", lambda c: c.set_gripper(np.nan)),
    ("n_ticks", lambda c: c.step(0)),
]


@pytest.mark.parametrize("setup", CONTROLLERS, indirect=True, ids=["cpp", "numpy"])
@pytest.mark.parametrize("name,call", BAD_CALLS, ids=[f"{n}{i}" for i, (n, _) in enumerate(BAD_CALLS)])
def test_bad_input_names_the_argument_and_changes_nothing(setup, name, call):
    model, data, ctrl = setup
    before = _snapshot(data, ctrl)
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        call(ctrl)
    after = _snapshot(data, ctrl)
    for a, b in zip(before, after):
        assert np.array_equal(a, b)
    ctrl.step(10)  # and the controller still works
    assert np.all(np.isfinite(ctrl.torque))


@pytest.mark.parametrize("cls", CONTROLLERS, ids=["cpp", "numpy"])
def test_bad_config_is_refused(cls):
    model = load_robot_spec().compile()
    data = mujoco.MjData(model)
    with pytest.raises(ValueError, match="kp"):
        cls(model, data, ControllerConfig(kp=(1.0,) * 5))
    with pytest.raises(ValueError, match="posture"):
        cls(model, data, ControllerConfig(posture=(0.0,) * 6))
    with pytest.raises(ValueError, match="max_damping"):
        cls(model, data, ControllerConfig(max_damping=0.0))
    with pytest.raises(ValueError, match="fr3_joint1"):
        cls(mujoco.MjModel.from_xml_string("<mujoco/>"), mujoco.MjData(mujoco.MjModel.from_xml_string("<mujoco/>")))


def _assert_diverged(data, ctrl):
    with pytest.raises(SimulationDiverged, match="diverged"):
        ctrl.step(10)
    assert np.array_equal(ctrl.torque, np.zeros(7))
    assert np.all(data.ctrl[RobotIndices.from_model(data.model).arm_actuators] == 0.0)


@pytest.mark.parametrize("setup", CONTROLLERS, indirect=True, ids=["cpp", "numpy"])
def test_nan_velocity_is_reported_not_propagated(setup):
    _, data, ctrl = setup
    data.qvel[2] = np.nan
    _assert_diverged(data, ctrl)
    assert np.all(np.isfinite(ctrl.compute_torque()))


@pytest.mark.parametrize("setup", CONTROLLERS, indirect=True, ids=["cpp", "numpy"])
def test_instability_warning_is_reported(setup):
    model, data, ctrl = setup
    hand = model.body("hand").id
    data.xfrc_applied[hand, :3] = [1e12, 0.0, 0.0]  # blows qacc past MuJoCo's "huge value" check
    warnings = data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
    _assert_diverged(data, ctrl)
    assert data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > warnings
