"""The S_K policy cloned toward the Manual rule in every state it meets (preset `cpu-dagger`,
`--sk-bc-rows all`): the rule labelled at once over many frames agrees with the rule acting, the
trainer stores the label with every online and offline S_K row, and only the S_K policy may take it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from tiny_agent import TINY

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.datasets import schema
from swrl_rlpd.envs.observation import JOINT_VEL_ESTIMATE, Q_NORM
from swrl_rlpd.learners.presets import PRESETS, agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.policies.manual import ManualPolicy

ENV = "swrl_rlpd/HandwheelValve-v0"


def test_force_indices_agree_with_force_index_on_every_branch():
    env = gym.make(ENV)
    rule = ManualPolicy(env)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    frames = np.repeat(obs[-1][None], 400, axis=0)
    low, high = rule.velocity_band
    # speeds below, inside, above the band and exactly on its float32-rounded edges; some joints past the threshold
    speeds = np.concatenate([rng.uniform(-2 * high, 2 * high, 396), [low, high, -low, -high]]).astype(np.float32)
    frames[:, JOINT_VEL_ESTIMATE.start] = speeds
    near = rng.random(400) < 0.2
    frames[near, Q_NORM.start + 3] = np.float32(rule.near_limit_threshold) + np.float32(1e-3)
    frames[:10, Q_NORM.start + 3] = np.float32(rule.near_limit_threshold)  # on the threshold: not past it
    batch = rule.force_indices(torch.from_numpy(frames))
    one_by_one = [rule.force_index(f) for f in frames]
    assert batch.tolist() == one_by_one
    assert set(one_by_one) == set(rule.choices.values())  # every branch was taken


def _trainer(tmp_path, name, trainer="swrl", **fields):
    run = SwRLConfig(env=ENV, steps=40, out=str(tmp_path / name), quiet=True, **{"learning_starts": 1_000, **fields})
    return SwRLTrainer(trainer, run, agent_config_for(run.preset, **TINY))


def test_dagger_preset_stores_the_rules_choice_with_every_sk_row(tmp_path):
    assert PRESETS["cpu-dagger"]["env"] == PRESETS["cpu-td3bc-tight"]["env"]
    trainer = _trainer(tmp_path, "dagger", preset="cpu-dagger")
    assert trainer.agents["sk"].config.bc_rows == "all" and trainer.agents["sr"].config.bc_rows == "offline"
    trainer.train()
    rows = trainer.buffers["sk"].storage[: len(trainer.buffers["sk"])]
    assert len(rows) == 40 and schema.TD_EXPERT_ACTION not in trainer.buffers["sr"].storage[:1].keys()
    rule = ManualPolicy(trainer.env)
    labels = [rule.force_index(o[-1].numpy()) for o in rows[schema.TD_OBS]]
    assert rows[schema.TD_EXPERT_ACTION].tolist() == labels
    # the label is the rule's, not the action the stochastic policy took
    assert rows[schema.TD_EXPERT_ACTION].tolist() != rows[schema.TD_ACTION_FORCE].tolist()
    offline = trainer.replays["sk"].offline
    assert offline is not None
    stored = offline.storage[: len(offline)]
    assert torch.equal(stored[schema.TD_EXPERT_ACTION], rule.force_indices(stored[schema.TD_OBS][:, -1]))
    # the Manual demonstrations' own choices are the rule's labels (they came from the same rule)
    assert (stored[schema.TD_EXPERT_ACTION] == stored[schema.TD_ACTION_FORCE]).float().mean() > 0.99


def test_plain_presets_store_no_label_and_only_sk_may_clone_every_row(tmp_path, monkeypatch):
    plain = _trainer(tmp_path, "plain", preset="cpu-td3bc-tight")
    assert schema.TD_EXPERT_ACTION not in plain.keys["sk"]
    flagged = _trainer(tmp_path, "flag", preset="cpu-td3bc-tight", sk_bc_rows="all")
    assert flagged.agents["sk"].config.bc_rows == "all" and schema.TD_EXPERT_ACTION in flagged.keys["sk"]
    sk_only = _trainer(tmp_path, "sk", trainer="swrl-sk", preset="cpu-dagger")
    assert schema.TD_EXPERT_ACTION in sk_only.keys["sk"]
    sr_all = {**PRESETS["cpu-dagger"], "policies": {"sr": {"bc_weight": 1.0, "bc_rows": "all"}}}
    monkeypatch.setitem(PRESETS, "sr-all", sr_all)
    with pytest.raises(ValueError, match="only the S_K policy and the vanilla baseline"):
        _trainer(tmp_path, "sr", preset="sr-all")


def test_vanilla_bc_rows_all_labels_its_force_coordinate_with_the_rules_bin_centre(tmp_path):
    """`--vanilla-bc-rows all` (equal baselines): the vanilla baseline stores the rule's choice as
    the bin centre of its force coordinate on every online and offline row; by default it stores none."""
    plain = _trainer(tmp_path, "plain", trainer="vanilla", preset="cpu-dagger")
    assert plain.agents["vanilla"].config.bc_rows == "offline" and schema.TD_EXPERT_ACTION not in plain.keys["vanilla"]
    trainer = _trainer(tmp_path, "labelled", trainer="vanilla", preset="cpu-dagger", vanilla_bc_rows="all",
                       learning_starts=20)  # and its updates take the label in mixed batches
    agent = trainer.agents["vanilla"].config
    assert agent.bc_rows == "all" and agent.bc_weight == PRESETS["cpu-dagger"]["policies"]["sk"]["bc_weight"]
    trainer.train()
    assert trainer.updates["vanilla"] > 0
    rows = trainer.buffers["vanilla"].storage[: len(trainer.buffers["vanilla"])]
    rule = ManualPolicy(trainer.env)
    n = trainer.n_force
    centres = [-1.0 + (2 * rule.force_index(o[-1].numpy()) + 1) / n for o in rows[schema.TD_OBS]]
    assert len(rows) == 40 and rows[schema.TD_EXPERT_ACTION].shape == (40, 1)
    assert rows[schema.TD_EXPERT_ACTION][:, 0].tolist() == pytest.approx(centres)
    # the label is the rule's, not the force coordinate the policy sampled
    assert rows[schema.TD_EXPERT_ACTION][:, 0].tolist() != pytest.approx(rows[schema.TD_ACTION][:, 0].tolist())
    stored = trainer.replays["vanilla"].offline.storage[:]
    assert torch.allclose(stored[schema.TD_EXPERT_ACTION][:, 0], stored[schema.TD_ACTION][:, 0])


def test_the_nocut_preset_labels_near_limit_rows_with_the_band_rules_choice(tmp_path):
    """`cpu-dagger-nocut` differs from `cpu-dagger` only in its labels past the near-limit threshold."""
    assert {k: v for k, v in PRESETS["cpu-dagger-nocut"].items() if k != "dagger_rule"} == PRESETS["cpu-dagger"]
    labels = {}
    for preset in ("cpu-dagger", "cpu-dagger-nocut"):
        trainer = _trainer(tmp_path, preset, preset=preset)
        obs, _ = trainer.env.reset(seed=0)
        frames = np.repeat(obs[-1][None], 2, axis=0)
        frames[:, JOINT_VEL_ESTIMATE.start] = 0.0  # below the band: the rule raises the force
        frames[1, Q_NORM.start + 3] = np.float32(trainer.expert.near_limit_threshold) + np.float32(1e-3)
        labels[preset] = trainer._expert_labels(torch.from_numpy(frames)).tolist()
    choices = trainer.expert.choices
    assert labels["cpu-dagger"] == [choices["up"], choices["cut"]]
    assert labels["cpu-dagger-nocut"] == [choices["up"], choices["up"]]
