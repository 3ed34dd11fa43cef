"""The Manual controller and the collector on the real SwRL envs."""

import gymnasium as gym
import numpy as np
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from swrl_rlpd.collect.collector import CollectConfig, collect_episodes, run_episode
from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.datasets.validate import validate_dataset
from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.policies.manual import ManualPolicy


def _final_positions(env_id: str, seeds) -> np.ndarray:
    env = gym.make(env_id, config=EnvConfig(randomise=False))
    policy = ManualPolicy(env)
    finals = [run_episode(env, policy, seed)[schema.OBJECT_JOINT_POS][-1, 0] for seed in seeds]
    env.close()
    return np.array(finals)


def test_manual_turns_the_default_handwheel_more_than_120_degrees():
    turned = np.degrees(np.abs(_final_positions("swrl_rlpd/HandwheelValve-v0", range(10))))
    assert turned.mean() > 120.0, turned


def test_manual_opens_the_default_drawer_more_than_20_cm():
    opened = np.abs(_final_positions("swrl_rlpd/Drawer-v0", [0]))
    assert opened[0] > 0.2, opened


def test_collect_a_drawer_episode_into_a_valid_dataset(tmp_path):
    out = tmp_path / "drawer"
    result = collect_episodes(
        CollectConfig(env="swrl_rlpd/Drawer-v0", episodes=1, out=str(out), seed=3), progress=False
    )
    assert result.episodes_written == 1
    assert validate_dataset(out) == []
    ds = LeRobotDataset("local/drawer", root=out)
    env = gym.make("swrl_rlpd/Drawer-v0")
    base = env.unwrapped
    assert ds.features[schema.ACTION_REDUNDANT]["shape"] == (base.n_redundant,)
    assert ds.features[schema.CASE_PARAMS]["names"] == list(base.case_keys)
    assert ds[0]["task"] == "open the drawer"
    assert lerobot_io.read_collection_meta(out)["object_name"] == "drawer"
