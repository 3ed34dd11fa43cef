"""Taking a collection's episodes one ahead of the writer, so the next episode runs while the last
one is written.

Both forms keep the order, hand over whole episodes only, and let the producer run at most one
episode ahead: it starts episode k+1 when the writer takes episode k, so no finished episode waits
unwritten behind another (a signal during a write still keeps every finished episode). `taken`
counts the episodes handed over and `last_taken` is the newest, recorded before the producer is
told to go on: a writer stopped between a hand-over and its write still has the episode. Leaving
the `with` block stops the producer after (thread) or during (process) the episode it is in.

- `OneAheadThread`: iterates the source in a thread. For sources whose work happens elsewhere
  (worker processes, Ray tasks): the thread only waits for their results.
- `OneAheadProcess`: iterates the source in a forked child process. For sources that run the
  episodes in this process (the local executor with one worker): in a thread, the env's and the
  writer's Python share the GIL, and `bench dataset` measured no gain over one after the other.
  The child inherits the source as it is (its env already built), ignores SIGINT and SIGTERM (the
  writer's signal guard decides when to stop) and is killed when the writer leaves.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import queue
import signal
import threading

# how long an exiting collection waits for the look-ahead thread to finish its episode (a whole
# episode takes well under a second; a remote one that hangs is left to its daemon thread)
_JOIN_S = 10.0


class OneAheadThread:
    """`with OneAheadThread(episodes) as ahead: for episode in ahead: ...` (see the module doc)."""

    def __init__(self, episodes):
        self._slot: queue.Queue = queue.Queue(maxsize=1)
        self._taken = threading.Semaphore(0)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._fill, args=(episodes,), name="collect-ahead", daemon=True)
        self.taken, self.last_taken = 0, None
        self._thread.start()

    def _hand_over(self, item) -> bool:
        """Put `item` in the slot and wait until the writer takes it (False: the writer stopped)."""
        self._slot.put(item)  # never blocks: the writer took the last one
        while not self._taken.acquire(timeout=0.1):
            if self._stop.is_set():
                return False
        return True

    def _fill(self, episodes) -> None:
        with contextlib.closing(episodes):
            try:
                for episode in episodes:
                    if not self._hand_over(("episode", episode)):
                        return
                self._hand_over(("end", None))
            except BaseException as err:  # handed to the writer, which stops the collection
                self._hand_over(("error", err))

    def __iter__(self):
        while True:
            kind, value = self._slot.get()
            if kind == "episode":
                self.taken, self.last_taken = self.taken + 1, value
            self._taken.release()  # the next episode starts now, while this one is written
            if kind == "end":
                return
            if kind == "error":
                raise value
            yield value

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(timeout=_JOIN_S)


def _produce(episodes, conn, writer_end) -> None:
    """The child's loop: send an episode, wait until the writer takes it, run the next."""
    # fork copied the writer's end of the pipe too; holding it would keep this child from ever
    # seeing the writer go (no EOF, no broken pipe) and leave it orphaned after a SIGKILL
    writer_end.close()
    # a signal to the whole process group (Ctrl-C, a scheduler's SIGTERM) is the writer's to act on:
    # it finalizes the finished episodes and then kills this child
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        for episode in episodes:
            conn.send(("episode", episode))
            conn.recv()  # EOFError once the writer has gone: nothing to do but stop
        conn.send(("end", None))
    except (EOFError, BrokenPipeError):
        return
    except BaseException as err:  # noqa: BLE001 - every failure is the writer's to report
        try:
            conn.send(("error", err))
        except Exception:  # noqa: BLE001 - an exception that does not pickle goes as its text
            conn.send(("error", RuntimeError(f"{type(err).__name__}: {err}")))


class OneAheadProcess:
    """`with OneAheadProcess(episodes) as ahead: for episode in ahead: ...` (see the module doc)."""

    def __init__(self, episodes):
        context = mp.get_context("fork")  # the child takes the built env and policy as they are
        self._conn, child = context.Pipe()
        self._process = context.Process(target=_produce, args=(episodes, child, self._conn), name="collect-ahead",
                                        daemon=True)
        self.taken, self.last_taken = 0, None
        self._process.start()
        child.close()

    def __iter__(self):
        while True:
            try:
                kind, value = self._conn.recv()
            except EOFError:
                self._process.join(timeout=_JOIN_S)
                raise RuntimeError(
                    f"the collection's episode process stopped unexpectedly (exit code {self._process.exitcode})"
                ) from None
            if kind == "end":
                return
            if kind == "error":
                raise value
            self.taken, self.last_taken = self.taken + 1, value
            with contextlib.suppress(BrokenPipeError):  # a dead child shows at the next recv
                self._conn.send("taken")  # the next episode starts now, while this one is written
            yield value

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._conn.close()
        if self._process.is_alive():
            self._process.kill()  # drops the episode in flight (the child ignores SIGTERM)
        self._process.join(timeout=_JOIN_S)
