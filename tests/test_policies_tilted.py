"""The exploratory demonstrator (policies/tilted.py) and the collection that records it."""

import gymnasium as gym
import numpy as np
import pytest

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.collect.collector import CollectConfig, collect_episodes
from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.policies.manual import ManualPolicy
from swrl_rlpd.policies.tilted import TiltedDemonstrator


def _tilt_after(env, policy, seed, steps):
    obs, _ = env.reset(seed=seed)
    policy.reset()
    rule = ManualPolicy(env, near_limit_cut=False)
    for _ in range(steps):
        action = policy.act(obs)
        assert action["force"] == rule.act(obs)["force"], "the force is not the band rule's"
        obs, _, terminated, truncated, _ = env.step(action)
        assert not (terminated or truncated)
    return policy.tilt.copy(), np.asarray(env.unwrapped.planner.offset)


def test_each_episode_holds_the_s_r_rotations_at_its_own_tilt_drawn_from_its_seed():
    env = gym.make("swrl_rlpd/HandwheelValve-v0", config=EnvConfig(randomise=False))
    policy = TiltedDemonstrator(env, max_tilt=0.3)
    tilts = {}
    for seed in (0, 1):
        tilt, offset = _tilt_after(env, policy, seed, steps=300)
        assert np.all(np.abs(tilt) <= 0.3) and np.abs(tilt).min() > 0
        assert np.abs(offset - tilt).max() < 0.01, (offset, tilt)  # the PD loop has carried the pose there
        tilts[seed] = tilt
    assert not np.allclose(tilts[0], tilts[1]), "two seeds drew the same tilt"
    again, _ = _tilt_after(env, policy, 0, steps=1)
    assert np.array_equal(again, tilts[0]), "the same seed drew another tilt"


def test_the_s_r_translation_stays_at_the_grasp():
    env = gym.make("swrl_rlpd/Drawer-v0", config=EnvConfig(randomise=False))  # S_R: a translation and two rotations
    policy = TiltedDemonstrator(env, max_tilt=0.2)
    assert policy.is_rotation.tolist() == [False, True, True]
    tilt, offset = _tilt_after(env, policy, 0, steps=60)
    assert tilt[0] == 0 and offset[0] == 0 and np.abs(offset[1:]).min() > 0


def test_a_tilted_collection_records_its_demonstrator_and_resumes_only_with_it(tmp_path):
    out = tmp_path / "drawer_tilted"
    config = CollectConfig(env="swrl_rlpd/Drawer-v0", episodes=1, out=str(out), rule="manual-nocut", demo_tilt=0.2)
    collect_episodes(config, progress=False)
    meta = lerobot_io.read_collection_meta(out)
    assert meta["controller"] == "swrl_rlpd.policies.tilted.TiltedDemonstrator(max_tilt=0.2, near_limit_cut=False)"
    assert "--rule manual-nocut --demo-tilt 0.2" in meta["commands"][0]
    episode = next(lerobot_io.iter_episodes(out))
    redundant = episode[schema.ACTION_REDUNDANT]
    assert np.all(redundant[:, 0] == 0) and np.abs(redundant[:, 1:]).max() > 0.1  # rotations driven, translation not
    with pytest.raises(ValueError, match="--demo-tilt it was collected with"):
        collect_episodes(CollectConfig(env="swrl_rlpd/Drawer-v0", episodes=2, out=str(out), resume=True), progress=False)


@pytest.mark.parametrize(("field", "value", "message"), [("demo_tilt", -0.1, "--demo-tilt must be >= 0"),
                                                         ("rule", "manaul", "--rule must be one of")])
def test_a_bad_demonstrator_setting_is_refused_by_name(tmp_path, field, value, message):
    config = CollectConfig(env="swrl_rlpd/Drawer-v0", episodes=1, out=str(tmp_path / "x"), **{field: value})
    with pytest.raises(ValueError, match=message):
        collect_episodes(config, progress=False)
    assert not (tmp_path / "x").exists()
