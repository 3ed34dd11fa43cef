"""Coloured acting noise: its statistics, the agent acting with it, the trainers restarting it at
each episode, and the preset and flag that set it for the S_R policy alone."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tiny_agent import TINY

from swrl_rlpd.learners.colored_noise import NoiseStream, colored_noise
from swrl_rlpd.learners.presets import PRESETS, agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig

ENV = "swrl_rlpd/HandwheelValve-v0"


def _lag1(x: torch.Tensor) -> float:
    return float((x[:, 1:] * x[:, :-1]).mean() / (x * x).mean())


@pytest.mark.parametrize("length", [800, 801])  # the even length has a real Nyquist term
def test_noise_has_unit_variance_and_the_colour_sets_its_memory(length):
    torch.manual_seed(0)
    white, pink = (torch.stack([colored_noise(beta, length, 2) for _ in range(200)]) for beta in (0.0, 1.0))
    assert white.shape == (200, length, 2)
    for x in (white, pink):
        assert float(x.std()) == pytest.approx(1.0, abs=0.05)  # each step N(0, 1), whatever the colour
        assert float(x[:, 0].std()) == pytest.approx(1.0, abs=0.15)  # the ends too
    assert abs(_lag1(white)) < 0.02
    assert _lag1(pink) > 0.6
    # pink noise holds a direction: its means over 100 steps spread ~5x as far as white noise's
    ratio = float(pink[:, :100].mean(1).std() / white[:, :100].mean(1).std())
    assert ratio > 3.0


def test_bad_noise_settings_are_refused():
    with pytest.raises(ValueError, match="beta must be >= 0"):
        colored_noise(-1.0, 10, 1)
    with pytest.raises(ValueError, match="length >= 1"):
        colored_noise(1.0, 0, 1)
    with pytest.raises(ValueError, match="beta > 0"):
        NoiseStream(0.0, 2, 10)


def _trainer(tmp_path, trainer="swrl", preset="cpu-dagger-nocut-mid-pink", **run):
    config = SwRLConfig(env=ENV, steps=1, out=str(tmp_path / trainer), quiet=True, preset=preset, **run)
    return SwRLTrainer(trainer, config, agent_config_for(preset, **TINY))


def test_pink_preset_colours_only_the_sr_acting_noise(tmp_path):
    pink, mid = _trainer(tmp_path / "pink"), _trainer(tmp_path / "mid", preset="cpu-dagger-nocut-mid")
    assert pink.agents["sr"].config.noise_beta == PRESETS["cpu-dagger-nocut-mid-pink"]["policies"]["sr"]["noise_beta"] == 1.0
    assert mid.agents["sr"].config.noise_beta == 0.0
    assert pink.agents["sk"].config == mid.agents["sk"].config
    assert pink.agents["sr"].config.bc_weight == mid.agents["sr"].config.bc_weight > 0  # the cloning stays
    assert _trainer(tmp_path / "vanilla", "vanilla").agents["vanilla"].config.noise_beta == 1.0  # equal baselines
    assert _trainer(tmp_path / "flag", preset="cpu", sr_noise_beta=2.0).agents["sr"].config.noise_beta == 2.0
    with pytest.raises(ValueError, match="noise_beta must be >= 0"):
        _trainer(tmp_path / "bad", sr_noise_beta=-1.0)


def _actions(policy, obs, n):
    return np.array([policy.act(obs)["redundant"] for _ in range(n)])


def test_pink_acting_holds_a_direction_and_starts_over_each_episode(tmp_path):
    pink, mid = _trainer(tmp_path / "pink"), _trainer(tmp_path / "mid", preset="cpu-dagger-nocut-mid")
    for t in (pink, mid):
        t.agents["sr"].load_state_dict(pink.agents["sr"].state_dict())  # the same actor: only the noise differs
    obs, _ = pink._reset()
    torch.manual_seed(1)
    coloured = _actions(pink.policy, obs, 200)
    torch.manual_seed(1)
    white = _actions(mid.policy, obs, 200)
    corr = lambda a: np.corrcoef(a[1:, 0], a[:-1, 0])[0, 1]  # noqa: E731
    assert corr(coloured) > 0.5 > abs(corr(white)) + 0.3
    # the trainer's reset starts a new sequence of the env's episode length
    stream = pink.agents["sr"]._noise
    assert stream.length == pink.env.unwrapped.max_steps
    pink._reset()
    assert pink.agents["sr"]._noise is not stream
    # the same torch state gives the same episode of noise: runs and stochastic evaluations repeat
    torch.manual_seed(1)
    pink.policy.reset()
    assert np.allclose(_actions(pink.policy, obs, 200), coloured)
    # the deterministic action is untouched by the noise setting
    assert np.allclose(pink.agents["sr"].act(obs, deterministic=True), mid.agents["sr"].act(obs, deterministic=True))
