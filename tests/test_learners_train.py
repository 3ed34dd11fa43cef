"""Generic TQC training: learning on Pendulum-v1 (continuous) and CartPole-v1 (discrete), the same
seed giving the same run, resume, refused checkpoints and the CLI."""

from __future__ import annotations

import csv
import json
import os
import signal

import pytest
import torch
from safetensors.torch import load_file

from swrl_rlpd.cli import main as cli_main
from swrl_rlpd.learners.checkpoint import load_checkpoint
from swrl_rlpd.learners.tqc import TQCConfig
from swrl_rlpd.learners.train_tqc import TrainTQCConfig, train

TINY = TQCConfig(n_critics=2, n_quantiles=5, drop_per_critic=1, batch_size=16, actor_hidden=(16,), critic_hidden=(16,))


def _tiny_run(out, steps, **kw):
    return TrainTQCConfig(
        env="Pendulum-v1", steps=steps, out=str(out), learning_starts=50, checkpoint_every=10_000, eval_episodes=0,
        quiet=True, **kw,
    )


def _log(run_dir):
    with open(run_dir / "log.csv") as f:
        return [{k: v for k, v in row.items() if k != "time_s"} for row in csv.DictReader(f)]


def test_pendulum_continuous_learns(tmp_path):
    # ~35 s on 2 shared cores; returns from about -1200 (random) to about -125
    _, summary = train(
        TrainTQCConfig(env="Pendulum-v1", steps=4000, out=str(tmp_path / "p"), learning_starts=500, quiet=True, eval_episodes=5),
        TQCConfig(n_critics=2, actor_hidden=(64, 64), critic_hidden=(128, 128), batch_size=128, lr=1e-3),
    )
    assert summary["eval_mean_return"] > -400


def test_cartpole_discrete_solves(tmp_path):
    # ~50 s on 2 shared cores; seeds 0, 1, 2 reach 456, 500, 223
    _, summary = train(
        TrainTQCConfig(env="CartPole-v1", steps=8000, out=str(tmp_path / "c"), learning_starts=500, quiet=True, eval_episodes=5),
        TQCConfig(n_critics=2, actor_hidden=(64, 64), critic_hidden=(128, 128), batch_size=128, lr=1e-3,
                  discrete_entropy_scale=0.3, tau=0.01, gamma=0.98),
    )
    assert summary["eval_mean_return"] >= 195


def test_same_seed_same_run_and_resume_continues_it(tmp_path):
    """Pendulum episodes last 200 steps, so a checkpoint at step 200 falls between episodes and the
    resumed run must be bit-identical to the uninterrupted one."""
    train(_tiny_run(tmp_path / "a", 400), TINY)
    train(_tiny_run(tmp_path / "b", 400), TINY)
    train(_tiny_run(tmp_path / "c", 200), TINY)
    _, summary = train(_tiny_run(tmp_path / "c", 400, resume=True), TINY)
    assert summary["step"] == 400 and summary["episodes"] == 2
    weights = {name: load_file(tmp_path / name / "checkpoint" / "model.safetensors") for name in "abc"}
    assert weights["a"].keys() == weights["b"].keys() == weights["c"].keys()
    for key, value in weights["a"].items():
        assert torch.equal(value, weights["b"][key]), key
        assert torch.equal(value, weights["c"][key]), key
    assert _log(tmp_path / "a") == _log(tmp_path / "b") == _log(tmp_path / "c")
    assert [int(r["step"]) for r in _log(tmp_path / "c")] == [200, 400]
    train(_tiny_run(tmp_path / "d", 400, seed=1), TINY)
    assert _log(tmp_path / "d") != _log(tmp_path / "a")


def test_checkpoint_from_another_config_is_refused(tmp_path):
    agent, _ = train(_tiny_run(tmp_path / "r", 100), TINY)
    other = TQCConfig(**{**TINY.__dict__, "critic_hidden": (32,)})
    with pytest.raises(ValueError, match=r"agent\.critic_hidden: \[16\] -> \[32\]"):
        train(_tiny_run(tmp_path / "r", 200, resume=True), other)
    with pytest.raises(ValueError, match=r"run\.env: Pendulum-v1 -> MountainCarContinuous-v0"):
        train(TrainTQCConfig(**{**_tiny_run(tmp_path / "r", 200, resume=True).__dict__, "env": "MountainCarContinuous-v0"}), TINY)
    with pytest.raises(FileExistsError, match="--resume"):
        train(_tiny_run(tmp_path / "r", 200), TINY)
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        train(_tiny_run(tmp_path / "none", 200, resume=True), TINY)
    # same config, other shapes (e.g. a hand-edited file): refused before anything is copied
    saved = json.loads((tmp_path / "r" / "checkpoint" / "config.json").read_text())
    expected = dict(agent.state_dict())
    expected["critic.heads.0.weight"] = torch.zeros(3, 3)
    with pytest.raises(ValueError, match=r"critic\.heads\.0\.weight: \(2, 4, 16\) vs \(3, 3\)"):
        load_checkpoint(tmp_path / "r" / "checkpoint", saved, expected)


def test_cli_train_tqc_discrete(tmp_path):
    out = tmp_path / "cli"
    rc = cli_main([
        "train", "tqc", "--env", "CartPole-v1", "--steps", "120", "--learning-starts", "60", "--out", str(out),
        "--quiet", "--n-critics", "2", "--n-quantiles", "5", "--drop-per-critic", "1", "--actor-hidden", "16",
        "--critic-hidden", "16", "--batch-size", "16", "--eval-episodes", "1", "--checkpoint-every", "50",
    ])
    assert rc == 0
    assert (out / "checkpoint" / "model.safetensors").is_file()
    assert json.loads((out / "agent_config.json").read_text())["critic_hidden"] == [16]
    rows = _log(out)
    assert rows and all(float(r["episode_return"]) > 0 for r in rows)
    assert json.loads((out / "eval.json").read_text())["step"] == 120
    assert cli_main(["train", "tqc", "--env", "Blackjack-v1", "--steps", "10", "--out", str(tmp_path / "bj"), "--quiet"]) == 2


def test_an_interrupt_during_an_update_lands_after_it_and_the_checkpoint_holds_it(tmp_path, monkeypatch):
    from swrl_rlpd.learners import tqc

    update, calls = tqc.TQCAgent.update, []

    def interrupted_on_the_third(self, batch):
        calls.append(1)
        if len(calls) == 3:
            os.kill(os.getpid(), signal.SIGINT)
        return update(self, batch)

    monkeypatch.setattr(tqc.TQCAgent, "update", interrupted_on_the_third)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train(_tiny_run(out, 400), TINY)
    assert len(calls) == 3
    state = torch.load(out / "checkpoint" / "state.pt", weights_only=True)
    assert state["step"] == 53  # learning starts after step 50: the third update is step 53's
    assert all(s["step"] == 3 for s in state["optimizers"]["critic"]["state"].values())  # ... and it was saved
