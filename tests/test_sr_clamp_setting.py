"""The S_R offset clamp as a named run setting (`cpu-td3bc-tight`, `--sr-max-rot-offset`): the
training env gets it, the checkpoint records it, and every evaluation of that checkpoint acts
through it, while older checkpoints keep the default."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from tiny_agent import TINY

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.envs.subspaces import ROTATION
from swrl_rlpd.eval.evaluate import PolicySpec, _make_worker, policy_env_kwargs
from swrl_rlpd.learners.checkpoint import CONFIG
from swrl_rlpd.learners.presets import PRESETS, agent_config_for, env_settings_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig

ENV = "swrl_rlpd/HandwheelValve-v0"
DEFAULT_CLAMP = EnvConfig().max_rot_offset
SHIPPED = Path(__file__).parents[1] / "results/table1_cpu_td3bc_100k_valves/handwheel/handwheel/swrl"


def _run(tmp_path, name, **fields):
    return SwRLConfig(env=ENV, steps=3, learning_starts=1_000, out=str(tmp_path / name), quiet=True, **fields)


def test_preset_and_flag_set_the_training_clamp(tmp_path):
    tight = PRESETS["cpu-td3bc-tight"]["env"]["max_rot_offset"]
    assert tight < DEFAULT_CLAMP
    trainer = SwRLTrainer("swrl", _run(tmp_path, "t", preset="cpu-td3bc-tight"), agent_config_for("cpu-td3bc-tight", **TINY))
    assert trainer.env.unwrapped.config.max_rot_offset == tight
    assert trainer.env.unwrapped.config.sr_alive == "progress"  # the rest of cpu-td3bc's task stays
    assert json.loads(json.dumps(trainer.full_config()))["env"]["max_rot_offset"] == tight
    assert env_settings_for(_run(tmp_path, "f", preset="cpu-td3bc-tight", sr_max_rot_offset=0.25))["max_rot_offset"] == 0.25
    assert "max_rot_offset" not in env_settings_for(_run(tmp_path, "d", preset="cpu-td3bc"))
    with pytest.raises(ValueError, match="--sr-max-rot-offset must be >= 0"):
        env_settings_for(_run(tmp_path, "n", sr_max_trans_offset=None, sr_max_rot_offset=-0.1))


def test_the_clamp_bounds_the_s_r_rotation():
    for clamp in (0.1, DEFAULT_CLAMP):
        env = gym.make(ENV, config=EnvConfig(max_rot_offset=clamp))
        env.reset(seed=0)
        offsets = []
        for _ in range(150):  # full S_R acceleration: past 0.6 rad within the 1.5 s
            env.step({"force": 1, "redundant": np.ones(env.action_space["redundant"].shape, np.float32)})
            offsets.append(np.abs(env.unwrapped.planner.offset).max())
        assert max(offsets) == pytest.approx(clamp, abs=1e-9)
        env.close()


def test_evaluation_acts_through_the_checkpoints_clamp(tmp_path):
    trainer = SwRLTrainer("swrl", _run(tmp_path, "tight", preset="cpu-td3bc-tight"), agent_config_for("cpu-td3bc-tight", **TINY))
    trainer.train()
    spec = PolicySpec("swrl", ENV, str(tmp_path / "tight"))
    env, _, _ = _make_worker(spec, {})
    assert env.unwrapped.config.max_rot_offset == PRESETS["cpu-td3bc-tight"]["env"]["max_rot_offset"]
    # the checkpoint's setting lies over a given config; its other fields stay
    given = policy_env_kwargs(spec, {"config": EnvConfig(grasp_lost_steps=7)})["config"]
    assert (given.max_rot_offset, given.grasp_lost_steps) == (0.1, 7)
    assert policy_env_kwargs(PolicySpec("manual", ENV), {}) == {}
    # a shipped checkpoint from before the setting was recorded evaluates with the defaults
    old = PolicySpec("swrl", ENV, str(SHIPPED))
    assert "env" not in json.loads((SHIPPED / "checkpoint" / CONFIG).read_text())
    assert policy_env_kwargs(old, {}) == {}
    assert _make_worker(old, {})[0].unwrapped.config.max_rot_offset == DEFAULT_CLAMP


def test_rotation_only_preset_holds_the_door_translation_and_leaves_the_valves_as_cpu_dagger(tmp_path):
    door = SwRLConfig(env="swrl_rlpd/Door-v0", steps=3, learning_starts=1_000, out=str(tmp_path / "door"), quiet=True,
                      preset="cpu-dagger-rot")
    trainer = SwRLTrainer("swrl", door, agent_config_for("cpu-dagger-rot", **TINY))
    env = trainer.env
    assert env.unwrapped.config.max_trans_offset == 0.0
    assert env.unwrapped.config.max_rot_offset == PRESETS["cpu-dagger"]["env"]["max_rot_offset"]
    assert trainer.full_config()["env"]["max_trans_offset"] == 0.0

    def offsets_after_full_s_r_acceleration(env):  # the door's first S_R component is its translation
        env.reset(seed=0)
        for _ in range(30):
            env.step({"force": 1, "redundant": np.ones(env.action_space["redundant"].shape, np.float32)})
        return np.abs(env.unwrapped.planner.offset)

    held = offsets_after_full_s_r_acceleration(env)
    assert held[0] == 0.0 and held[1:].min() > 0.02  # the translation held, the rotations free
    free = offsets_after_full_s_r_acceleration(gym.make("swrl_rlpd/Door-v0", config=EnvConfig(max_rot_offset=0.1)))
    assert free[0] > 0.004  # cpu-dagger's door slides along the hinge
    # the valves' S_R holds no translation: their task is cpu-dagger's
    valve = dict(env_settings_for(_run(tmp_path, "v", preset="cpu-dagger-rot")))
    assert valve.pop("max_trans_offset") == 0.0 and valve == env_settings_for(_run(tmp_path, "w", preset="cpu-dagger"))
    for valve_env in (ENV, "swrl_rlpd/LeverValve-v0"):
        assert min(gym.make(valve_env).unwrapped.subspaces.redundant) >= ROTATION


def test_the_wide_nocut_preset_trains_with_the_default_clamp_and_the_nocut_labels(tmp_path):
    """`cpu-dagger-nocut-wide` is `cpu-dagger-nocut` without the tight S_R rotation clamp."""
    wide, nocut = PRESETS["cpu-dagger-nocut-wide"], PRESETS["cpu-dagger-nocut"]
    assert {k: v for k, v in wide.items() if k != "env"} == {k: v for k, v in nocut.items() if k != "env"}
    trainer = SwRLTrainer("swrl", _run(tmp_path, "wide", preset="cpu-dagger-nocut-wide"),
                          agent_config_for("cpu-dagger-nocut-wide", **TINY))
    assert trainer.env.unwrapped.config.max_rot_offset == DEFAULT_CLAMP
    assert trainer.expert.near_limit_cut is False
    tight = SwRLTrainer("swrl", _run(tmp_path, "tight", preset="cpu-dagger-nocut"), agent_config_for("cpu-dagger-nocut", **TINY))
    assert tight.env.unwrapped.config.max_rot_offset < DEFAULT_CLAMP
    mid = PRESETS["cpu-dagger-nocut-mid"]
    assert {k: v for k, v in mid.items() if k != "env"} == {k: v for k, v in nocut.items() if k != "env"}
    assert env_settings_for(_run(tmp_path, "mid", preset="cpu-dagger-nocut-mid"))["max_rot_offset"] == 0.3
