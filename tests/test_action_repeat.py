"""A policy that decides every k env steps (`TQCConfig.action_repeat`, `--sr-action-repeat`, preset
`cpu-dagger-nocut-mid-sr10hz`): it holds its action in between, each stored transition is one
decision's k-step sum, and only offline rows whose action is held for their k steps are kept."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from episode_rows import episode_rows, stream
from tiny_agent import TINY

from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.nstep import HeldActionQueue, held_action_transitions
from swrl_rlpd.learners.presets import agent_config_for, policy_overrides
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.learners.swrl_policy import load_policy
from swrl_rlpd.learners.tqc import TQCAgent, TQCConfig
from swrl_rlpd.learners.train_tqc import TrainTQCConfig, train

GAMMA = 0.9


def test_the_agent_holds_each_decision_for_k_steps_and_decides_anew_each_episode():
    agent = TQCAgent(gym.spaces.Box(-1, 1, (3,)), gym.spaces.Box(-1, 1, (2,)), TQCConfig(**TINY, action_repeat=3))
    agent.start_episode(10)
    obs = np.zeros(3, dtype=np.float32)
    actions = [agent.act(obs) for _ in range(7)]  # sampled: every decision draws a new action
    for i in (1, 2, 4, 5):
        np.testing.assert_array_equal(actions[i], actions[i - 1])
    assert not np.array_equal(actions[3], actions[2]) and not np.array_equal(actions[6], actions[5])
    agent.start_episode(10)
    assert not np.array_equal(agent.act(obs), actions[6])  # a new episode starts with a decision


def test_one_transition_per_decision_online_and_only_held_actions_offline():
    episodes = [episode_rows([1.0, 0.0, 2.0, 1.0, 3.0], True), episode_rows([4.0, 1.0], False)]
    stored, released_at = stream(HeldActionQueue(schema.TD_REWARD, GAMMA, 3), episodes)
    assert released_at == [0, 0, 1, 0, 1, 0, 1]  # at every third step and at each episode's end
    g = GAMMA
    assert [float(t["next", schema.TD_REWARD]) for t in stored] == pytest.approx([1 + 2 * g * g, 1 + 3 * g, 4 + g])
    assert [float(t["next", schema.TD_DISCOUNT]) for t in stored] == pytest.approx([g**3, g**2, g**2])
    assert [float(t[schema.TD_OBS]) for t in stored] == [0, 3, 0]  # each decision's own step
    assert [float(t["next", schema.TD_OBS]) for t in stored] == [3, 5, 2]
    assert [bool(t["next", schema.TD_TERMINATED]) for t in stored] == [False, True, False]
    # offline: the rows' actions are the step numbers, so only a row whose window is one step (the
    # episode's last) holds its action; with the action held throughout, every row is a decision
    td, episode = torch.cat(episodes), torch.tensor([0] * 5 + [1] * 2)
    assert held_action_transitions(td, episode, schema.TD_REWARD, schema.TD_ACTION, GAMMA, 3)[schema.TD_OBS].flatten().tolist() == [4, 1]
    td[schema.TD_ACTION] = torch.zeros_like(td[schema.TD_ACTION])
    held = held_action_transitions(td, episode, schema.TD_REWARD, schema.TD_ACTION, GAMMA, 3)
    assert len(held) == 7
    assert held["next", schema.TD_REWARD].flatten().tolist() == pytest.approx([1 + 2 * g * g, 2 * g + g * g, 2 + g + 3 * g * g, 1 + 3 * g, 3, 4 + g, 1])


def test_swrl_holds_the_s_r_action_for_ten_steps_and_stores_one_row_per_decision(tmp_path):
    preset = "cpu-dagger-nocut-mid-sr10hz"
    config = SwRLConfig(env="swrl_rlpd/HandwheelValve-v0", steps=45, out=str(tmp_path / "run"), preset=preset,
                        learning_starts=20, update_every=4, updates_per_round=1, quiet=True, seed=3, parallel_learners=False)
    trainer = SwRLTrainer("swrl", config, agent_config_for(preset, **TINY))
    assert trainer.agents["sr"].config.action_repeat == 10 and trainer.agents["sk"].config.action_repeat == 1
    summary = trainer.train()
    assert summary["updates"]["sr"] > 0
    assert len(trainer.buffers["sk"]) == 45
    sr = trainer.buffers["sr"].storage[: len(trainer.buffers["sr"])]
    assert len(sr) == 4 and len(trainer.target_queues["sr"]) == 5  # decisions at steps 0, 10, 20, 30; 40 in progress
    gamma = trainer.agents["sr"].config.gamma
    torch.testing.assert_close(sr["next", schema.TD_DISCOUNT].flatten(), torch.full((4,), gamma**10))
    # each S_R row is its decision's first observation; the S_K rows of those steps have the same
    sk = trainer.buffers["sk"].storage[:45]
    torch.testing.assert_close(sr[schema.TD_OBS], sk[schema.TD_OBS][::10][:4])
    offline = trainer.replays["sr"].offline.storage[:]
    assert len(offline) > 0 and (offline["next", schema.TD_DISCOUNT] < gamma**9 + 1e-6).float().mean() > 0.95
    # the vanilla baseline's one action carries the force, which decides every step
    assert "action_repeat" not in policy_overrides(config)["vanilla"]
    # its evaluation decides as it trained: S_R every 10 steps, S_K every step
    policy = load_policy("swrl", tmp_path / "run", trainer.env, deterministic=False)
    policy.reset()
    obs, _ = trainer.env.reset(seed=0)
    actions = [policy.act(obs) for _ in range(11)]
    assert all(np.array_equal(a["redundant"], actions[0]["redundant"]) for a in actions[:10])
    assert not np.array_equal(actions[10]["redundant"], actions[0]["redundant"])


def test_action_repeat_is_refused_where_it_does_not_apply(tmp_path):
    with pytest.raises(ValueError, match="discrete policy decides every step"):
        TQCAgent(gym.spaces.Box(-1, 1, (3,)), gym.spaces.Discrete(4), TQCConfig(**TINY, action_repeat=2))
    with pytest.raises(ValueError, match="cannot be combined with n_step=3"):
        TQCAgent(gym.spaces.Box(-1, 1, (3,)), gym.spaces.Box(-1, 1, (1,)), TQCConfig(**TINY, action_repeat=2, n_step=3))
    with pytest.raises(ValueError, match="train swrl --sr-action-repeat"):
        train(TrainTQCConfig(env="Pendulum-v1", steps=10, out=str(tmp_path / "t")), TQCConfig(**TINY, action_repeat=2))


def test_a_held_pose_target_moves_the_pose_toward_it_and_is_stored_with_its_own_discount(tmp_path):
    # `cpu-dagger-nocut-mid-target-sr4hz`: a pose target decided every 25 steps, the S_R discount
    # 0.998 per step, so each stored S_R row bootstraps 0.998^25 ahead
    preset = "cpu-dagger-nocut-mid-target-sr4hz"
    config = SwRLConfig(env="swrl_rlpd/HandwheelValve-v0", steps=60, out=str(tmp_path / "run"), preset=preset,
                        learning_starts=30, update_every=10, updates_per_round=1, quiet=True, seed=3, parallel_learners=False)
    trainer = SwRLTrainer("swrl", config, agent_config_for(preset, **TINY))
    assert trainer.env.unwrapped.config.sr_action == "target"
    summary = trainer.train()
    assert summary["updates"]["sr"] > 0
    sr = trainer.buffers["sr"].storage[: len(trainer.buffers["sr"])]
    assert len(sr) == 2  # decisions at steps 0 and 25; the one at 50 in progress
    torch.testing.assert_close(sr["next", schema.TD_DISCOUNT].flatten(), torch.full((2,), 0.998**25, dtype=sr["next", schema.TD_DISCOUNT].dtype))
    # evaluation holds each target 25 steps, and the pose follows it through the PD loop
    policy = load_policy("swrl", tmp_path / "run", trainer.env, deterministic=False)
    policy.reset()
    obs, _ = trainer.env.reset(seed=0)
    planner = trainer.env.unwrapped.planner
    actions, offsets = [], []
    for _ in range(25):
        actions.append(policy.act(obs))
        obs, *_ = trainer.env.step(actions[-1])
        offsets.append(np.array(planner.offset))
    assert all(np.array_equal(a["redundant"], actions[0]["redundant"]) for a in actions)
    target = np.array(planner.targets_from_action(actions[0]["redundant"]))
    error = np.abs(target - offsets[-1])
    assert (error < np.abs(target)).all() and (np.sign(offsets[-1]) == np.sign(target)).all()
