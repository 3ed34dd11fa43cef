"""The cpu preset's learning settings reach the agents: per-policy temperatures, flags over the preset,
the S_R actor's near-zero start, and the overrides saved for loading."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from tiny_agent import TINY

from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.shipped import shipped_dataset
from swrl_rlpd.learners.networks import EnsembleLinear
from swrl_rlpd.learners.presets import PRESETS, agent_config_for, policy_overrides
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.learners.tqc import TQCAgent, TQCConfig

ENV = "swrl_rlpd/HandwheelValve-v0"


def _trainer(tmp_path, trainer="swrl", **run):
    config = SwRLConfig(env=ENV, steps=1, out=str(tmp_path / trainer), quiet=True, **run)
    return SwRLTrainer(trainer, config, agent_config_for("cpu", **TINY))


def test_cpu_preset_temperatures_per_policy_and_flags_win(tmp_path):
    t = _trainer(tmp_path)
    cpu = PRESETS["cpu"]
    assert t.agents["sk"].config.init_alpha == cpu["agent"]["init_alpha"]
    assert t.agents["sr"].config.init_alpha == cpu["policies"]["sr"]["init_alpha"]
    assert t.agents["sk"].config.init_alpha != t.agents["sr"].config.init_alpha  # the check can tell them apart
    assert float(t.agents["sr"].loss.alpha) == pytest.approx(cpu["policies"]["sr"]["init_alpha"])
    assert t.agents["sk"].config.tau == t.agents["sr"].config.tau == cpu["agent"]["tau"]
    # the S_R start only concerns the continuous actor; the S_K agent keeps the shared config
    assert t.agents["sk"].config.actor_init_std is None
    flagged = _trainer(tmp_path / "flags", sk_init_alpha=0.3, sr_init_alpha=0.2, sr_actor_init_std=0.5)
    assert flagged.agents["sk"].config.init_alpha == 0.3
    assert flagged.agents["sr"].config.init_alpha == 0.2
    assert flagged.agents["sr"].config.actor_init_std == 0.5
    # the paper preset has no per-policy values: both use the shared TQC config
    paper = SwRLConfig(env=ENV, preset="paper")
    assert policy_overrides(paper) == {}
    # the vanilla baseline's continuous policy explores as the S_R policy does (equal baselines)
    assert policy_overrides(SwRLConfig(env=ENV, preset="paper", sr_init_alpha=0.1)) == {
        "sr": {"init_alpha": 0.1}, "vanilla": {"init_alpha": 0.1},
    }
    vanilla = _trainer(tmp_path / "vanilla", "vanilla")
    assert vanilla.agents["vanilla"].config.actor_init_std == cpu["policies"]["sr"]["actor_init_std"]
    assert vanilla.agents["vanilla"].config.init_alpha == cpu["policies"]["sr"]["init_alpha"]


def test_sr_discount_is_its_own_setting(tmp_path):
    long = _trainer(tmp_path / "long", preset="cpu-dagger-nocut-mid-long")
    long_sr_gamma = PRESETS["cpu-dagger-nocut-mid-long"]["policies"]["sr"]["gamma"]
    assert long.agents["sr"].config.gamma == long_sr_gamma != TQCConfig().gamma
    assert long.agents["sk"].config.gamma == TQCConfig().gamma  # the force policy keeps the shared discount
    flagged = _trainer(tmp_path / "flag", sr_gamma=0.5)
    assert flagged.agents["sr"].config.gamma == 0.5 and flagged.agents["sk"].config.gamma == 0.99
    assert flagged.agents["sr"].loss.config.gamma == 0.5  # the one the critic's target reads
    assert _trainer(tmp_path / "vanilla", "vanilla", sr_gamma=0.5).agents["vanilla"].config.gamma == 0.5
    with pytest.raises(ValueError, match="gamma must be in"):
        _trainer(tmp_path / "bad", sr_gamma=1.0)


def test_free_preset_drops_only_the_sr_cloning(tmp_path):
    free = _trainer(tmp_path / "free", preset="cpu-dagger-nocut-mid-free")
    mid = _trainer(tmp_path / "mid", preset="cpu-dagger-nocut-mid")
    assert mid.agents["sr"].config.bc_weight > 0 and free.agents["sr"].config.bc_weight == 0
    assert free.agents["sk"].config == mid.agents["sk"].config  # the force policy is cloned as before
    assert free.env.unwrapped.config.max_rot_offset == mid.env.unwrapped.config.max_rot_offset == 0.3
    # the vanilla baseline keeps the S_K cloning weight for its force coordinate
    vanilla = _trainer(tmp_path / "vanilla", "vanilla", preset="cpu-dagger-nocut-mid-free")
    assert vanilla.agents["vanilla"].config.bc_weight == PRESETS["cpu-dagger-nocut-mid"]["policies"]["sk"]["bc_weight"]


def test_overrides_are_saved_with_the_run_and_only_for_its_policies(tmp_path):
    t = _trainer(tmp_path, "swrl-sk")
    assert set(t.agents) == {"sk"} and "sr" not in t.policy_overrides
    t = _trainer(tmp_path)
    saved = json.loads(json.dumps(t.full_config()))
    assert saved["policy_overrides"]["sr"] == PRESETS["cpu"]["policies"]["sr"]


def test_actor_init_std_starts_near_zero_with_that_spread():
    obs_space = gym.spaces.Box(-1.0, 1.0, (10, 27), dtype=np.float32)
    act_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    torch.manual_seed(0)
    obs = torch.rand(2048, 10, 27) * 2 - 1
    near = TQCAgent(obs_space, act_space, TQCConfig(features="lstm", lstm_hidden=16, actor_hidden=(32,), actor_init_std=0.2))
    default = TQCAgent(obs_space, act_space, TQCConfig(features="lstm", lstm_hidden=16, actor_hidden=(32,)))
    with torch.no_grad():
        mean, log_std = near.loss.actor(obs)
        assert mean.abs().max() < 0.05
        assert torch.allclose(log_std.exp(), torch.full_like(log_std, 0.2), rtol=0.05)
        actions, _ = near.loss.actor.sample(obs)
        default_actions, _ = default.loss.actor.sample(obs)
    # pre-tanh N(0, 0.2): |a| stays small, while the default start spreads over the box
    assert actions.abs().mean() < 0.25 < default_actions.abs().mean()
    assert math.isclose(float(actions.std()), 0.2, rel_tol=0.15)
    with pytest.raises(ValueError, match="actor_init_std"):
        TQCAgent(obs_space, act_space, TQCConfig(actor_init_std=0.0))


def test_cpu_td3bc_preset_normalises_only_the_sr_actor(tmp_path):
    """The preset reaches the agents a trainer builds: the S_R actor's BC against a unit-scale Q,
    the S_K actor's as in cpu-bc-progress, and R_SR gated by progress."""
    run = SwRLConfig(steps=10, out=str(tmp_path / "run"), preset="cpu-td3bc", quiet=True)
    trainer = SwRLTrainer("swrl", run, agent_config_for("cpu-td3bc", **TINY))
    sk, sr = trainer.agents["sk"].config, trainer.agents["sr"].config
    assert sr.bc_normalise_q and sr.bc_weight > 0
    assert not sk.bc_normalise_q and sk.bc_weight == 10.0
    assert trainer.env.unwrapped.config.sr_alive == "progress"


def test_the_tilted_preset_mixes_in_the_exploratory_demonstrations(tmp_path):
    """`demonstrations: tilted` reaches the offline buffers: the S_R rows are the tilted episodes'
    (S_R accelerations away from 0), where the Manual dataset's are all 0."""
    rows = {}
    for preset in ("cpu-dagger-nocut-mid", "cpu-dagger-nocut-mid-tilted"):
        run = SwRLConfig(steps=10, out=str(tmp_path / preset), preset=preset, quiet=True)
        trainer = SwRLTrainer("swrl", run, agent_config_for(preset, **TINY))
        rows[preset] = (trainer.datasets, trainer.replays["sr"].offline.sample(512)[schema.TD_ACTION_REDUNDANT])
    (manual, manual_actions), (tilted, tilted_actions) = rows.values()
    assert [Path(p).name for p in manual] == ["handwheel_manual"] and [Path(p).name for p in tilted] == ["handwheel_tilted"]
    assert manual_actions.abs().max() == 0 and tilted_actions.abs().max() > 0.1
    combined = SwRLConfig(steps=10, out=str(tmp_path / "both"), preset="cpu-dagger-nocut-mid-tilted-qfilter", quiet=True)
    both = SwRLTrainer("swrl", combined, agent_config_for(combined.preset, **TINY))
    assert [Path(p).name for p in both.datasets] == ["handwheel_tilted"] and both.agents["sr"].config.bc_q_filter
    assert not both.agents["sk"].config.bc_q_filter
    with pytest.raises(ValueError, match="demonstrations must be one of"):
        shipped_dataset("handwheel", "tilded")


def test_the_utd2_preset_doubles_only_the_critic_steps_and_its_trainer_draws_two_batches(tmp_path):
    utd2, mid = agent_config_for("cpu-dagger-nocut-mid-utd2"), agent_config_for("cpu-dagger-nocut-mid")
    assert utd2.utd == 2 and mid.utd == 1
    assert {**vars(utd2), "utd": 1} == vars(mid)
    assert PRESETS["cpu-dagger-nocut-mid-utd2"]["updates_per_round"] == PRESETS["cpu-dagger-nocut-mid"]["updates_per_round"]
    config = SwRLConfig(env=ENV, steps=30, out=str(tmp_path / "run"), quiet=True, learning_starts=20, update_every=5,
                        updates_per_round=1, parallel_learners=False, preset="cpu-dagger-nocut-mid-utd2")
    trainer = SwRLTrainer("swrl", config, agent_config_for("cpu-dagger-nocut-mid-utd2", **TINY))
    trainer.train()
    steps = {name: int(opt.state_dict()["state"][0]["step"]) for name, opt in trainer.agents["sr"].optimizers.items()}
    assert trainer.updates["sr"] == steps["actor"] > 0 and steps["critic"] == 2 * steps["actor"]


def test_the_critics5_preset_changes_only_the_ensemble_size_and_its_agents_build_five_critics(tmp_path):
    five, three = agent_config_for("cpu-dagger-nocut-mid-target-sr4hz-critics5"), agent_config_for("cpu-dagger-nocut-mid-target-sr4hz")
    assert five.n_critics == 5 and three.n_critics == 3
    assert {**vars(five), "n_critics": 3} == vars(three)
    without_agent = {name: {k: v for k, v in PRESETS[name].items() if k != "agent"}
                     for name in ("cpu-dagger-nocut-mid-target-sr4hz-critics5", "cpu-dagger-nocut-mid-target-sr4hz")}
    assert without_agent["cpu-dagger-nocut-mid-target-sr4hz-critics5"] == without_agent["cpu-dagger-nocut-mid-target-sr4hz"]
    config = SwRLConfig(env=ENV, steps=1, out=str(tmp_path / "run"), quiet=True, preset="cpu-dagger-nocut-mid-target-sr4hz-critics5")
    small_but_the_ensemble = {k: v for k, v in TINY.items() if k != "n_critics"}  # the preset's 5 must reach the agents
    trainer = SwRLTrainer("swrl", config, agent_config_for(config.preset, **small_but_the_ensemble))
    for agent in trainer.agents.values():
        members = {m.weight.shape[0] for m in agent.loss.critic.heads if isinstance(m, EnsembleLinear)}
        assert members == {5}
