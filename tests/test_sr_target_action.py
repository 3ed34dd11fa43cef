"""The S_R action as a pose target (`EnvConfig.sr_action = "target"`, preset
`cpu-dagger-nocut-mid-target`): the planner's PD loop turns it into the paper's acceleration."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from tiny_agent import TINY

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.learners.checkpoint import config_differences
from swrl_rlpd.learners.presets import agent_config_for, env_settings_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.policies.manual import ManualPolicy
from swrl_rlpd.policies.tilted import TiltedDemonstrator

ENV = "swrl_rlpd/HandwheelValve-v0"


class HeldAction:
    def __init__(self, redundant):
        self.redundant = np.asarray(redundant, dtype=np.float32)

    def reset(self):
        pass

    def act(self, obs):
        return {"force": 1, "redundant": self.redundant}


def _rollout(config: EnvConfig, make_policy, steps: int, seed: int = 3) -> list[tuple]:
    env = gym.make(ENV, config=config)
    obs, _ = env.reset(seed=seed)
    policy = make_policy(env)
    policy.reset()
    out = []
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        out.append((float(info["joint_pos"]), float(info["reward_sr"]), tuple(env.unwrapped.planner.offset)))
        if terminated or truncated:
            break
    return out


def test_the_manual_episodes_are_the_same_under_either_s_r_action():
    # the Manual rule's S_R action 0 holds the grasp pose either way, so its datasets serve both
    acceleration = _rollout(EnvConfig(max_rot_offset=0.3), ManualPolicy, 150)
    target = _rollout(EnvConfig(max_rot_offset=0.3, sr_action="target"), ManualPolicy, 150)
    assert len(acceleration) == 150 and acceleration == target


def test_a_held_target_is_a_held_pose_and_a_held_acceleration_is_not():
    clamp = 0.3
    target = _rollout(EnvConfig(max_rot_offset=clamp, sr_action="target"), lambda env: HeldAction([1.0, -0.5]), 400)
    final = np.array(target[-1][2])
    np.testing.assert_allclose(final, [clamp, -0.5 * clamp], atol=0.01)
    # 0.5 s in, the pose is still on its way (the loop's bandwidth), not jumped there
    assert 0.0 < target[49][2][0] < 0.8 * clamp
    # the same action as an acceleration pushes both rotations to the clamp
    acceleration = _rollout(EnvConfig(max_rot_offset=clamp), lambda env: HeldAction([1.0, -0.5]), 400)
    np.testing.assert_allclose(acceleration[-1][2], [clamp, -clamp])


def test_the_tilted_demonstrator_drives_the_same_episode_under_either_s_r_action():
    make = lambda env: TiltedDemonstrator(env, max_tilt=0.3)  # noqa: E731
    acceleration = _rollout(EnvConfig(max_rot_offset=0.3), make, 200, seed=5)
    target = _rollout(EnvConfig(max_rot_offset=0.3, sr_action="target"), make, 200, seed=5)
    assert abs(acceleration[-1][2][0]) > 0.02  # it did tilt
    np.testing.assert_allclose(np.array([s[2] for s in target]), np.array([s[2] for s in acceleration]), atol=1e-6)


def test_an_unknown_s_r_action_is_refused_by_name():
    with pytest.raises(ValueError, match="sr_action must be one of acceleration, target"):
        gym.make(ENV, config=EnvConfig(sr_action="velocity"))


def test_the_preset_trains_and_records_the_target_action(tmp_path):
    preset = "cpu-dagger-nocut-mid-target"
    run = SwRLConfig(steps=10, out=str(tmp_path / "p"), preset=preset, quiet=True)
    assert env_settings_for(run)["sr_action"] == "target"
    trainer = SwRLTrainer("swrl", run, agent_config_for(preset, **TINY))
    assert trainer.env.unwrapped.config.sr_action == "target"
    assert trainer.full_config()["env"]["sr_action"] == "target"  # its evaluations act through it
    assert trainer._offline_data().batch_size[0] > 0  # the Manual demonstrations hold the pose: accepted
    # the paper's acceleration stays the default and is not written into older presets' settings
    assert "sr_action" not in env_settings_for(SwRLConfig(steps=10, out=str(tmp_path / "d"), preset="cpu-dagger-nocut-mid"))


def test_demonstrations_with_s_r_accelerations_are_refused_for_a_target_run(tmp_path):
    run = SwRLConfig(steps=10, out=str(tmp_path / "t"), preset="cpu-dagger-nocut-mid-target",
                     dataset=["datasets/handwheel_tilted"], quiet=True)
    with pytest.raises(ValueError, match="handwheel_tilted are accelerations .* --sr-action acceleration"):
        SwRLTrainer("swrl", run, agent_config_for("cpu-dagger-nocut-mid-target", **TINY))


def test_a_run_field_added_after_a_checkpoint_matches_at_its_default():
    saved = {"run": {"steps": 10}}
    assert config_differences(saved, {"run": {"steps": 10, "sr_action": None}}) == []
    assert config_differences(saved, {"run": {"steps": 10, "sr_action": "target"}}) == ["run.sr_action: <absent> -> target"]
    # a TQC field added later matches at the value older runs had, and only there
    assert config_differences({"agent": {"gamma": 0.99}}, {"agent": {"gamma": 0.99, "action_repeat": 1}}) == []
    assert config_differences({"agent": {"gamma": 0.99}}, {"agent": {"gamma": 0.99, "action_repeat": 10}}) == [
        "agent.action_repeat: <absent> -> 10"]
