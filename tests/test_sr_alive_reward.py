"""R_SR's alive term: the paper's "always" and the named "progress" setting, and the relabelling of
recorded (always) offline data into progress rewards, which must equal what the env pays."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from tiny_agent import TINY

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.datasets import schema
from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.envs.rewards import PROGRESS_FRACTION, alive_gate, relabel_alive
from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.policies.manual import ManualPolicy

BAND = (0.7, 0.8)


def test_alive_gate_modes():
    assert alive_gate(0.0, BAND, "always") == 1.0
    assert alive_gate(0.0, BAND, "progress") == 0.0
    assert alive_gate(-1.0, BAND, "progress") == 0.0  # turning backwards is not progress
    assert alive_gate(PROGRESS_FRACTION * BAND[0] + 1e-6, BAND, "progress") == 1.0
    with pytest.raises(ValueError, match="always, progress"):
        alive_gate(0.0, BAND, "sometimes")
    with pytest.raises(ValueError, match="sr_alive"):
        gym.make("swrl_rlpd/HandwheelValve-v0", config=EnvConfig(sr_alive="sometimes"))


def _manual_episode(mode: str, seed: int):
    env = gym.make("swrl_rlpd/HandwheelValve-v0", config=EnvConfig(sr_alive=mode))
    policy, rows = ManualPolicy(env), []
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        rows.append((info["reward_sr"], info["reward_sk"], info["joint_vel"]))
        if terminated or truncated:
            return np.array(rows)


def test_relabelled_always_rewards_equal_the_progress_env():
    always, progress = _manual_episode("always", 3), _manual_episode("progress", 3)
    np.testing.assert_array_equal(always[:, 2], progress[:, 2])  # the reward does not change the physics
    relabelled = relabel_alive(always[:, 0], always[:, 1], always[:, 2], BAND, "progress", -100.0)
    np.testing.assert_allclose(relabelled, progress[:, 0], atol=1e-9)
    stalled = always[:, 2] < PROGRESS_FRACTION * BAND[0]
    assert stalled.any() and (~stalled).any()  # the ramp-up stalls, then the valve turns
    np.testing.assert_array_equal(progress[stalled, 0], 0.0)
    np.testing.assert_array_equal(progress[~stalled, 0], always[~stalled, 0])


def test_failure_steps_keep_the_terminal_reward():
    sr = np.array([1.0, -100.0, 0.9])
    sk = np.array([0.0, -100.0, 1.0])
    vel = np.array([0.0, 0.0, 0.75])
    np.testing.assert_array_equal(relabel_alive(sr, sk, vel, BAND, "progress", -100.0), [0.0, -100.0, 0.9])
    torch.testing.assert_close(
        relabel_alive(torch.tensor(sr), torch.tensor(sk), torch.tensor(vel), BAND, "progress", -100.0),
        torch.tensor([0.0, -100.0, 0.9], dtype=torch.float64),
    )


def test_trainer_relabels_its_offline_rows(tmp_path):
    rewards = {}
    for mode in ("always", "progress"):
        run = SwRLConfig(steps=10, out=str(tmp_path / mode), preset="cpu-bc", sr_alive=mode, quiet=True)
        trainer = SwRLTrainer("swrl", run, agent_config_for("cpu-bc", **TINY))
        assert trainer.env.unwrapped.config.sr_alive == mode
        data = trainer._offline_data()
        rewards[mode] = data["next", schema.TD_REWARD_SR].reshape(-1)
        velocity = data["next", schema.TD_OBJECT_JOINT_VEL].reshape(-1)
    stalled = velocity < PROGRESS_FRACTION * BAND[0]
    failed = data["next", schema.TD_REWARD_SK].reshape(-1) == -100.0
    assert bool(stalled.any())
    torch.testing.assert_close(rewards["progress"][~stalled], rewards["always"][~stalled])
    torch.testing.assert_close(rewards["progress"][stalled & ~failed], torch.zeros(int((stalled & ~failed).sum())))
    # the preset carries the setting when the flag is not given
    run = SwRLConfig(steps=10, out=str(tmp_path / "preset"), preset="cpu-bc-progress", quiet=True)
    assert SwRLTrainer("swrl", run, agent_config_for("cpu-bc-progress", **TINY)).env.unwrapped.config.sr_alive == "progress"
