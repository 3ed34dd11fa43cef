"""The S_K and S_R policies learn in parallel threads from the same env steps, with exactly the
weights of the sequential loop; a learner that fails stops the run with its last checkpoint intact,
and the run then resumes."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from tiny_agent import TINY

from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.swrl import SwRLConfig, SwRLTrainer

ENV = "swrl_rlpd/HandwheelValve-v0"


def _trainer(out: Path, parallel: bool, steps: int = 60, **run) -> SwRLTrainer:
    config = SwRLConfig(env=ENV, steps=steps, out=str(out), learning_starts=20, update_every=2, updates_per_round=2,
                        quiet=True, seed=7, checkpoint_every=10_000, parallel_learners=parallel, **run)
    return SwRLTrainer("swrl", config, agent_config_for("cpu", **TINY))


def test_parallel_learners_give_the_sequential_weights_bit_for_bit(tmp_path):
    trainers = {}
    for parallel in (False, True):
        t = _trainer(tmp_path / f"p{parallel}", parallel)
        t.train()
        trainers[parallel] = t
    seq, par = trainers[False], trainers[True]
    assert seq.updates == par.updates == {"sk": 42, "sr": 42}  # rounds at steps 20, 22, .., 60, both policies
    for name in ("sk", "sr"):
        a, b = seq.agents[name].state_dict(), par.agents[name].state_dict()
        assert all(torch.equal(a[k], b[k]) for k in a), name
    assert not torch.equal(seq.agents["sk"].state_dict()["actor.net.0.weight"],
                           _trainer(tmp_path / "fresh", False).agents["sk"].state_dict()["actor.net.0.weight"])


def test_a_failing_learner_stops_the_run_keeps_the_checkpoint_and_resumes(tmp_path):
    out = tmp_path / "run"
    _trainer(out, True, steps=30).train()
    saved = (out / "checkpoint" / "model.safetensors").read_bytes()
    broken = _trainer(out, True, steps=60, resume=True)

    def fail(batch):
        raise RuntimeError("learner sr died")

    broken.agents["sr"].update = fail
    with pytest.raises(RuntimeError, match="learner sr died"):
        broken.train()
    assert (out / "checkpoint" / "model.safetensors").read_bytes() == saved
    assert _trainer(out, True, steps=60, resume=True).train()["env_steps"] == 60
