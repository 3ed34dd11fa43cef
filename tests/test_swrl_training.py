"""SwRL training on the real handwheel env: two policies from the same env steps, the right
rewards in the right buffers, exact offline/online batch splits, resume, the vanilla mapping."""

from __future__ import annotations

import csv
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from tiny_agent import TINY

from swrl_rlpd.datasets import schema
from swrl_rlpd.envs.flat_action import (
    continuous_to_force_index,
    force_index_to_continuous,
)
from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.offline_data import default_offline_ratio
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig

ENV = "swrl_rlpd/HandwheelValve-v0"
DATASET = str(Path(__file__).resolve().parents[1] / "datasets" / "handwheel_manual")


class RecordSteps(gym.Wrapper):
    """Keeps every (obs, info) the trainer saw, to compare with what reached the buffers."""

    def __init__(self, env):
        super().__init__(env)
        self.obs, self.infos = [], []

    def step(self, action):
        self.obs.append(self._last)
        out = self.env.step(action)
        self.infos.append(out[4])
        self._last = out[0]
        return out

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._last = obs
        return obs, info


def _trainer(tmp_path: Path, trainer: str = "swrl", **run) -> SwRLTrainer:
    defaults = dict(env=ENV, steps=60, out=str(tmp_path / trainer), learning_starts=20, update_every=1,
                    updates_per_round=1, quiet=True, seed=1000, checkpoint_every=10_000)
    t = SwRLTrainer(trainer, SwRLConfig(**{**defaults, **run}), agent_config_for("cpu", **TINY))
    t.env = RecordSteps(t.env)
    return t


def _params(agent) -> torch.Tensor:
    return torch.cat([p.detach().flatten().clone() for p in agent.loss.parameters()])


def test_both_policies_learn_from_the_same_steps_with_their_own_rewards(tmp_path):
    t = _trainer(tmp_path, episode_time_limit=0.3)  # 30-step episodes: two end within the 60 steps
    # valve task without --dataset: the shipped Manual data, mixed 1:1 into both policies' batches
    assert t.datasets == (DATASET,) and t.ratios == {"sk": 0.5, "sr": 0.5}
    before = {n: _params(a) for n, a in t.agents.items()}
    summary = t.train()
    steps = summary["env_steps"]
    assert steps == 60
    # one round per env step once 20 transitions are stored: steps 20..60
    assert t.updates == {"sk": 41, "sr": 41}
    for n, a in t.agents.items():
        assert not torch.equal(before[n], _params(a)), f"policy {n} got no gradient update"
    sk, sr = (t.buffers[n][:steps] for n in ("sk", "sr"))
    seen_obs = torch.as_tensor(np.stack(t.env.obs))
    assert torch.equal(sk[schema.TD_OBS], seen_obs) and torch.equal(sr[schema.TD_OBS], seen_obs)
    r_sk = torch.tensor([i["reward_sk"] for i in t.env.infos], dtype=torch.float32)
    r_sr = torch.tensor([i["reward_sr"] for i in t.env.infos], dtype=torch.float32)
    assert not torch.equal(r_sk, r_sr)  # the check below can tell them apart
    assert torch.equal(sk["next", schema.TD_REWARD_SK].flatten(), r_sk)
    assert torch.equal(sr["next", schema.TD_REWARD_SR].flatten(), r_sr)
    assert ("next", schema.TD_REWARD_SR) not in sk.keys(include_nested=True)  # each its own buffer
    assert sk[schema.TD_ACTION_FORCE].dtype == torch.int64 and sr[schema.TD_ACTION_REDUNDANT].shape[-1] == 2
    rows = list(csv.DictReader(open(tmp_path / "swrl" / "train_log.csv")))
    assert len(rows) == 2 and sum(int(r["length"]) for r in rows) == steps
    start = 0
    for row in rows:
        end = start + int(row["length"])
        assert float(row["return_sk"]) == pytest.approx(float(r_sk[start:end].sum()), abs=1e-3)
        assert float(row["return_sr"]) == pytest.approx(float(r_sr[start:end].sum()), abs=1e-3)
        start = end


def _row_keys(td: torch.Tensor) -> set[bytes]:
    return {row.numpy().tobytes() for row in td}


def test_offline_share_of_every_batch_is_the_configured_one(tmp_path):
    t = _trainer(tmp_path, steps=30, learning_starts=1_000, dataset=(DATASET,), offline_ratio_sr=0.25)
    assert t.ratios == {"sk": 0.5, "sr": 0.25}  # valve default 0.5, S_R overridden
    t.train()
    offline = _row_keys(t.replays["sk"].offline[:][schema.TD_OBS])
    online = _row_keys(t.buffers["sk"][: len(t.buffers["sk"])][schema.TD_OBS])
    assert offline.isdisjoint(online)
    for name, n_offline in (("sk", 8), ("sr", 4)):
        for _ in range(3):
            batch = t.replays[name].sample(16)
            rows = [r.numpy().tobytes() for r in batch[schema.TD_OBS]]
            assert sum(r in offline for r in rows) == n_offline
            assert sum(r in online for r in rows) == 16 - n_offline


def test_default_offline_ratio_is_per_task():
    assert default_offline_ratio(None, "handwheel", True) == 0.5
    assert default_offline_ratio(None, "lever", True) == 0.5
    assert default_offline_ratio(None, "door", True) == 0.0
    assert default_offline_ratio(None, "handwheel", False) == 0.0
    assert default_offline_ratio(0.3, "drawer", True) == 0.3


def test_resume_continues_the_run(tmp_path):
    _trainer(tmp_path, steps=30).train()
    t = _trainer(tmp_path, steps=45, resume=True)
    summary = t.train()
    assert summary["env_steps"] == 45
    assert t.updates["sk"] == 11 + 15 and t.updates["sr"] == 11 + 15
    assert len(t.buffers["sk"]) == 45
    with pytest.raises(FileExistsError):
        _trainer(tmp_path, steps=50).train()


def test_a_resumed_run_may_grow_its_buffer_but_not_drop_saved_rows(tmp_path):
    first = _trainer(tmp_path, steps=30)
    first.train()
    assert first.buffers["sk"].storage.max_size == 30  # by default the buffer holds every online step
    saved = first.buffers["sk"][:30][schema.TD_OBS]
    with pytest.raises(ValueError, match="holds 30 'sk' replay rows.*--buffer-size 30 or more"):
        _trainer(tmp_path, steps=45, buffer_size=20, resume=True).train()
    t = _trainer(tmp_path, steps=45, buffer_size=45, resume=True)
    t.train()
    # the 30 saved rows come back, oldest first, and the 15 new ones follow them in the larger ring
    assert len(t.buffers["sk"]) == 45 and t.buffers["sk"].storage.max_size == 45
    rows = t.buffers["sk"][:45][schema.TD_OBS]
    assert torch.equal(rows[:30], saved) and torch.equal(rows[30:], torch.as_tensor(np.stack(t.env.obs)))


def test_vanilla_one_policy_on_the_summed_reward_and_the_force_bins(tmp_path):
    t = _trainer(tmp_path, "vanilla", steps=30, learning_starts=10)
    t.train()
    assert list(t.agents) == ["vanilla"] and t.updates == {"vanilla": 21}
    td = t.buffers["vanilla"][:30]
    info_sum = torch.tensor([i["reward_sk"] + i["reward_sr"] for i in t.env.infos], dtype=torch.float32)
    assert torch.allclose(td["next", schema.TD_REWARD].flatten(), info_sum)
    assert td[schema.TD_ACTION].shape == (30, 3)
    n = 4
    for u, index in ((-1.0, 0), (-0.51, 0), (-0.49, 1), (0.0, 2), (0.49, 2), (0.51, 3), (1.0, 3)):
        assert continuous_to_force_index(u, n) == index
    centres = force_index_to_continuous(torch.arange(n), n)
    assert [continuous_to_force_index(float(c), n) for c in centres] == list(range(n))
