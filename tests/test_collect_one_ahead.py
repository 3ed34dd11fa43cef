"""The collector's look-ahead, in a thread and in a forked process: episodes come in order, errors
reach the writer, the producer runs at most one episode ahead of the writer, and leaving the loop
stops it."""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from process_state import alive
from swrl_rlpd.collect.collector import _one_ahead
from swrl_rlpd.collect.look_ahead import OneAheadProcess, OneAheadThread
from swrl_rlpd.executor import LocalExecutor

FORMS = [OneAheadThread, OneAheadProcess]


@pytest.mark.parametrize("form", FORMS)
def test_order_and_at_most_one_ahead(form):
    started = mp.get_context("fork").Value("i", -1)  # shared with a forked producer

    def source():
        for i in range(6):
            started.value = i
            yield i

    taken = []
    with form(source()) as ahead:
        for item in ahead:
            time.sleep(0.05)  # the writer is slow: the producer must not run further ahead
            assert started.value <= item + 1
            taken.append(item)
    assert taken == list(range(6))


@pytest.mark.parametrize("form", FORMS)
def test_an_error_in_the_source_reaches_the_writer(form):
    def source():
        yield 0
        raise RuntimeError("worker died")

    with pytest.raises(RuntimeError, match="worker died"), form(source()) as ahead:
        list(ahead)


def test_leaving_early_stops_the_thread_and_closes_the_source():
    closed = threading.Event()

    def source():
        try:
            for i in range(1_000):
                yield i
        finally:
            closed.set()

    with OneAheadThread(source()) as ahead:
        for item in ahead:
            if item == 2:
                break
    assert closed.wait(5.0)
    assert not ahead._thread.is_alive()


def test_leaving_early_or_a_dead_child_stops_the_process():
    def endless():
        i = 0
        while True:
            yield i
            i += 1

    with OneAheadProcess(endless()) as ahead:
        for item in ahead:
            if item == 2:
                break
    assert not ahead._process.is_alive()

    def dies():
        yield 0
        os._exit(3)  # the child vanishes without a word, as a crash would

    with pytest.raises(RuntimeError, match="episode process stopped unexpectedly \\(exit code 3\\)"):
        with OneAheadProcess(dies()) as ahead:
            list(ahead)


def test_the_child_ignores_sigint_and_sigterm_the_writer_decides():
    def source():
        for i in range(3):
            if i == 1:  # as Ctrl-C or a scheduler's SIGTERM reaches the whole process group
                os.kill(os.getpid(), signal.SIGINT)
                os.kill(os.getpid(), signal.SIGTERM)
            yield i

    with OneAheadProcess(source()) as ahead:
        assert list(ahead) == [0, 1, 2]


def test_the_child_exits_when_the_writer_is_killed(tmp_path):
    """SIGKILL of the collector (no cleanup runs) must not leave its look-ahead child behind."""
    script = tmp_path / "writer.py"
    script.write_text(
        "import sys, time\n"
        "from swrl_rlpd.collect.look_ahead import OneAheadProcess\n"
        "def endless():\n"
        "    i = 0\n"
        "    while True:\n"
        "        yield i\n"
        "        i += 1\n"
        "ahead = OneAheadProcess(endless()).__enter__()\n"
        "print(ahead._process.pid, flush=True)\n"
        "time.sleep(60)\n"  # holds the first episode without taking it
    )
    writer = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    child = int(writer.stdout.readline())
    writer.kill()
    writer.wait()
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and alive(child):
        time.sleep(0.1)
    assert not alive(child)


def test_the_collector_runs_one_local_worker_ahead_in_a_process():
    assert _one_ahead(LocalExecutor(1), 1) is OneAheadProcess
    assert _one_ahead(LocalExecutor(2), 2) is OneAheadThread
