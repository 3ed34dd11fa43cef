"""A policy's gradient updates in a process of its own (`learner_backend="process"`), so that
SwRL's two policies learn on two cores at once without sharing Python's GIL, which serialises the
Python half of each update in threads (the trainer's own process learns the other policy meanwhile:
update_rounds.py).

The agent's parameters and buffers and the policy's replay storage go to shared memory and the
process is forked from the trainer, so it starts with the trainer's agent exactly as it is
(weights, optimizer state, the update generator's state), its in-place updates are the trainer's
weights, and it reads the transitions the trainer keeps writing. The trainer draws every batch's
indices (`MixedReplay.draw`), in the order the sequential loop draws them, and sends only those
down a pipe; the process gathers the rows itself. The trainer waits for the round to end before it
acts again, so nothing reads weights that are being written (with `act_while_learning` it acts
meanwhile with its own copy of each actor, refreshed between rounds, and holds the new transitions
back until the round ends, so the storage a learner reads stays as drawn). The optimizer and generator states
live in the process and come back for a checkpoint (`pull_state`). The weights are therefore those
of the sequential loop, bit for bit.

A process that dies (killed, out of memory) is reported as `LearnerDied`; the trainer then stops
without writing a checkpoint, so the last good one stays and `--resume` continues from it. The
process ignores SIGINT and SIGTERM: the trainer owns the interrupt, finishes the round in flight,
collects the state and stops its learners, so a signal never leaves half-updated weights behind.
"""

from __future__ import annotations

import multiprocessing as mp
import pickle
import signal
import traceback

import torch

from swrl_rlpd.datasets.replay import MixedReplay
from swrl_rlpd.learners.tqc import TQCAgent

_POLL_S = 0.5  # how often a waiting trainer checks that its learner is still alive


class LearnerDied(RuntimeError):
    pass


def _indices_to_wire(rounds: list) -> list:
    """The drawn index tensors as numpy arrays: pickling a tensor goes through torch.save (0.3 ms to
    dump and 0.7 ms to load a round's four), an array's buffer is copied as it is."""
    return [[tuple(None if i is None else i.numpy() for i in chunk) for chunk in drawn] for drawn in rounds]


def _indices_from_wire(rounds: list) -> list:
    return [[tuple(None if i is None else torch.from_numpy(i) for i in chunk) for chunk in drawn] for drawn in rounds]


def _serve(conn, agent: TQCAgent, replay: MixedReplay, threads: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    torch.set_num_threads(threads)
    while True:
        try:
            command, payload = pickle.loads(conn.recv_bytes())
        except EOFError:
            return  # the trainer is gone
        try:
            if command == "update":
                for drawn in _indices_from_wire(payload):
                    metrics = agent.update(replay.gather(drawn))
                reply = ("ok", metrics)
            elif command == "state":
                reply = ("ok", agent.optimizer_state_dict())
            else:  # "stop"
                reply = ("ok", None)
        except Exception as err:  # reported to the trainer, which stops the run
            reply = ("error", f"{type(err).__name__}: {err}\n{traceback.format_exc()}")
        conn.send_bytes(pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL))
        if command == "stop":
            return


class LearnerProcess:
    """One policy's learner over its replay: `submit(drawn)` (one `MixedReplay.draw` per update),
    then `result()` -> the last update's metrics. Make it once the replay holds transitions: its
    storage is allocated by the first write, and only storage allocated before the fork is shared."""

    def __init__(self, name: str, agent: TQCAgent, replay: MixedReplay, threads: int):
        if agent.device.type != "cpu":
            raise ValueError("learner processes share CPU memory; on a GPU use the thread learners")
        self.name, self.agent = name, agent
        agent.loss.share_memory()
        replay.share_memory_()
        ctx = mp.get_context("fork")  # the child must start from this process's agent, not a rebuilt one
        self._conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_serve, args=(child, agent, replay, threads), name=f"learner-{name}", daemon=True)
        self.process.start()
        child.close()
        self._pending = 0

    def _send(self, command: str, payload=None) -> None:
        self._conn.send_bytes(pickle.dumps((command, payload), protocol=pickle.HIGHEST_PROTOCOL))
        self._pending += 1

    def _receive(self):
        while not self._conn.poll(_POLL_S):
            if not self.process.is_alive():
                raise LearnerDied(self._died())
        try:
            status, value = pickle.loads(self._conn.recv_bytes())
        except (EOFError, ConnectionResetError):
            self.process.join(1.0)
            raise LearnerDied(self._died()) from None
        self._pending -= 1
        if status == "error":
            raise RuntimeError(f"learner {self.name} failed: {value}")
        return value

    def _died(self) -> str:
        return (f"the learner process of policy {self.name} died (exit code {self.process.exitcode}); the run "
                "stopped without a checkpoint, so the last one is intact: continue with --resume")

    def submit(self, drawn: list) -> None:
        self._send("update", _indices_to_wire(drawn))

    def result(self) -> dict[str, float]:
        return self._receive()

    def pull_state(self) -> None:
        """Bring the process's optimizer and generator state into the trainer's agent (its weights
        are shared already), after any round still in flight."""
        while self._pending:
            self._receive()
        self._send("state")
        self.agent.load_optimizer_state_dict(self._receive())

    def close(self) -> None:
        """Stop the process after the round in flight; kill it if it does not answer."""
        try:
            if self.process.is_alive():
                while self._pending:
                    self._receive()
                self._send("stop")
                self._receive()
                self.process.join(5.0)
        except (LearnerDied, RuntimeError, OSError):
            pass
        if self.process.is_alive():
            self.process.kill()
        self.process.join()
        self._conn.close()
