"""The Gymnasium / TorchRL surface of the four SwRL envs."""

import os
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.envs import observation as layout
from swrl_rlpd.envs.articulated_env import ArticulatedEnv, EnvConfig
from swrl_rlpd.envs.registration import ENV_IDS
from swrl_rlpd.envs.robot import normalise_q

INFO_KEYS = {
    "reward_sk", "reward_sr", "joint_pos", "joint_vel", "joint_vel_estimate", "grasped",
    "n_finger_contacts", "manipulability", "force", "termination", "success", "case",
}


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_gymnasium_check_env(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # rendering is checked separately: it needs an OpenGL backend
        check_env(env.unwrapped, skip_render_check=True)
    assert not [str(w.message) for w in caught if "gymnasium" in str(w.filename)]
    env.close()


@pytest.mark.parametrize("name, n_redundant", [("lever", 2), ("drawer", 3)])
def test_torchrl_wrapper_passes_check_env_specs(name, n_redundant):
    from torchrl.envs.utils import check_env_specs

    from swrl_rlpd.envs.torchrl_env import make_torchrl_env

    env = make_torchrl_env(name)
    check_env_specs(env)
    rollout = env.rollout(3)
    assert rollout["redundant"].shape == (3, n_redundant) and rollout["force"].shape == (3, 4)
    assert rollout["next", "observation"].shape == (3, layout.HISTORY, layout.FRAME_SIZE)
    with pytest.raises(ValueError, match="unknown SwRL env"):
        make_torchrl_env("fridge")


def test_spaces_attributes_and_info():
    env = gym.make("swrl_rlpd/HandwheelValve-v0").unwrapped
    assert env.observation_space.shape == (layout.HISTORY, layout.FRAME_SIZE)
    assert env.action_space["force"].n == 4 and env.action_space["redundant"].shape == (2,)
    assert env.object_name == "handwheel" and env.velocity_band == (0.7, 0.8)
    assert env.force_deltas == (0.1, 0.0, -0.1, -1.0) and env.near_limit_threshold == 0.92
    assert env.case_keys[:3] == ("x", "y", "z") and env.n_redundant == 2
    assert env.subspaces.describe()["S_R"] == ("gamma", "beta")
    obs, info = env.reset(seed=5)
    assert set(info) == INFO_KEYS and info["termination"] == "" and info["grasped"]
    assert tuple(info["case"]) == env.case_keys
    # the frame holds what observation.py says
    q = env.data.qpos[env.robot.arm_qpos]
    assert np.allclose(obs[-1, layout.Q_NORM], normalise_q(q), atol=1e-6)
    assert np.allclose(obs[0], obs[-1])  # the window starts filled with the first frame
    before = env.force
    obs, reward, terminated, truncated, info = env.step({"force": 0, "redundant": np.zeros(2, np.float32)})
    assert set(info) == INFO_KEYS
    assert info["force"] == pytest.approx(before + 0.1 * env.config.force_scale)
    assert reward == pytest.approx(info["reward_sk"] + info["reward_sr"])
    assert not np.allclose(obs[-1], obs[-2])


def test_seed_and_case_make_resets_reproducible():
    env = ArticulatedEnv("lever")
    obs_a, info_a = env.reset(seed=11)
    obs_b, info_b = env.reset(seed=11)
    assert info_a["case"] == info_b["case"] and np.array_equal(obs_a, obs_b)
    _, info_c = env.reset(seed=12)
    assert info_c["case"] != info_a["case"]
    _, info_d = env.reset(options={"case": {"radius": 0.08, "frictionloss": 1.0}})
    assert info_d["case"]["radius"] == 0.08 and info_d["case"]["x"] == env.decl.defaults["x"]


def test_bad_input_gives_clear_errors():
    env = ArticulatedEnv("door")
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"force": 0, "redundant": np.zeros(3, np.float32)})
    env.reset(seed=0)
    bad = [
        ({"force": 4, "redundant": np.zeros(3)}, "out of range"),
        ({"force": 1.5, "redundant": np.zeros(3)}, "integer"),
        ({"force": 0, "redundant": np.zeros(2)}, "shape"),
        ({"force": 0, "redundant": np.array([0.0, np.nan, 0.0])}, "finite"),
        ({"force": 0, "redundant": np.array([0.0, 2.0, 0.0])}, r"\[-1, 1\]"),
        ({"force": 0}, "keys"),
        (np.zeros(4), "dict"),
    ]
    for action, message in bad:
        with pytest.raises(ValueError, match=message):
            env.step(action)
    env.step({"force": np.int64(1), "redundant": np.zeros(3, np.float32)})  # numpy ints are fine
    with pytest.raises(ValueError, match="valid keys"):
        env.reset(options={"case": {"width": 1.0}})
    with pytest.raises(ValueError, match="only option"):
        env.reset(options={"speed": 1})
    with pytest.raises(ValueError, match="unknown object"):
        ArticulatedEnv("fridge")
    with pytest.raises(ValueError, match="controller"):
        ArticulatedEnv("door", config=EnvConfig(controller="matlab"))


def test_time_limit_truncates_with_success():
    env = ArticulatedEnv("handwheel", config=EnvConfig(randomise=False, time_limit=0.05))
    env.reset(seed=0)
    for _ in range(5):
        _, _, terminated, truncated, info = env.step({"force": 1, "redundant": np.zeros(2, np.float32)})
    assert truncated and not terminated and info["termination"] == "time_limit" and info["success"]


def test_render_rgb_array_or_clear_error():
    # a fresh process, because MuJoCo picks its OpenGL backend at import
    code = (
        "import gymnasium as gym, swrl_rlpd\n"
        "env = gym.make('swrl_rlpd/Drawer-v0', render_mode='rgb_array')\n"
        "env.reset(seed=0)\n"
        "try:\n"
        "    img = env.render(); print('IMAGE', img.shape, img.dtype, int(img.std() > 1))\n"
        "except RuntimeError as err:\n"
        "    print('ERROR', err)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
        env={**os.environ, "MUJOCO_GL": "egl"},
    )
    out = result.stdout
    assert ("IMAGE (360, 480, 3) uint8 1" in out) or ("ERROR rendering needs an OpenGL backend" in out), result.stderr
    assert ArticulatedEnv("drawer").render() is None  # no render_mode: nothing to draw


def test_posture_pull_is_an_env_setting_that_acts():
    finals = []
    for kp, kd in ((5.0, 1.0), (0.0, 0.0)):
        env = ArticulatedEnv("handwheel", config=EnvConfig(randomise=False, posture_kp=kp, posture_kd=kd))
        env.reset(seed=0)
        assert (env.controller.config.nullspace_kp, env.controller.config.nullspace_kd) == (kp, kd)
        for _ in range(30):
            obs, *_ = env.step({"force": 0, "redundant": np.zeros(env.n_redundant, dtype=np.float32)})
        finals.append(obs[-1, :7].copy())
    assert not np.allclose(finals[0], finals[1], atol=1e-6)  # the pull changes the arm's null-space motion
