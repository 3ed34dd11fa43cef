"""The collector's look-ahead: episodes come in order, errors reach the writer, the producer runs at
most one episode ahead of the writer, and leaving the loop stops it and closes the source."""

from __future__ import annotations

import threading
import time

import pytest

from swrl_rlpd.collect.collector import _OneAhead


def test_order_and_at_most_one_ahead():
    started = []

    def source():
        for i in range(6):
            started.append(i)
            yield i

    taken = []
    with _OneAhead(source()) as ahead:
        for item in ahead:
            time.sleep(0.05)  # the writer is slow: the producer must not run further ahead
            assert max(started) <= item + 1
            taken.append(item)
    assert taken == list(range(6))


def test_an_error_in_the_source_reaches_the_writer():
    def source():
        yield 0
        raise RuntimeError("worker died")

    with pytest.raises(RuntimeError, match="worker died"), _OneAhead(source()) as ahead:
        list(ahead)


def test_leaving_early_stops_the_producer_and_closes_the_source():
    closed = threading.Event()

    def source():
        try:
            for i in range(1_000):
                yield i
        finally:
            closed.set()

    with _OneAhead(source()) as ahead:
        for item in ahead:
            if item == 2:
                break
    assert closed.wait(5.0)
    assert not ahead._thread.is_alive()
