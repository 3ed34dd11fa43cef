"""The applied force in the observation as a named task setting (`EnvConfig.observe_force`, preset
`cpu-dagger-nocut-mid-target-sr4hz-forceobs`): every frame gets F / F_max and the last S_K action
one-hot after the paper's 27 values; the datasets keep the 27, and their rows get the same slots
rebuilt from the recorded force choices; a checkpoint trained with it is evaluated with it."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from tiny_agent import TINY

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.collect.collector import CollectConfig, collect_episodes, run_episode
from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.envs.observation import FRAME_SIZE, force_slots
from swrl_rlpd.eval.evaluate import PolicySpec, _make_worker
from swrl_rlpd.learners.checkpoint import CONFIG
from swrl_rlpd.learners.offline_data import load_offline
from swrl_rlpd.learners.presets import PRESETS, agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.policies.manual import ManualPolicy

ENV = "swrl_rlpd/HandwheelValve-v0"
PRESET = "cpu-dagger-nocut-mid-target-sr4hz-forceobs"


def _manual_episode(config: EnvConfig, steps: int):
    env = gym.make(ENV, config=config)
    policy = ManualPolicy(env.unwrapped)
    obs, _ = env.reset(seed=3)
    windows, forces, choices = [obs], [], []
    for _ in range(steps):
        action = policy.act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        windows.append(obs)
        forces.append(float(info["force"]))
        choices.append(int(action["force"]))
        if terminated or truncated:
            break
    env.close()
    return np.asarray(windows), np.asarray(forces), np.asarray(choices)


def test_the_frame_shows_the_force_and_the_last_choice_and_keeps_the_papers_values():
    config = EnvConfig(observe_force=True)
    env = gym.make(ENV, config=config)
    n_force = len(config.force_deltas)
    assert env.observation_space.shape == (10, FRAME_SIZE + 1 + n_force)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
    with_force, forces, choices = _manual_episode(config, 120)
    paper, _, paper_choices = _manual_episode(EnvConfig(), 120)
    np.testing.assert_array_equal(with_force[..., :FRAME_SIZE], paper)  # the same episode, bit for bit
    np.testing.assert_array_equal(choices, paper_choices)
    newest = with_force[:, -1, FRAME_SIZE:]
    assert np.all(newest[0] == 0.0)  # 0 N at the start, no choice yet
    np.testing.assert_allclose(newest[1:, 0], forces / config.max_force, rtol=1e-6)
    np.testing.assert_array_equal(newest[1:, 1:].argmax(-1), choices)
    assert np.all(newest[1:, 1:].sum(-1) == 1.0)
    # what the setting is for: one +0.5 N step against a held force is a whole slot apart here,
    # while the paper's 27 values of those frames differ by less than 0.01
    raised, held = np.flatnonzero(choices == 0), np.flatnonzero(choices == 1)
    assert raised.size and held.size
    raised = raised[1]  # newest[i + 1] is the frame after choice i
    assert np.abs(newest[raised + 1, 1:] - newest[held[0] + 1, 1:]).max() == 1.0
    step = np.abs(paper[raised + 1, -1, 7:14] - paper[raised, -1, 7:14]).max()
    assert step < 0.01


def test_rebuilt_slots_are_what_the_env_showed():
    config = EnvConfig(observe_force=True)
    windows, _, choices = _manual_episode(config, 300)
    start = np.zeros(len(choices), dtype=bool)
    start[0] = True
    before, after = force_slots(choices, start, config.force_deltas, config.force_scale, config.initial_force,
                                config.max_force)
    np.testing.assert_array_equal(before, windows[:-1, -1, FRAME_SIZE:])
    np.testing.assert_array_equal(after, windows[1:, -1, FRAME_SIZE:])


def test_datasets_keep_the_papers_frame_and_loading_rebuilds_the_slots():
    config = EnvConfig(observe_force=True, randomise=False, time_limit=0.5)
    env = gym.make(ENV, config=config)
    episode = run_episode(env, ManualPolicy(env.unwrapped), seed=0)
    assert episode[schema.OBS_STATE].shape[1:] == (FRAME_SIZE,)
    env.close()

    env = gym.make(ENV, config=EnvConfig(observe_force=True))
    data = load_offline(("datasets/handwheel_manual",), env, env.unwrapped.config, ENV)
    plain_env = gym.make(ENV)
    plain = load_offline(("datasets/handwheel_manual",), plain_env, plain_env.unwrapped.config, ENV)
    obs, nxt = data[schema.TD_OBS].numpy(), data["next", schema.TD_OBS].numpy()
    assert obs.shape[1:] == env.observation_space.shape == nxt.shape[1:]
    np.testing.assert_array_equal(obs[..., :FRAME_SIZE], plain[schema.TD_OBS].numpy())
    np.testing.assert_array_equal(nxt[..., :FRAME_SIZE], plain["next", schema.TD_OBS].numpy())
    assert all(env.observation_space.contains(obs[i]) for i in range(0, len(obs), 997))
    episode_index = data["episode_index"].numpy()
    same = np.flatnonzero(episode_index[1:] == episode_index[:-1])
    np.testing.assert_array_equal(nxt[same], obs[same + 1])  # within an episode, next is the next row
    first = np.flatnonzero(np.r_[True, episode_index[1:] != episode_index[:-1]])
    assert np.all(obs[first][..., FRAME_SIZE:] == 0.0)  # every episode starts at 0 N, no choice
    # along a row's own force choice the slots step as the env's force rule does
    choice = data[schema.TD_ACTION_FORCE].numpy()
    delta = (nxt[:, -1, FRAME_SIZE] - obs[:, -1, FRAME_SIZE]) * config.max_force
    free = (obs[:, -1, FRAME_SIZE] > 0.05) & (obs[:, -1, FRAME_SIZE] < 0.9)
    expected = np.asarray(config.force_deltas)[choice] * config.force_scale
    np.testing.assert_allclose(delta[free], expected[free], atol=1e-4)
    env.close()
    plain_env.close()


def test_the_preset_trains_and_evaluates_with_the_force_in_view(tmp_path):
    assert PRESETS[PRESET]["env"] == {**PRESETS["cpu-dagger-nocut-mid-target-sr4hz"]["env"], "observe_force": True}
    run = SwRLConfig(env=ENV, steps=3, learning_starts=1_000, out=str(tmp_path / "run"), quiet=True, preset=PRESET)
    trainer = SwRLTrainer("swrl", run, agent_config_for(PRESET, **TINY))
    width = FRAME_SIZE + 1 + len(EnvConfig().force_deltas)
    assert trainer.env.observation_space.shape == (10, width)
    trainer.train()
    assert json.loads((tmp_path / "run" / "checkpoint" / CONFIG).read_text())["env"]["observe_force"] is True
    env, _, _ = _make_worker(PolicySpec("swrl", ENV, str(tmp_path / "run")), {})
    assert env.unwrapped.config.observe_force and env.observation_space.shape == (10, width)
    plain = SwRLConfig(env=ENV, steps=3, learning_starts=1_000, out=str(tmp_path / "p"), quiet=True,
                       preset=PRESET, observe_force=False)
    assert SwRLTrainer("swrl", plain, agent_config_for(PRESET, **TINY)).env.observation_space.shape == (10, FRAME_SIZE)



def test_a_dataset_of_another_force_rule_is_refused_and_collection_records_the_rule(tmp_path):
    config = EnvConfig(observe_force=True, randomise=False, time_limit=0.1)
    result = collect_episodes(CollectConfig(env=ENV, episodes=1, out=str(tmp_path / "ds")),
                              env_kwargs={"config": config}, progress=False)
    meta = lerobot_io.read_collection_meta(result.root)
    assert meta["force_rule"] == schema.force_rule(config) == schema.recorded_force_rule({})
    env = gym.make(ENV, config=config)
    assert load_offline((str(result.root),), env, config, ENV)[schema.TD_OBS].shape[-1] == env.observation_space.shape[-1]
    meta["force_rule"]["force_scale"] = 2.0
    lerobot_io.write_collection_meta(result.root, meta)
    with pytest.raises(ValueError, match=r"another force rule: force_scale 2.0 \(the run: 5.0\)"):
        load_offline((str(result.root),), env, config, ENV)
    env.close()
