"""The collection journal: every finished episode, durable on disk before lerobot writes it.

lerobot 0.4.4 appends all episodes of a session to one open parquet file and writes its footer and
the episode metadata only in `finalize()`: a process killed before that (SIGKILL, power loss, OOM)
leaves the session's data unreadable, and lerobot then cannot open the dataset at all. So the
collector first writes each finished episode to `<dataset>/.journal/episode_<index>.npz` (numeric
arrays only, read back with `allow_pickle=False`; written to a temporary name, flushed, renamed),
then hands it to lerobot; `header.json` (the dataset's features and task, written once at the start)
lets a repair rebuild even when a kill tore lerobot's own `meta/info.json`, which lerobot rewrites
after every episode. After a clean `finalize()` the journal is deleted; a journal that is
still there means the last session did not finish, and `swrl-rlpd dataset repair` rebuilds the
dataset from the episodes lerobot finished plus the journal (datasets/repair.py).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np

JOURNAL = ".journal"
SEED_KEY = "__seed__"
HEADER = "header.json"


def journal_dir(root: str | Path) -> Path:
    return Path(root) / JOURNAL


def has_journal(root: str | Path) -> bool:
    folder = journal_dir(root)
    return folder.is_dir() and any(folder.glob("episode_*.npz"))


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_header(root: str | Path, features: dict, task: str) -> None:
    """The features (as lerobot declares them) and the task of the dataset being collected."""
    folder = journal_dir(root)
    folder.mkdir(parents=True, exist_ok=True)
    _write_atomic(folder / HEADER, json.dumps({"features": features, "task": task}, default=list).encode())


def read_header(root: str | Path) -> dict | None:
    path = journal_dir(root) / HEADER
    return json.loads(path.read_text()) if path.is_file() else None


def write_episode(root: str | Path, index: int, episode: dict[str, np.ndarray], seed: int) -> Path:
    """Make episode `index` (its feature arrays and reset seed) durable."""
    folder = journal_dir(root)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"episode_{index:06d}.npz"
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as f:
        np.savez(f, **{SEED_KEY: np.asarray(seed, dtype=np.int64)}, **episode)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)  # a kill before this leaves only the .tmp, which is never read
    return path


def read_episodes(root: str | Path) -> dict[int, tuple[dict[str, np.ndarray], int]]:
    """episode index -> (feature arrays, seed) for every journaled episode; a file that cannot be
    read is reported by name (it cannot be a half-written one: those never get their final name)."""
    out = {}
    for path in sorted(journal_dir(root).glob("episode_*.npz")):
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError) as err:
            raise ValueError(f"journal file {path} is unreadable ({err}); move it away and repair again") from err
        seed = int(arrays.pop(SEED_KEY))
        out[int(path.stem.split("_")[1])] = (arrays, seed)
    return out


def clear(root: str | Path) -> None:
    shutil.rmtree(journal_dir(root), ignore_errors=True)
