"""Stopping long jobs cleanly: SIGTERM is treated as Ctrl-C, and a save in progress is not cut off.

- `terminate_as_interrupt()`: inside it, SIGTERM raises KeyboardInterrupt as SIGINT does, so a
  trainer's `finally` writes its checkpoint whichever way it was stopped (a batch scheduler or
  `kill` sends SIGTERM).
- `signals_deferred(reraise=True)`: inside it, SIGINT and SIGTERM are held back until the block
  ends (then the first one is raised as KeyboardInterrupt, unless `reraise` is False), so a
  repeated signal cannot tear a checkpoint or a dataset that is being finalized.
Both only act in the main thread (Python delivers signals there alone).
"""

from __future__ import annotations

import contextlib
import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _raise_interrupt(signum, _frame):
    raise KeyboardInterrupt(f"stopped by {signal.Signals(signum).name}")


@contextlib.contextmanager
def terminate_as_interrupt():
    if not _in_main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def signals_deferred(reraise: bool = True):
    if not _in_main_thread():
        yield
        return
    pending: list[int] = []
    previous = {s: signal.signal(s, lambda signum, _frame: pending.append(signum)) for s in SIGNALS}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    if pending and reraise:
        _raise_interrupt(pending[0], None)
