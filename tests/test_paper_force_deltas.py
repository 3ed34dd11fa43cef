"""The paper's printed delta-F set (0.1, 0, -0.1, 1) as a named task setting beside the authors'
(0.1, 0, -0.1, -1), the env's default: the Manual rule's roles under it, collection under it
(`collect --force-deltas paper`, recorded and kept on resume), and the preset
`cpu-dagger-nocut-mid-target-sr4hz-paperforce`, which mixes in only demonstrations of its own set;
and what a uniform random force policy does to the force under each set."""

from __future__ import annotations

import dataclasses
import json

import gymnasium as gym
import numpy as np
import pytest

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.cli import main
from swrl_rlpd.collect.collector import CollectConfig, collect_episodes
from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.datasets.shipped import shipped_dataset
from swrl_rlpd.envs.articulated_env import FORCE_DELTA_SETS, EnvConfig
from swrl_rlpd.envs.observation import Q_NORM
from swrl_rlpd.envs.registration import ENV_ID_OF
from swrl_rlpd.learners.offline_data import default_datasets, load_offline
from swrl_rlpd.learners.presets import demonstrations_for, env_settings_for
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.policies.manual import ManualPolicy, force_choice_indices

ENV = "swrl_rlpd/HandwheelValve-v0"
PRESET = "cpu-dagger-nocut-mid-target-sr4hz-paperforce"
PAPER = FORCE_DELTA_SETS["paper"]


def test_the_manual_rule_under_the_papers_set_steps_by_a_tenth_and_cuts_with_its_one_decrease():
    assert force_choice_indices(PAPER) == {"up": 0, "hold": 1, "down": 2, "cut": 2}
    assert force_choice_indices(FORCE_DELTA_SETS["authors"])["cut"] == 3
    env = gym.make(ENV, config=EnvConfig(randomise=False, force_deltas=PAPER))
    policy = ManualPolicy(env.unwrapped)
    obs, info = env.reset(seed=0)
    forces, choices = [info["force"]], []
    for _ in range(120):
        action = policy.act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        choices.append(int(action["force"]))
        forces.append(info["force"])
        if terminated or truncated:
            break
    frame = obs[-1].copy()
    frame[Q_NORM] = env.unwrapped.near_limit_threshold + 0.01
    env.close()
    assert 3 not in choices and 0 in choices  # never the +1; the +0.1 brings the force up
    assert np.abs(np.diff(forces)).max() <= 0.5 + 1e-9 and max(forces) > 10.0
    assert policy.force_index(frame) == 2  # near the limit: the -0.1, the set's only decrease


def test_collection_under_the_papers_set_records_it_and_a_resume_keeps_it(tmp_path):
    given = EnvConfig(randomise=False, time_limit=0.1)
    out = str(tmp_path / "ds")
    result = collect_episodes(CollectConfig(env=ENV, episodes=1, out=out, force_deltas="paper"),
                              env_kwargs={"config": given}, progress=False)
    meta = lerobot_io.read_collection_meta(result.root)
    assert meta["force_rule"] == schema.force_rule(dataclasses.replace(given, force_deltas=PAPER))
    assert meta["force_rule"]["force_deltas"] == [0.1, 0.0, -0.1, 1.0]
    # the fields that differ from the defaults, as JSON: gym.make rebuilds the env from them
    assert meta["env_kwargs"] == {"config": {"force_deltas": [0.1, 0.0, -0.1, 1.0], "randomise": False, "time_limit": 0.1}}
    rebuilt = gym.make(ENV, **meta["env_kwargs"])
    assert rebuilt.unwrapped.config == dataclasses.replace(given, force_deltas=PAPER)
    rebuilt.close()
    with pytest.raises(ValueError, match=r"unknown EnvConfig fields \['force_delta'\]"):
        gym.make(ENV, config={"force_delta": [1.0]})
    assert meta["commands"][-1].split("  #")[0].endswith("--force-deltas paper")
    with pytest.raises(ValueError, match="resume it with the --force-deltas it was collected with"):
        collect_episodes(CollectConfig(env=ENV, episodes=2, out=out, resume=True),
                         env_kwargs={"config": given}, progress=False)
    with pytest.raises(ValueError, match="--force-deltas must be one of authors, paper"):
        collect_episodes(CollectConfig(env=ENV, episodes=1, out=str(tmp_path / "x"), force_deltas="plus-one"),
                         progress=False)


def test_the_preset_mixes_in_only_demonstrations_recorded_under_its_set():
    run = SwRLConfig(env=ENV, preset=PRESET)
    config = EnvConfig(**env_settings_for(run))
    assert config.force_deltas == PAPER
    datasets = default_datasets("handwheel", demonstrations_for(run), PRESET)
    assert datasets == (str(shipped_dataset("handwheel", "paperforce")),)
    env = gym.make(ENV, config=config)
    data = load_offline(datasets, env, config, ENV)
    assert int(data[schema.TD_ACTION_FORCE].max()) <= 2  # the Manual rule never picked the +1
    with pytest.raises(ValueError, match="another force rule: force_deltas"):
        load_offline(("datasets/handwheel_manual",), env, config, ENV)
    env.close()


def test_eval_runs_the_manual_rule_under_the_papers_set_and_records_it(tmp_path, capsys):
    run = tmp_path / "run"
    args = ["eval", "--run", str(run), "--env", "swrl_rlpd/LeverValve-v0", "--cases", "1", "--method", "manual"]
    assert main([*args, "--force-deltas", "paper"]) == 0, capsys.readouterr().err
    results = json.loads((run / "eval/lever/manual/results.json").read_text())
    assert results["env"] == {"force_deltas": [0.1, 0.0, -0.1, 1.0]}
    assert main(args) == 0  # the env's default set: nothing differs from the defaults
    assert json.loads((run / "eval/lever/manual/results.json").read_text())["env"] == {}
    # an RL checkpoint acts with the set it was trained with
    assert main([*args[:-1], "swrl", "--checkpoint", str(run), "--force-deltas", "paper"]) == 2
    assert "--force-deltas is for the rule methods (manual, manual-nocut)" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["handwheel", "lever", "door", "drawer"])
def test_a_random_force_policy_keeps_the_force_up_under_the_papers_set_and_drains_it_under_the_authors(name):
    # the cause 2 (results/random_force_drift/): uniform random force choices, S_R held at 0,
    # over the first 80 policy steps of the object's default case
    mean_force = {}
    for set_name, deltas in FORCE_DELTA_SETS.items():
        env = gym.make(ENV_ID_OF[name], config=EnvConfig(randomise=False, force_deltas=deltas))
        rng = np.random.default_rng(0)
        env.reset(seed=0)
        forces = []
        for _ in range(80):
            action = {"force": int(rng.integers(len(deltas))), "redundant": np.zeros(env.unwrapped.n_redundant, np.float32)}
            _, _, terminated, truncated, info = env.step(action)
            forces.append(info["force"])
            if terminated or truncated:
                break
        env.close()
        mean_force[set_name] = float(np.mean(forces))
    assert mean_force["authors"] < 1.0 < 10.0 < mean_force["paper"], mean_force
