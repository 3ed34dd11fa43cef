"""Training runs are crash-safe and load nothing executable: replay state is data only (a planted
pickle never runs), a checkpoint is one atomic unit of the size of what was filled, a torn one is
refused by name, SIGTERM saves like Ctrl-C and the run resumes, and non-finite data or losses stop
with a clear error instead of training on."""

from __future__ import annotations

import os
import pickle
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import torch
from tiny_agent import TINY

from swrl_rlpd.datasets.replay import load_lerobot_transitions
from swrl_rlpd.learners.checkpoint import REPLAY_PREFIX
from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig

ENV = "swrl_rlpd/HandwheelValve-v0"
ROOT = Path(__file__).resolve().parents[1]


class _Payload:
    """Unpickling this creates the marker file: proof that a pickle from the run folder ran."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (open, (str(self.marker), "w"))


def _trainer(out: Path, steps: int = 40, **run) -> SwRLTrainer:
    config = SwRLConfig(env=ENV, steps=steps, out=str(out), learning_starts=20, update_every=1, updates_per_round=1,
                        quiet=True, seed=3, checkpoint_every=10_000, **run)
    return SwRLTrainer("swrl", config, agent_config_for("cpu", **TINY))


def test_planted_pickle_in_the_run_folder_never_runs(tmp_path):
    out = tmp_path / "run"
    _trainer(out, steps=30).train()
    marker = tmp_path / "pwned"
    for folder in (out / "checkpoint", out / "checkpoint_replay", out / "checkpoint_replay" / "sk"):
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "pickle.pkl").write_bytes(pickle.dumps(_Payload(marker)))
    summary = _trainer(out, steps=50, resume=True).train()
    assert summary["env_steps"] == 50
    assert not marker.exists()


def test_checkpoint_holds_the_filled_replay_rows_and_is_small(tmp_path):
    out = tmp_path / "run"
    trainer = _trainer(out, steps=25)
    trainer.train()
    files = {p.name: p.stat().st_size for p in (out / "checkpoint").iterdir()}
    assert {f"{REPLAY_PREFIX}sk.safetensors", f"{REPLAY_PREFIX}sr.safetensors", "manifest.json"} <= set(files)
    # 25 transitions of 2 x 10 x 27 float32 are ~54 kB per buffer, not the 200k-row capacity (~440 MB)
    assert sum(files.values()) < 2_000_000
    resumed = _trainer(out, steps=25, resume=True)
    resumed.restore()
    for name in ("sk", "sr"):
        assert len(resumed.buffers[name]) == 25
        a = trainer.buffers[name].storage[:25]
        b = resumed.buffers[name].storage[:25]
        assert np.array_equal(a["observation"].numpy(), b["observation"].numpy())


def test_torn_checkpoint_is_refused_by_name(tmp_path):
    out = tmp_path / "run"
    _trainer(out, steps=25).train()
    (out / "checkpoint" / f"{REPLAY_PREFIX}sr.safetensors").unlink()
    with pytest.raises(ValueError, match=f"torn.*{REPLAY_PREFIX}sr.safetensors missing"):
        _trainer(out, steps=40, resume=True).train()


def test_a_save_cut_between_its_renames_resumes_from_the_old_folder(tmp_path):
    out = tmp_path / "run"
    _trainer(out, steps=25).train()
    (out / "checkpoint").rename(out / "checkpoint.old")
    assert _trainer(out, steps=35, resume=True).train()["env_steps"] == 35


def test_non_finite_loss_stops_and_keeps_the_last_good_checkpoint(tmp_path):
    out = tmp_path / "run"
    _trainer(out, steps=25).train()
    good = (out / "checkpoint" / "model.safetensors").read_bytes()
    trainer = _trainer(out, steps=60, resume=True)
    trainer.update_round = lambda: {"loss_critic_sk": float("nan"), "loss_actor_sk": 0.0}
    with pytest.raises(FloatingPointError, match="non-finite loss_critic_sk"):
        trainer.train()
    assert (out / "checkpoint" / "model.safetensors").read_bytes() == good


def test_nan_in_offline_data_is_refused_naming_episode_and_frame(tmp_path):
    root = tmp_path / "drawer_nan"
    shutil.copytree(ROOT / "datasets" / "drawer_manual", root)
    path = sorted((root / "data").rglob("*.parquet"))[0]
    table = pq.read_table(path)
    rows = table.to_pylist()
    target = next(i for i, r in enumerate(rows) if r["episode_index"] == 1 and r["frame_index"] == 7)
    rows[target]["next.reward_sk"] = [float("nan")] if isinstance(rows[target]["next.reward_sk"], list) else float("nan")
    pq.write_table(type(table).from_pylist(rows, schema=table.schema), path)
    import gymnasium as gym

    env = gym.make("swrl_rlpd/Drawer-v0")
    with pytest.raises(ValueError, match="next.reward_sk is not finite.*episode 1 frame 7"):
        load_lerobot_transitions(root, env.observation_space, env.action_space)


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "swrl_rlpd.cli", *args]


def test_sigterm_mid_training_saves_and_resume_finishes(tmp_path):
    out = tmp_path / "pendulum"
    train = ["train", "tqc", "--env", "Pendulum-v1", "--learning-starts", "200", "--checkpoint-every", "100000",
             "--eval-episodes", "0", "--batch-size", "32", "--actor-hidden", "16", "--critic-hidden", "16",
             "--n-critics", "2", "--n-quantiles", "5", "--drop-per-critic", "1", "--quiet", "--out", str(out)]
    env = {**os.environ, "HF_HUB_OFFLINE": "1"}
    proc = subprocess.Popen(_cli(*train, "--steps", "100000"), env=env, stderr=subprocess.PIPE, text=True)
    log = out / "log.csv"
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and (not log.exists() or len(log.read_text().splitlines()) < 4):
        time.sleep(0.5)  # three finished episodes (600 steps): past learning_starts
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert (out / "checkpoint" / "manifest.json").is_file()
    saved_step = torch.load(out / "checkpoint" / "state.pt", weights_only=True)["step"]
    assert saved_step >= 600  # what ran before the signal was saved, not only the start
    rows = len(log.read_text().splitlines())
    done = subprocess.run(_cli(*train, "--steps", str(saved_step + 400), "--resume"), env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert len(log.read_text().splitlines()) > rows  # the same run goes on, in the same log


@pytest.mark.parametrize(
    "argv, message",
    [
        (["train", "swrl", "--steps", "0"], "--steps must be >= 1, got 0"),
        (["train", "swrl", "--steps", "-5"], "--steps must be >= 1, got -5"),
        (["train", "tqc", "--env", "NoSuchEnv-v0"], "--env NoSuchEnv-v0"),
        (["train", "tqc", "--batch-size", "0"], "batch_size must be >= 1"),
        (["train", "bc", "--epochs", "0", "--dataset", str(ROOT / "datasets" / "drawer_manual")], "--epochs must be >= 1"),
    ],
)
def test_bad_training_input_is_a_one_line_error(tmp_path, capsys, argv, message):
    from swrl_rlpd.cli import main

    assert main([*argv, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_optional_bool_flags_parse_as_booleans():
    import argparse

    from swrl_rlpd.config import add_dataclass_args, dataclass_from_args
    from swrl_rlpd.pipelines.compare import CompareConfig

    parser = argparse.ArgumentParser()
    add_dataclass_args(parser, CompareConfig)
    assert dataclass_from_args(CompareConfig, parser.parse_args(["--no-parallel-learners"])).parallel_learners is False
    assert dataclass_from_args(CompareConfig, parser.parse_args(["--parallel-learners"])).parallel_learners is True
    assert dataclass_from_args(CompareConfig, parser.parse_args([])).parallel_learners is None
