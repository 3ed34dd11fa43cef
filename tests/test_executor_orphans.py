"""A stopped command leaves no worker behind: SIGTERM ends `swrl-rlpd` as Ctrl-C does (its pools
are ended, a trainer saves), and a local pool's workers die with their parent even when it is
SIGKILLed (found when a killed `compare` left three training workers running); and watching for
that does not hang a pool that started replacement workers."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from process_state import alive

ROOT = Path(__file__).resolve().parents[1]


def _wait_for(predicate, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.2)
    return predicate()


def test_pool_workers_die_with_a_killed_parent(tmp_path):
    script = textwrap.dedent(f"""
        import os, sys, time
        sys.path.insert(0, {str(ROOT)!r})
        from swrl_rlpd.executor import open_executor

        def task(_state, item):
            open({str(tmp_path)!r} + f"/worker_{{item}}", "w").write(str(os.getpid()))
            time.sleep(120)

        if __name__ == "__main__":
            with open_executor(None, 2) as executor:
                list(executor.map(task, [0, 1], ordered=False, fresh_process=True))
    """)
    (tmp_path / "parent.py").write_text(script)
    parent = subprocess.Popen([sys.executable, str(tmp_path / "parent.py")], cwd=tmp_path)
    try:
        files = [tmp_path / "worker_0", tmp_path / "worker_1"]
        assert _wait_for(lambda: all(f.exists() and f.read_text() for f in files), 120), "workers did not start"
        workers = [int(f.read_text()) for f in files]
        assert all(alive(pid) for pid in workers)
    finally:
        parent.kill()
        parent.wait()
    assert _wait_for(lambda: not any(alive(pid) for pid in workers), 30), \
        f"workers {[p for p in workers if alive(p)]} outlived their SIGKILLed parent"


def test_a_fresh_process_map_of_unequal_items_ends(tmp_path):
    """compare's training map (one fresh process per run): the worker that finishes first is
    replaced, and closing the pool after the last result must not wait for ever (it did when the
    replacement was killed by PR_SET_PDEATHSIG while holding the task queue's lock)."""
    script = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(ROOT)!r})
        from swrl_rlpd.executor import open_executor

        def task(_state, item):
            time.sleep(item)
            return item

        if __name__ == "__main__":
            with open_executor(None, 2) as executor:
                print(sorted(executor.map(task, [0.5, 3.0], ordered=False, fresh_process=True)))
    """)
    (tmp_path / "parent.py").write_text(script)
    try:
        done = subprocess.run([sys.executable, str(tmp_path / "parent.py")], cwd=tmp_path, capture_output=True,
                              text=True, timeout=90)
    except subprocess.TimeoutExpired as err:
        raise AssertionError(f"the pool did not close after its last result: {err.stderr}") from None
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[0.5, 3.0]"


def test_sigterm_stops_a_command_as_ctrl_c_does(tmp_path):
    # the bench command's handler replaced by one that blocks, so the signal lands mid-command
    script = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(ROOT)!r})
        import swrl_rlpd.bench.cli as bench_cli
        from swrl_rlpd.cli import main

        def blocking(_args):
            open({str(tmp_path)!r} + "/started", "w").write("1")
            time.sleep(120)

        bench_cli._run = blocking
        sys.exit(main(["bench", "controller"]))
    """)
    (tmp_path / "command.py").write_text(script)
    proc = subprocess.Popen([sys.executable, str(tmp_path / "command.py")], stderr=subprocess.PIPE, text=True)
    try:
        assert _wait_for(lambda: (tmp_path / "started").exists(), 120), "the command did not start"
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr  # not -15: the command ended through its own cleanup
    assert "interrupted (stopped by SIGTERM)" in stderr
