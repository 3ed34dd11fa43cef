"""Where and when a round of gradient updates runs: SwRL's policies one after the other, in a
thread each, or in learner processes (learner_process.py), all from batches whose indices the
trainer drew beforehand in one fixed order. An update reads only its batch and its own agent (its
noise from the agent's own generator), so every way gives the same weights, bit for bit.

With learner processes and more than one policy, the last policy's updates run in the trainer's
own process, at the wait, and every other policy has a process: the trainer would only sit waiting
otherwise, so two policies keep two processes busy on two cores instead of three. Against a
process for every policy, in alternated pairs of 700-step runs of the cpu preset: 0.96-1.21x env
steps/s over 14 pairs, median 1.03x. With S_K in the trainer instead: median 1.07x over 8 pairs,
but 1.00x over 6 later ones.

A round is submitted, then waited for; in between the trainer may step the env
(`act_while_learning`), and must not write the replay storage a learner is reading. An interrupt
(SIGINT, SIGTERM) during the updates the trainer runs itself lands after them, as learner
processes ignore it, so a checkpoint holds whole rounds.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Callable

import torch

from swrl_rlpd.datasets.replay import MixedReplay
from swrl_rlpd.executor import in_worker
from swrl_rlpd.interrupts import signals_deferred
from swrl_rlpd.learners.learner_process import LearnerDied, LearnerProcess
from swrl_rlpd.learners.tqc import TQCAgent

KINDS = ("sequential", "process", "thread")


def learner_kind(parallel: bool, n_policies: int, act_while_learning: bool, backend: str, device: torch.device) -> str:
    """"sequential" (in the loop), "process" (a learner process each) or "thread" (a thread each: on
    a GPU, or inside an executor's worker, which may not fork)."""
    # a single policy (vanilla, swrl-sr, swrl-sk) gains from a learner of its own only beside the env steps
    if not parallel or (n_policies == 1 and not act_while_learning):
        return "sequential"
    if backend == "process" and device.type == "cpu" and not in_worker():
        return "process"
    return "thread"


class UpdateRounds:
    """Runs each submitted round of every policy's updates on the learners of one `kind`."""

    def __init__(self, kind: str, agents: dict[str, TQCAgent], replays: dict[str, MixedReplay], torch_threads: int):
        if kind not in KINDS:
            raise ValueError(f"learner kind must be one of {', '.join(KINDS)}, got {kind!r}")
        self.kind, self.agents, self.replays, self.torch_threads = kind, agents, replays, torch_threads
        self._processes: dict[str, LearnerProcess] = {}  # forked at the first round: the storage exists then
        # the policy the trainer's process learns itself, at the wait (learner processes only)
        self.in_trainer = list(agents)[-1] if kind == "process" and len(agents) > 1 else None
        self._in_trainer_round: list | None = None  # its drawn batches while the round is in flight
        self._pool = (ThreadPoolExecutor(len(agents), thread_name_prefix="learner",
                                         initializer=lambda: torch.set_num_threads(torch_threads))
                      if kind == "thread" else None)
        self._waits: dict[str, Callable[[], dict]] | None = None  # the round in flight: a wait per policy
        self._done: dict[str, dict] = {}  # its policies that have finished

    @property
    def in_flight(self) -> bool:
        return self._waits is not None

    def _learn(self, name: str, drawn: list) -> dict[str, float]:
        # the rows are gathered here, by the policy's own learner: the storage is not written while
        # a round is in flight
        for indices in drawn:
            metrics = self.agents[name].update(self.replays[name].gather(indices))
        return metrics

    def submit(self, batches: dict[str, list]) -> None:
        """Start a round: each policy's updates on its drawn batches (`MixedReplay.draw`)."""
        if self.kind == "process":
            if not self._processes:
                self._processes = {n: LearnerProcess(n, self.agents[n], self.replays[n], self.torch_threads)
                                   for n in self.agents if n != self.in_trainer}
            self._waits = {}
            for n, drawn in batches.items():
                if n == self.in_trainer:
                    self._in_trainer_round = drawn
                else:
                    self._processes[n].submit(drawn)
                    self._waits[n] = self._processes[n].result
        elif self.kind == "thread":
            self._waits = {n: self._pool.submit(self._learn, n, drawn).result for n, drawn in batches.items()}
        else:  # one policy after the other, now; an interrupt lands after the round, as with learner processes
            with signals_deferred():
                done = {n: self._learn(n, drawn) for n, drawn in batches.items()}
                self._waits = {n: (lambda n=n: done[n]) for n in done}

    def wait(self) -> dict[str, dict[str, float]]:
        """Each policy's last update metrics once the round in flight is over ({} when none is),
        after the trainer's own policy's updates with learner processes; a learner's death or
        exception surfaces here and drops the round."""
        if self._waits is None:
            return {}
        try:
            if self._in_trainer_round is not None:
                with signals_deferred():  # an interrupt lands after the updates, as in a learner process
                    self._done[self.in_trainer] = self._learn(self.in_trainer, self._in_trainer_round)
                    self._in_trainer_round = None
            for n in list(self._waits):  # an interrupt between two waits leaves only the other to wait for
                self._done[n] = self._waits[n]()
                del self._waits[n]
        except Exception:
            self._waits, self._done, self._in_trainer_round = None, {}, None
            raise
        results, self._waits, self._done = self._done, None, {}
        return results

    def pull_state(self) -> None:
        """The optimizer and generator states into the trainer's agents (they live in the learner
        processes), before a checkpoint."""
        for process in self._processes.values():
            process.pull_state()

    def close(self) -> None:
        """Stop the learners, learner processes handing their state over first when they still can
        (after a death the run stops without saving)."""
        processes, self._processes = self._processes, {}
        for process in processes.values():
            try:
                process.pull_state()
            except (LearnerDied, RuntimeError):
                pass
            process.close()
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
