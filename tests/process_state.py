"""Whether a process still runs, for the tests that kill a parent and check its children (Linux)."""

from __future__ import annotations


def alive(pid: int) -> bool:
    """False once `pid` has exited, a zombie included (its reaper, init after the kill, may lag)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[1][0] != "Z"
    except FileNotFoundError:
        return False
