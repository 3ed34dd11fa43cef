"""Where a round of updates runs (learners/update_rounds.py): the choice of learners, and a round's
submit / wait on threads and in the caller's thread. The learner processes and the same weights
on every kind are tested through the trainer in test_swrl_parallel_learners.py."""

import threading

import pytest
import torch

from swrl_rlpd.learners.update_rounds import UpdateRounds, learner_kind

CPU, CUDA = torch.device("cpu"), torch.device("cuda")


def test_learners_are_chosen_by_policies_backend_and_device():
    assert learner_kind(False, 2, False, "process", CPU) == "sequential"
    assert learner_kind(True, 1, False, "process", CPU) == "sequential"  # one policy: nothing beside it
    assert learner_kind(True, 1, True, "process", CPU) == "process"  # ... unless the env steps on meanwhile
    assert learner_kind(True, 2, False, "process", CPU) == "process"
    assert learner_kind(True, 2, False, "thread", CPU) == "thread"
    assert learner_kind(True, 2, False, "process", CUDA) == "thread"  # CUDA state does not survive a fork


class _Replay:
    def gather(self, indices):
        return indices


class _Agent:
    """Records each batch it is updated on and the thread that ran it; fails on `fail_on`."""

    def __init__(self, fail_on=None, gate: threading.Event | None = None):
        self.batches, self.threads, self.fail_on, self.gate = [], set(), fail_on, gate

    def update(self, batch):
        if self.gate is not None:
            assert self.gate.wait(5)
        if batch == self.fail_on:
            raise RuntimeError(f"update failed on batch {batch}")
        self.batches.append(batch)
        self.threads.add(threading.get_ident())
        return {"loss_critic": float(batch), "loss_actor": -float(batch)}


def _rounds(kind, agents):
    return UpdateRounds(kind, agents, {n: _Replay() for n in agents}, torch_threads=1)


def test_a_threaded_round_runs_each_policy_off_the_callers_thread_and_is_waited_for():
    gate = threading.Event()
    agents = {"sk": _Agent(gate=gate), "sr": _Agent(gate=gate)}
    rounds = _rounds("thread", agents)
    rounds.submit({"sk": [1, 2, 3], "sr": [4, 5]})
    assert rounds.in_flight and agents["sk"].batches == []  # held at the gate: the caller went on
    gate.set()
    results = rounds.wait()
    assert not rounds.in_flight
    assert results == {"sk": {"loss_critic": 3.0, "loss_actor": -3.0}, "sr": {"loss_critic": 5.0, "loss_actor": -5.0}}
    assert agents["sk"].batches == [1, 2, 3] and agents["sr"].batches == [4, 5]
    assert threading.get_ident() not in agents["sk"].threads | agents["sr"].threads
    assert rounds.wait() == {}  # nothing in flight
    rounds.close()


def test_a_sequential_round_runs_at_submit_in_the_callers_thread():
    agents = {"sk": _Agent(), "sr": _Agent()}
    rounds = _rounds("sequential", agents)
    rounds.submit({"sk": [1], "sr": [2]})
    assert agents["sk"].batches == [1] and agents["sr"].batches == [2]
    assert agents["sk"].threads == {threading.get_ident()}
    assert rounds.wait()["sr"]["loss_critic"] == 2.0
    rounds.close()


def test_a_failed_update_surfaces_at_the_wait_and_drops_the_round():
    agents = {"sk": _Agent(), "sr": _Agent(fail_on=5)}
    rounds = _rounds("thread", agents)
    rounds.submit({"sk": [1], "sr": [4, 5, 6]})
    with pytest.raises(RuntimeError, match="update failed on batch 5"):
        rounds.wait()
    assert not rounds.in_flight and rounds.wait() == {}
    assert agents["sr"].batches == [4]  # the round stopped at the failure
    rounds.close()


def test_an_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="learner kind must be one of sequential, process, thread"):
        _rounds("gpu", {"sk": _Agent()})
