"""Where independent work items run: local worker processes (the default) or a Ray cluster.

`open_executor(BackendConfig, workers)` gives an executor with one method,
`map(task, items, setup=..., setup_args=..., ordered=..., fresh_process=..., resources=...)`:
every item is run as `task(state, item)` in a worker whose `state = setup(*setup_args)` was built
once per worker process (an env and a policy, say), and the results come back to the caller as
they finish (`ordered=False`) or in item order (`ordered=True`). Closing the iterator early
(an exception, a signal in the caller) drops the items still in flight.

- `local` (default): W spawned processes (`multiprocessing`), or the caller's own process when W is
  1. Nothing to start, and Ray is never imported.
- `ray`: each item is a Ray task asking for `resources(item)` (default 1 CPU); Ray places it on a
  node, reuses worker processes (the state is cached per process), and reruns a task whose
  worker died (`max_retries`). `address` is `auto` (the cluster this node belongs to) or
  `HOST:PORT` of a head node; without one, a local Ray instance is started and shut down again.

Tasks, setups and items must be picklable (module-level functions and classes): they cross
process boundaries on both backends.
"""

from __future__ import annotations

import collections
import contextlib
import dataclasses
import functools
import multiprocessing as mp
import os
import secrets
import signal
import tempfile
import threading
import time
from pathlib import Path
from collections.abc import Callable, Iterable, Iterator
from typing import Any

BACKENDS = ("local", "ray")
ORPHAN_CHECK_S = 0.5  # how often a pool worker checks that its parent lives
RAY_INSTALL = "pip install 'ray>=2.9,<3'  (in the project's test extra: pip install -e '.[test]')"


@dataclasses.dataclass
class BackendConfig:
    backend: str = dataclasses.field(
        default="local",
        metadata={"help": "'local' (--workers processes on this machine) or 'ray' (each item a Ray task asking "
                  "for its CPUs/GPU; the cluster decides how many run at once)"},
    )
    address: str = dataclasses.field(
        default="",
        metadata={"help": "Ray only: 'auto' (the cluster this node is part of) or HOST:PORT of the head; "
                  "empty starts a local Ray instance for this command"},
    )
    max_retries: int = dataclasses.field(
        default=3, metadata={"help": "Ray only: times a task is rerun when its worker process dies"}
    )

    def __post_init__(self):
        if self.backend not in BACKENDS:
            raise ValueError(f"--backend {self.backend!r}: choose one of {', '.join(BACKENDS)}")
        if self.address and self.backend != "ray":
            raise ValueError(f"--address {self.address!r} needs --backend ray")
        if self.max_retries < 0:
            raise ValueError(f"--max-retries must be >= 0, got {self.max_retries}")


# --- per-process state ---------------------------------------------------------------------------
# A worker process builds its setup once and reuses it for every item (local: in the pool
# initializer; Ray: on the first task of a setup in that process).
_state: dict[str, Any] = {}
_in_ray_task = False  # set in a Ray worker by its first task


def in_worker() -> bool:
    """Whether this process is one of an executor's workers: a local pool's (daemonic, so it may
    not have children of its own) or a Ray worker (whose gRPC threads make a fork unsafe)."""
    return mp.current_process().daemon or _in_ray_task


def _die_with(parent_pid: int) -> None:
    """SIGTERM this worker when its parent dies, SIGKILL included: a daemon thread watches for the
    worker being re-parented. Otherwise an orphaned worker would go on training into a run folder
    that a resumed command writes too, or wait forever on its task queue. A trainer takes the
    SIGTERM as Ctrl-C and saves. Not Linux's PR_SET_PDEATHSIG: it fires when the *thread* that
    started the worker ends, and a pool starts its replacement workers (maxtasksperchild) from a
    handler thread that ends in terminate(); a replacement killed then while it waits on the task
    queue holds the queue's lock, and terminate() waited on that lock for ever."""

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(ORPHAN_CHECK_S)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def _init_local_worker(parent_pid: int, setup: Callable | None, setup_args: tuple) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the caller decides when to stop, then ends the pool
    _die_with(parent_pid)
    _state["value"] = setup(*setup_args) if setup else None


def _run_local(task: Callable, item):
    return task(_state["value"], item)


def _run_ray(bundle: tuple, item):
    """One Ray task; `bundle` = (setup, setup_args, task), put in the object store once per map."""
    global _in_ray_task
    _in_ray_task = True
    setup, setup_args, task = bundle
    key = (setup, setup_args)
    if _state.get("key") != key:  # a new setup (e.g. the next method evaluated): the old one goes
        _state.clear()
        _state.update(key=key, value=setup(*setup_args) if setup else None)
    return task(_state["value"], item)


class LocalExecutor:
    """W spawned worker processes, or the caller's process when W is 1."""

    backend = "local"

    def __init__(self, workers: int):
        if workers < 1:
            raise ValueError(f"--workers must be >= 1, got {workers}")
        self.workers = workers

    def map(self, task: Callable, items: Iterable, setup: Callable | None = None, setup_args: tuple = (),
            ordered: bool = True, fresh_process: bool = False, resources: Callable | None = None) -> Iterator:
        """`resources` is Ray's business; here every worker takes one item at a time."""
        items = list(items)
        if self.workers == 1:
            state = setup(*setup_args) if setup else None
            return (task(state, item) for item in items)
        return self._pool_map(task, items, setup, setup_args, ordered, fresh_process)

    def _pool_map(self, task, items, setup, setup_args, ordered, fresh_process) -> Iterator:
        # spawn: every worker builds its own MuJoCo env and torch state instead of inheriting ours
        pool = mp.get_context("spawn").Pool(
            min(self.workers, len(items)), initializer=_init_local_worker, initargs=(os.getpid(), setup, setup_args),
            maxtasksperchild=1 if fresh_process else None,
        )
        try:
            run = functools.partial(_run_local, task)
            yield from (pool.imap if ordered else pool.imap_unordered)(run, items)
        finally:
            pool.terminate()  # SIGTERM: what is still running stops (a trainer saves its checkpoint)
            pool.join()

    def close(self) -> None:
        """Nothing is held between maps."""


class RayExecutor:
    """Items as Ray tasks; at most twice the cluster's CPUs in flight, so results do not pile up
    in the object store faster than the caller takes them."""

    backend = "ray"

    def __init__(self, address: str, max_retries: int):
        try:
            import ray
        except ImportError as err:
            raise ImportError(f"--backend ray needs Ray: {RAY_INSTALL}") from err
        self.ray = ray
        self.max_retries = max_retries
        self.started = not ray.is_initialized()
        if self.started:
            try:
                if address:
                    ray.init(address=address, include_dashboard=False, configure_logging=False)
                else:
                    init_local_ray()
            except ConnectionError as err:
                raise ConnectionError(
                    f"--address {address}: no Ray cluster there ({err}); start one with `ray start --head` "
                    "on the head node, or leave --address out to start a local Ray instance"
                ) from err
        self.window = max(2 * int(ray.cluster_resources().get("CPU", 1)), 1)

    def map(self, task: Callable, items: Iterable, setup: Callable | None = None, setup_args: tuple = (),
            ordered: bool = True, fresh_process: bool = False, resources: Callable | None = None) -> Iterator:
        """`resources(item)` -> Ray resource options (`num_cpus`, `num_gpus`); default 1 CPU."""
        # max_calls=1: a new worker process per task (a training run's torch state starts clean)
        calls = {"max_calls": 1} if fresh_process else {}
        remote = self.ray.remote(max_retries=self.max_retries, **calls)(_run_ray)
        return self._stream(remote, task, list(items), setup, setup_args, ordered, resources)

    def _stream(self, remote, task, items, setup, setup_args, ordered, resources) -> Iterator:
        ray = self.ray
        bundle = ray.put((setup, setup_args, task))  # Ray hands the worker the value, not the ref
        pending: collections.deque = collections.deque()

        def submit(item):
            options = resources(item) if resources else {"num_cpus": 1}
            pending.append(remote.options(**options).remote(bundle, item))

        queue = iter(items)
        try:
            for item in queue:
                submit(item)
                if len(pending) >= self.window:
                    break
            while pending:
                if ordered:
                    ref = pending.popleft()
                else:
                    ready, _ = ray.wait(list(pending), num_returns=1)
                    ref = ready[0]
                    pending.remove(ref)
                result = ray.get(ref)
                next_item = next(queue, _DONE)
                if next_item is not _DONE:
                    submit(next_item)
                yield result
        finally:
            for ref in pending:  # KeyboardInterrupt in the running ones: a trainer saves, an episode is dropped
                ray.cancel(ref)

    def close(self) -> None:
        if self.started:
            self.ray.shutdown()


_DONE = object()


def init_local_ray(**options) -> None:
    """Start a Ray instance of our own on this machine. `address="local"`: `ray.init()` without an
    address joins the cluster last named in /tmp/ray/ray_current_cluster, which a stopped (or killed)
    `ray start` leaves behind, and then waits on a GCS that is gone."""
    import ray

    _token_for_a_local_instance()
    ray.init(address="local", include_dashboard=False, configure_logging=False, **options)


def _token_for_a_local_instance() -> None:
    """Ray >= 2.61 starts no instance, not even a local one, without an authentication token. A
    local instance of our own gets a fresh token in a file only this user can read, unless the user
    has a token or turned authentication off; older Ray ignores the variable."""
    if os.environ.get("RAY_AUTH_MODE") == "disabled" or os.environ.get("RAY_AUTH_TOKEN") or \
            os.environ.get("RAY_AUTH_TOKEN_PATH") or (Path.home() / ".ray" / "auth_token").exists():
        return
    fd, path = tempfile.mkstemp(prefix="swrl_rlpd_ray_token_")  # mode 0600
    with os.fdopen(fd, "w") as f:
        f.write(secrets.token_hex(32))
    os.environ["RAY_AUTH_TOKEN_PATH"] = path  # the instance's raylet and workers inherit it


@contextlib.contextmanager
def open_executor(config: BackendConfig | None, workers: int = 1) -> Iterator[LocalExecutor | RayExecutor]:
    """The executor `config` names, shut down on exit (a Ray instance only when it started one)."""
    config = config or BackendConfig()
    executor = LocalExecutor(workers) if config.backend == "local" else RayExecutor(config.address, config.max_retries)
    try:
        yield executor
    finally:
        executor.close()
