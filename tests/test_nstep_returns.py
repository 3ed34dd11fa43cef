"""n-step returns (`--n-step`): the stored transitions sum n rewards and bootstrap gamma^k ahead,
episode ends shorten k, a termination stops the bootstrap, the online stream stores exactly what
the batch transform gives, and the learners' targets read the row's discount."""

from __future__ import annotations

import gymnasium as gym
import pytest
import torch
from episode_rows import episode_rows, stream
from tensordict import TensorDict
from tiny_agent import TINY

from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.nstep import NStepQueue, n_step_transitions
from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.learners.tqc import TQCAgent, TQCConfig, TQCLoss
from swrl_rlpd.learners.train_tqc import TrainTQCConfig, train

GAMMA = 0.9


def test_n_step_rows_sum_the_rewards_ahead_within_their_episode_and_bootstrap_gamma_to_the_k():
    first, second = episode_rows([1.0, 2.0, 3.0, 4.0], terminated_last=True), episode_rows([5.0, 6.0], terminated_last=False)
    td = torch.cat([first, second])
    episode = torch.tensor([0, 0, 0, 0, 1, 1])
    out = n_step_transitions(td, episode, schema.TD_REWARD, GAMMA, 3)
    g = GAMMA
    expected_reward = [1 + 2 * g + 3 * g * g, 2 + 3 * g + 4 * g * g, 3 + 4 * g, 4, 5 + 6 * g, 6]
    assert out["next", schema.TD_REWARD].squeeze(-1).tolist() == pytest.approx(expected_reward)
    assert out["next", schema.TD_DISCOUNT].squeeze(-1).tolist() == pytest.approx([g**3, g**3, g**2, g, g**2, g])
    # the bootstrap observation is k steps ahead, never in the next episode
    assert out["next", schema.TD_OBS].squeeze(-1).tolist() == [3, 4, 4, 4, 2, 2]
    # the first episode's termination reaches every row that looks at its last step; the second was truncated
    assert out["next", schema.TD_TERMINATED].squeeze(-1).tolist() == [False, True, True, True, False, False]
    # the action and the observation stay those of the row's own step
    assert torch.equal(out[schema.TD_ACTION], td[schema.TD_ACTION])
    assert torch.equal(out[schema.TD_OBS], td[schema.TD_OBS])
    one = n_step_transitions(td, episode, schema.TD_REWARD, GAMMA, 1)
    assert torch.equal(one["next", schema.TD_REWARD], td["next", schema.TD_REWARD])


def test_the_online_queue_stores_what_the_batch_transform_gives_and_nothing_of_an_episode_too_early():
    episodes = [episode_rows([1.0, 0.0, 2.0, 1.0, 3.0], True), episode_rows([4.0, 1.0], False)]
    queue = NStepQueue(schema.TD_REWARD, GAMMA, 3)
    stored, released_at = stream(queue, episodes)
    assert released_at == [0, 0, 1, 1, 3, 0, 2]  # n - 1 steps late, the rest at the episode's end
    expected = n_step_transitions(torch.cat(episodes), torch.tensor([0] * 5 + [1] * 2), schema.TD_REWARD, GAMMA, 3)
    assert (torch.stack(stored) == expected).all()


def test_the_target_bootstraps_with_the_rows_discount():
    config = TQCConfig(**TINY, n_step=3, gamma=GAMMA)
    agent = TQCAgent(gym.spaces.Box(-1, 1, (3,)), gym.spaces.Box(-1, 1, (1,)), config)
    loss: TQCLoss = agent.loss
    b = 4
    td = TensorDict({
        schema.TD_OBS: torch.randn(b, 3), schema.TD_ACTION: torch.rand(b, 1) * 2 - 1,
        "next": {schema.TD_OBS: torch.randn(b, 3), schema.TD_REWARD: torch.ones(b, 1),
                 schema.TD_TERMINATED: torch.zeros(b, 1, dtype=torch.bool),
                 schema.TD_DISCOUNT: torch.zeros(b, 1)},
    }, batch_size=[b])
    torch.manual_seed(0)
    assert torch.allclose(loss.target(td), torch.ones(b, 1).expand_as(loss.target(td)))  # discount 0: the reward alone
    td["next", schema.TD_DISCOUNT] = torch.full((b, 1), GAMMA**3)
    loss.generator = torch.Generator().manual_seed(1)
    with_discount = loss.target(td)
    one_step = TQCAgent(gym.spaces.Box(-1, 1, (3,)), gym.spaces.Box(-1, 1, (1,)),
                        TQCConfig(**TINY, gamma=GAMMA**3)).loss
    one_step.load_state_dict(loss.state_dict())
    one_step.generator = torch.Generator().manual_seed(1)
    assert torch.allclose(with_discount, one_step.target(td))  # gamma^3 from the row = a 1-step target at gamma^3


def test_swrl_trains_with_n_step_buffers_online_and_offline(tmp_path):
    config = SwRLConfig(env="swrl_rlpd/HandwheelValve-v0", steps=40, out=str(tmp_path / "run"), learning_starts=20,
                        update_every=4, updates_per_round=1, quiet=True, seed=3, parallel_learners=False)
    trainer = SwRLTrainer("swrl", config, agent_config_for("cpu", **TINY, n_step=3))
    summary = trainer.train()
    assert summary["env_steps"] == 40 and summary["updates"]["sk"] > 0 and summary["updates"]["sr"] > 0
    for name in ("sk", "sr"):
        online = trainer.buffers[name].storage[: len(trainer.buffers[name])]
        discounts = online["next", schema.TD_DISCOUNT].flatten().tolist()
        gamma = trainer.agents[name].config.gamma
        assert discounts and all(min(abs(d - gamma**k) for k in (1, 2, 3)) < 1e-6 for d in discounts)
        held = len(trainer.target_queues[name])  # the episode in progress's last steps wait for their k
        assert held == 2 and len(trainer.buffers[name]) + held == 40
        offline = trainer.replays[name].offline.storage[:]
        assert (offline["next", schema.TD_DISCOUNT] < gamma**2 + 1e-6).float().mean() > 0.9  # mostly 3 steps ahead


def test_train_tqc_learns_pendulum_with_3_step_returns(tmp_path):
    # the settings of test_learners_train's 1-step Pendulum run; returns from about -1200 (random)
    _, summary = train(
        TrainTQCConfig(env="Pendulum-v1", steps=4000, out=str(tmp_path / "p"), learning_starts=500, quiet=True, eval_episodes=5),
        TQCConfig(n_critics=2, actor_hidden=(64, 64), critic_hidden=(128, 128), batch_size=128, lr=1e-3, n_step=3),
    )
    assert summary["eval_mean_return"] > -400
