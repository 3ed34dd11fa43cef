"""Replay reads what the collector writes: the windows rebuilt from a collected LeRobot dataset are
exactly the observations the env returned while the episodes were recorded."""

from __future__ import annotations

import fake_articulated_env
import gymnasium as gym
import numpy as np

from swrl_rlpd.collect.collector import CollectConfig, collect_episodes
from swrl_rlpd.datasets import replay, schema
from swrl_rlpd.policies.manual import ManualPolicy

ENV = f"fake_articulated_env:{fake_articulated_env.ENV_ID}"


def test_windows_equal_the_env_observations(tmp_path):
    collect_episodes(CollectConfig(env=ENV, episodes=2, out=str(tmp_path / "ds"), seed=5), progress=False)
    env = gym.make(ENV)
    td = replay.load_lerobot_transitions(tmp_path / "ds", env.observation_space, env.action_space)
    policy = ManualPolicy(env)
    for episode in range(2):
        rows = (td[replay.EPISODE_INDEX] == episode).nonzero().flatten().tolist()
        obs, _ = env.reset(seed=5 + episode)  # the collector resets episode i with seed + i
        for row in rows:
            np.testing.assert_allclose(td[schema.TD_OBS][row].numpy(), obs, rtol=0, atol=1e-6)
            action = policy.act(obs)
            assert td[schema.TD_ACTION_FORCE][row].item() == action["force"]
            obs, reward, terminated, truncated, info = env.step(action)
            np.testing.assert_allclose(td["next", schema.TD_OBS][row].numpy(), obs, rtol=0, atol=1e-6)
            assert td["next", schema.TD_REWARD_SK][row].item() == np.float32(info["reward_sk"])
            assert bool(td["next", schema.TD_TERMINATED][row]) == terminated
            assert bool(td["next", schema.TD_TRUNCATED][row]) == truncated
        assert truncated  # the fake env ends on its time limit: bootstrapped, not terminal
