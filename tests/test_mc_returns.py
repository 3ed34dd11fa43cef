"""Monte-Carlo lower bounds (`mc_bound`, preset `cpu-dagger-nocut-mid-long-mc`): each stored
transition carries its episode's discounted return from its step on, online rows once their episode
is over, and a bounded learner's target atoms are never below it."""

from __future__ import annotations

import gymnasium as gym
import pytest
import torch
from episode_rows import episode_rows, stream
from tensordict import TensorDict
from tiny_agent import TINY

from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.mc_returns import EpisodeQueue, mc_returns, with_mc_returns
from swrl_rlpd.datasets.replay import EPISODE_INDEX, load_many
from swrl_rlpd.learners.checkpoint import load_replay
from swrl_rlpd.learners.presets import agent_config_for, policy_overrides
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.learners.tqc import TQCAgent, TQCConfig
from swrl_rlpd.learners.train_tqc import TrainTQCConfig, train

GAMMA = 0.9


def test_the_return_to_go_sums_the_discounted_rewards_to_the_end_of_each_episode_only():
    g = GAMMA
    returns = mc_returns(torch.tensor([1.0, 2.0, -100.0, 5.0, 6.0]), torch.tensor([0, 0, 0, 1, 1]), g)
    assert returns.tolist() == pytest.approx([1 + 2 * g - 100 * g * g, 2 - 100 * g, -100, 5 + 6 * g, 6])
    with pytest.raises(ValueError, match="gamma"):
        mc_returns(torch.ones(2), torch.zeros(2, dtype=torch.long), 1.0)


def test_the_online_queue_releases_an_episode_at_its_end_with_what_the_batch_transform_gives():
    episodes = [episode_rows([1.0, 0.0, 2.0], True), episode_rows([4.0, 1.0], False)]
    queue = EpisodeQueue(schema.TD_REWARD, GAMMA)
    stored, released_at = stream(queue, episodes)
    assert released_at == [0, 0, 3, 0, 2] and len(queue) == 0
    expected = with_mc_returns(torch.cat(episodes), torch.tensor([0, 0, 0, 1, 1]), schema.TD_REWARD, GAMMA)
    assert (torch.stack(stored) == expected).all()


@pytest.mark.parametrize("discrete", [False, True])
def test_the_bound_lifts_the_target_atoms_below_the_return_and_keeps_those_above(discrete):
    space = gym.spaces.Discrete(4) if discrete else gym.spaces.Box(-1, 1, (1,))
    obs_space = gym.spaces.Box(-1, 1, (3,))
    b = 6
    td = TensorDict({
        schema.TD_OBS: torch.randn(b, 3),
        schema.TD_ACTION: torch.randint(0, 4, (b,)) if discrete else torch.rand(b, 1) * 2 - 1,
        "next": {schema.TD_OBS: torch.randn(b, 3), schema.TD_REWARD: torch.zeros(b, 1),
                 schema.TD_TERMINATED: torch.zeros(b, 1, dtype=torch.bool)},
    }, batch_size=[b])
    plain = TQCAgent(obs_space, space, TQCConfig(**TINY, gamma=GAMMA)).loss
    bounded = TQCAgent(obs_space, space, TQCConfig(**TINY, gamma=GAMMA, mc_bound=True)).loss
    bounded.load_state_dict(plain.state_dict())
    plain.generator, bounded.generator = torch.Generator().manual_seed(1), torch.Generator().manual_seed(1)
    free = plain.target(td)
    # rows 0-2 a return above every atom, rows 3-5 one below every atom
    td[schema.TD_MC_RETURN] = torch.cat([free.max(-1, keepdim=True).values[:3] + 1.0,
                                         free.min(-1, keepdim=True).values[3:] - 1.0])
    lifted = bounded.target(td)
    assert torch.equal(lifted[:3], td[schema.TD_MC_RETURN][:3].expand(3, free.shape[-1]))
    assert torch.equal(lifted[3:], free[3:])
    assert (lifted.diff(dim=-1) >= 0).all()  # still ascending, as the quantile loss expects


def test_the_bound_refuses_n_step_targets():
    with pytest.raises(ValueError, match="mc_bound"):
        TQCAgent(gym.spaces.Box(-1, 1, (3,)), gym.spaces.Box(-1, 1, (1,)), TQCConfig(**TINY, mc_bound=True, n_step=3))


def test_the_preset_bounds_the_s_r_critic_only_and_its_buffers_carry_the_returns(tmp_path):
    config = SwRLConfig(env="swrl_rlpd/HandwheelValve-v0", steps=40, out=str(tmp_path / "run"), learning_starts=20,
                        update_every=4, updates_per_round=1, quiet=True, seed=3, parallel_learners=False,
                        preset="cpu-dagger-nocut-mid-long-mc", episode_time_limit=0.15)
    assert policy_overrides(config)["sr"]["mc_bound"] and not policy_overrides(config)["sk"].get("mc_bound")
    trainer = SwRLTrainer("swrl", config, agent_config_for("cpu", **TINY))
    sr = trainer.agents["sr"].config
    assert sr.mc_bound and sr.gamma == 0.998 and not trainer.agents["sk"].config.mc_bound
    offline = trainer.replays["sr"].offline.storage[:]
    episodes = load_many(trainer.datasets, trainer.env.observation_space, trainer.env.action_space)[EPISODE_INDEX]
    expected = mc_returns(offline["next", schema.TD_REWARD_SR], episodes, sr.gamma)
    assert torch.allclose(offline[schema.TD_MC_RETURN].flatten(), expected)
    assert offline[schema.TD_MC_RETURN].min() < -50  # the demonstrations' joint-limit endings (-100) are in it
    assert schema.TD_MC_RETURN not in trainer.replays["sk"].offline.storage[:].keys()
    summary = trainer.train()
    assert summary["episodes"] >= 2 and summary["updates"]["sr"] > 0
    # the online S_R rows wait for their episode's end; the S_K ones are stored as they come
    held = len(trainer.target_queues["sr"])
    assert 0 < len(trainer.buffers["sr"]) and len(trainer.buffers["sr"]) + held == 40 == len(trainer.buffers["sk"])
    online = trainer.buffers["sr"].storage[: len(trainer.buffers["sr"])]
    reward, returns = online["next", schema.TD_REWARD_SR].flatten(), online[schema.TD_MC_RETURN].flatten()
    assert torch.allclose(returns[-1], reward[-1])  # the last stored row ended its episode


def test_train_tqc_stores_each_finished_episode_with_its_returns(tmp_path):
    """The one off-policy loop: `train tqc --mc-bound` stores the Pendulum episodes (200 steps,
    truncated) once they end, each row with its return to the episode's end."""
    out = tmp_path / "p"
    train(TrainTQCConfig(env="Pendulum-v1", steps=500, out=str(out), learning_starts=250, quiet=True, eval_episodes=1),
          TQCConfig(n_critics=2, actor_hidden=(32, 32), critic_hidden=(32, 32), batch_size=32, gamma=GAMMA, mc_bound=True))
    rows = load_replay(out / "checkpoint", "online")
    assert len(rows) == 400  # two whole episodes; the third's 100 steps were still waiting for its end
    for episode in rows.split(200):
        expected = mc_returns(episode["next", schema.TD_REWARD], torch.zeros(200, dtype=torch.long), GAMMA)
        assert torch.allclose(episode[schema.TD_MC_RETURN].flatten(), expected)
