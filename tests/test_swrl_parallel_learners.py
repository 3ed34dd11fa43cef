"""The S_K and S_R policies learn in parallel (a process or a thread each) from the same env steps,
with exactly the weights of the sequential loop; a learner that fails or whose process dies stops
the run with its last checkpoint intact, and the run then resumes."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest
import torch
from tiny_agent import TINY

from swrl_rlpd import executor
from swrl_rlpd.executor import BackendConfig, in_worker, open_executor
from swrl_rlpd.learners.learner_process import LearnerDied
from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig

ENV = "swrl_rlpd/HandwheelValve-v0"


def _trainer(out: Path, parallel: bool, steps: int = 60, backend: str = "process", **run) -> SwRLTrainer:
    config = SwRLConfig(env=ENV, steps=steps, out=str(out), learning_starts=20, update_every=2, updates_per_round=2,
                        quiet=True, seed=7, checkpoint_every=10_000, parallel_learners=parallel,
                        learner_backend=backend, **run)
    return SwRLTrainer("swrl", config, agent_config_for("cpu", **TINY))


def _in_worker(state, item) -> bool:
    return in_worker()


def test_the_default_learners_are_a_process_each_on_cpu_and_threads_inside_an_executors_worker(tmp_path, monkeypatch):
    default = SwRLConfig.learner_backend
    assert default == "process"
    assert _trainer(tmp_path / "default", True, steps=24, backend=default).train()["learners"] == "process"
    assert _trainer(tmp_path / "seq", False, steps=24, backend=default).train()["learners"] == "sequential"
    # a local pool's workers are daemonic (no children of their own); a Ray worker may not fork either
    assert not in_worker()
    with open_executor(BackendConfig(), workers=2) as pool:
        assert list(pool.map(_in_worker, [0, 1])) == [True, True]
    monkeypatch.setattr(executor, "_in_ray_task", True)
    assert in_worker()
    assert _trainer(tmp_path / "in_ray", True, steps=24, backend=default).train()["learners"] == "thread"


@pytest.mark.parametrize("backend", ["process", "thread"])
def test_parallel_learners_give_the_sequential_weights_bit_for_bit(tmp_path, backend):
    trainers = {}
    for parallel in (False, True):
        t = _trainer(tmp_path / f"p{parallel}", parallel, backend=backend)
        t.train()
        trainers[parallel] = t
    seq, par = trainers[False], trainers[True]
    assert seq.updates == par.updates == {"sk": 42, "sr": 42}  # rounds at steps 20, 22, .., 60, both policies
    for name in ("sk", "sr"):
        a, b = seq.agents[name].state_dict(), par.agents[name].state_dict()
        assert all(torch.equal(a[k], b[k]) for k in a), name
        # the optimizer moments and the update generator came back from the processes too
        sa, sb = seq.agents[name].optimizer_state_dict(), par.agents[name].optimizer_state_dict()
        assert torch.equal(sa["generator"], sb["generator"]), name
        moments = lambda st: [t for v in st["critic"]["state"].values() for t in v.values()]  # noqa: E731
        assert all(torch.equal(x, y) for x, y in zip(moments(sa), moments(sb), strict=True)), name
    assert not torch.equal(seq.agents["sk"].state_dict()["actor.net.0.weight"],
                           _trainer(tmp_path / "fresh", False).agents["sk"].state_dict()["actor.net.0.weight"])


@pytest.mark.parametrize("backend", ["process", "thread"])
def test_a_failing_learner_stops_the_run_keeps_the_checkpoint_and_resumes(tmp_path, backend):
    out = tmp_path / "run"
    _trainer(out, True, steps=30, backend=backend).train()
    saved = (out / "checkpoint" / "model.safetensors").read_bytes()
    broken = _trainer(out, True, steps=60, backend=backend, resume=True)

    def fail(batch):
        raise RuntimeError("learner sr died")

    broken.agents["sr"].update = fail
    with pytest.raises(RuntimeError, match="learner sr died"):
        broken.train()
    assert (out / "checkpoint" / "model.safetensors").read_bytes() == saved
    assert _trainer(out, True, steps=60, backend=backend, resume=True).train()["env_steps"] == 60


def test_a_killed_learner_process_is_reported_keeps_the_checkpoint_and_resumes(tmp_path):
    out = tmp_path / "run"
    _trainer(out, True, steps=30).train()
    saved = (out / "checkpoint" / "model.safetensors").read_bytes()
    broken = _trainer(out, True, steps=60, resume=True)
    update = broken.agents["sk"].update
    calls = []

    def killed_on_the_third_update(batch):
        calls.append(1)
        if len(calls) == 3:
            os.kill(os.getpid(), signal.SIGKILL)  # inside the learner process (forked with this method)
        return update(batch)

    broken.agents["sk"].update = killed_on_the_third_update
    with pytest.raises(LearnerDied, match="learner process of policy sk died .*exit code -9.*--resume"):
        broken.train()
    assert (out / "checkpoint" / "model.safetensors").read_bytes() == saved
    resumed = _trainer(out, True, steps=60, resume=True)
    assert resumed.train()["env_steps"] == 60 and resumed.updates["sk"] == resumed.updates["sr"] > 0


def test_acting_while_learning_gives_the_same_weights_with_every_backend_and_stores_every_step(tmp_path):
    """The env steps of the next round run during a round, acting with the actors of the round
    before: the same run whichever backend learns (so acting never reads weights in flight), not
    the run of the default loop, and every transition stepped meanwhile reaches the buffers."""
    runs = {}
    for parallel, backend in ((False, "thread"), (True, "thread"), (True, "process")):
        t = _trainer(tmp_path / f"{parallel}{backend}", parallel, steps=61, backend=backend, act_while_learning=True)
        t.train()
        runs[parallel, backend] = t
    default = _trainer(tmp_path / "default", False, steps=61)
    default.train()
    seq = runs[False, "thread"]
    for t in runs.values():
        assert t.updates == {"sk": 42, "sr": 42}  # the round started at step 60 ends before the run does
        assert len(t.buffers["sk"]) == len(t.buffers["sr"]) == 61  # step 61, stepped during it, is stored
        assert all(a._acting_actor is None for a in t.agents.values())  # evaluation acts with the last weights
        for name in ("sk", "sr"):
            a, b = seq.agents[name].state_dict(), t.agents[name].state_dict()
            assert all(torch.equal(a[k], b[k]) for k in a), name
        rows = lambda tr: tr.buffers["sr"].storage[:61]  # noqa: E731
        assert torch.equal(rows(seq)["action_redundant"], rows(t)["action_redundant"])
    a, b = seq.agents["sr"].state_dict(), default.agents["sr"].state_dict()
    assert not all(torch.equal(a[k], b[k]) for k in a)


def _recording_pids(trainer: SwRLTrainer, log: Path) -> None:
    """Each policy's updates append the pid that ran them to `log` (a file: learner processes too)."""
    for name, agent in trainer.agents.items():
        def update(batch, name=name, update=agent.update):
            with log.open("a") as f:
                f.write(f"{name} {os.getpid()}\n")
            return update(batch)
        agent.update = update


def test_learner_processes_leave_the_last_policy_to_the_trainers_own_process(tmp_path):
    trainer = _trainer(tmp_path / "run", True, steps=30)
    log = tmp_path / "pids.txt"
    _recording_pids(trainer, log)
    trainer.train()
    pids = {}
    for name, pid in (line.split() for line in log.read_text().splitlines()):
        pids.setdefault(name, []).append(int(pid))
    assert trainer.rounds.in_trainer == "sr"
    assert len(pids["sk"]) == len(pids["sr"]) == trainer.updates["sk"] == trainer.updates["sr"] == 12
    assert set(pids["sr"]) == {os.getpid()}  # the trainer learns S_R while it waits for S_K's process
    assert len(set(pids["sk"])) == 1 and os.getpid() not in pids["sk"]


@pytest.mark.parametrize("parallel", [False, True])  # S_R in the trainer: after S_K's updates, or beside them
def test_an_interrupt_during_the_trainers_own_updates_lands_after_the_round_and_resumes(tmp_path, parallel):
    out = tmp_path / "run"
    trainer = _trainer(out, parallel, steps=60)
    update = trainer.agents["sr"].update
    calls = []

    def interrupted_in_the_third(batch):
        calls.append(1)
        if len(calls) == 3:  # the first update of the round at step 22
            os.kill(os.getpid(), signal.SIGINT)
        return update(batch)

    trainer.agents["sr"].update = interrupted_in_the_third
    with pytest.raises(KeyboardInterrupt):
        trainer.train()
    assert len(calls) == 4  # the round's second update ran before the interrupt landed
    assert trainer.step == 22 and trainer.updates == {"sk": 4, "sr": 4}  # the saved state holds whole rounds
    resumed = _trainer(out, parallel, steps=60, resume=True)
    assert resumed.train()["env_steps"] == 60 and resumed.updates == {"sk": 42, "sr": 42}
