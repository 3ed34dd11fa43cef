"""Run checkpoints: one folder, one atomic unit.

- `model.safetensors` the weights; `config.json` the config;
- `state.pt` optimizer state, step, RNG states (tensors and plain values, read back with
  `weights_only=True`, which unpickles no objects);
- `replay_<name>.safetensors` each replay buffer's filled rows, oldest first (data only: nothing in a
  run folder is ever unpickled, so a planted pickle cannot run); only what was filled is stored;
- `manifest.json`, written last, lists every file with its size: a folder whose files do not match
  it is torn and refused by name. `evaluation_copy` writes a checkpoint without the replay buffers
  and the optimizer states (what results/ ships), with a manifest of its own.

The folder is written next to its final place and renamed over it, so a crash while saving leaves
the previous checkpoint intact (a crash between the two renames leaves it as `<name>.old`, which
loading falls back to). Loading checks the config and every tensor name and shape before anything
is copied into a model, so a checkpoint from another config is refused whole.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any, Iterable

import torch
from safetensors.torch import load_file, save_file
from tensordict import TensorDict

WEIGHTS, CONFIG, STATE, MANIFEST = "model.safetensors", "config.json", "state.pt", "manifest.json"
REPLAY_PREFIX = "replay_"
OPTIMIZER_STATE_KEYS = ("optimizers", "optimizer")  # the trainers' (SwRL, TQC) and BC's, in state.pt


def _jsonable(config: dict) -> dict:
    return json.loads(json.dumps(config, default=str))


def replay_rows(buffer) -> TensorDict | None:
    """A TorchRL buffer's filled rows, oldest first (a full ring buffer is rotated at its write
    cursor), so that extending an empty buffer with them restores the same FIFO order."""
    n = len(buffer)
    if n == 0:
        return None
    rows = buffer.storage[:n]
    if n == buffer.storage.max_size:
        cursor = buffer.write_count % n
        rows = torch.cat([rows[cursor:], rows[:cursor]]) if cursor else rows
    return rows.exclude("index") if "index" in rows.keys() else rows


def save_checkpoint(
    directory: str | Path,
    weights: dict[str, torch.Tensor],
    config: dict,
    state: dict[str, Any],
    replay: dict[str, TensorDict | None] | None = None,
) -> Path:
    """Write `weights`, `config` (JSON-able dict), `state` (tensors, numbers, strings, lists and
    dicts of them) and the `replay` rows (name -> TensorDict or None) to `directory`, replacing an
    older checkpoint there only once all is written."""
    directory = Path(directory)
    tmp = directory.with_name(directory.name + ".tmp")
    old = directory.with_name(directory.name + ".old")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    save_file({k: v.detach().cpu().contiguous() for k, v in weights.items()}, tmp / WEIGHTS)
    (tmp / CONFIG).write_text(json.dumps(_jsonable(config), indent=2, sort_keys=True) + "\n")
    torch.save(state, tmp / STATE)
    for name, rows in (replay or {}).items():
        flat = {} if rows is None else rows.flatten_keys(".").to_dict()
        save_file({k: v.cpu().contiguous() for k, v in flat.items()}, tmp / f"{REPLAY_PREFIX}{name}.safetensors")
    _write_manifest(tmp, sorted(p.name for p in tmp.iterdir()))
    _fsync_tree(tmp)
    shutil.rmtree(old, ignore_errors=True)
    if directory.exists():
        directory.rename(old)
    tmp.rename(directory)
    shutil.rmtree(old, ignore_errors=True)
    return directory


def evaluation_copy(source: str | Path, target: str | Path) -> Path:
    """A copy of the checkpoint `source` without its replay buffers and optimizer states (a few MB
    instead of hundreds: Adam's moments are twice the weights), with a manifest of what it holds,
    so that it loads for evaluation; a run cannot resume from it. This is how checkpoints are
    shipped in results/."""
    source = checkpoint_dir(source)
    check_complete(source)
    target = Path(target)
    if target.exists():
        raise FileExistsError(f"{target} exists: choose a new folder for the evaluation copy")
    target.mkdir(parents=True)
    for name in (WEIGHTS, CONFIG):
        shutil.copy2(source / name, target / name)
    state = torch.load(source / STATE, weights_only=True)
    torch.save({k: v for k, v in state.items() if k not in OPTIMIZER_STATE_KEYS}, target / STATE)
    _write_manifest(target, [CONFIG, WEIGHTS, STATE])
    return target


def _write_manifest(folder: Path, files: list[str]) -> None:
    (folder / MANIFEST).write_text(json.dumps({f: (folder / f).stat().st_size for f in files}, indent=1) + "\n")


def _fsync_tree(folder: Path) -> None:
    """Flush every file and the folder itself, so the rename that follows publishes complete data."""
    for path in folder.iterdir():
        with open(path, "rb") as f:
            os.fsync(f.fileno())
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def checkpoint_dir(directory: str | Path) -> Path:
    """The checkpoint folder to read: `directory`, or `<directory>.old` when a save was cut off
    between its two renames."""
    directory = Path(directory)
    old = directory.with_name(directory.name + ".old")
    if not directory.exists() and (old / MANIFEST).is_file():
        return old
    return directory


def check_complete(directory: Path) -> None:
    """Refuse a torn checkpoint: one without its manifest or whose files differ from it."""
    manifest = directory / MANIFEST
    if not manifest.is_file():
        raise ValueError(
            f"checkpoint {directory} is incomplete or from an older version (no {MANIFEST}): refusing to "
            "load it; train again (a new --out)"
        )
    try:
        listed = json.loads(manifest.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"checkpoint {directory}: {MANIFEST} is corrupt ({err})") from err
    problems = []
    for name, size in listed.items():
        path = directory / name
        if not path.is_file():
            problems.append(f"{name} missing")
        elif path.stat().st_size != size:
            problems.append(f"{name} has {path.stat().st_size} bytes, the manifest says {size}")
    if problems:
        raise ValueError(f"checkpoint {directory} is torn ({'; '.join(problems)}): refusing to load it")


def load_replay(directory: str | Path, name: str) -> TensorDict | None:
    """The replay rows saved under `name` (None when that buffer was empty). Raises ValueError when
    the checkpoint has no such buffer (a torn or foreign checkpoint)."""
    directory = checkpoint_dir(directory)
    path = directory / f"{REPLAY_PREFIX}{name}.safetensors"
    if not path.is_file():
        raise ValueError(f"checkpoint {directory} holds no replay buffer {name!r} ({path.name} missing): refusing to resume without it")
    flat = load_file(path)
    if not flat:
        return None
    n = len(next(iter(flat.values())))
    return TensorDict(flat, batch_size=[n]).unflatten_keys(".")


def refill_replay(buffer, directory: str | Path, name: str) -> None:
    """Put the rows saved under `name` back into an empty `buffer`, oldest first. A resumed run may
    give its buffer more room (a longer run keeps every step), never less than the rows saved: the
    ring would drop the oldest ones without a word."""
    rows = load_replay(directory, name)
    if rows is None:
        return
    if len(rows) > buffer.storage.max_size:
        raise ValueError(
            f"checkpoint {checkpoint_dir(directory)} holds {len(rows)} {name!r} replay rows, more than the "
            f"buffer's {buffer.storage.max_size}: resume with --buffer-size {len(rows)} or more"
        )
    buffer.extend(rows)


# fields added to the configs after checkpoints were made with them, and the value every run had
# before (an older checkpoint matches a run that leaves them there)
ADDED_FIELDS = {"action_repeat": 1}


def config_differences(saved: dict, current: dict, ignore: Iterable[str] = ()) -> list[str]:
    """'field: saved -> current' for every differing field (nested dicts as 'a.b'). A field the
    saved config lacks matches at None (a run flag left to the preset) or at its ADDED_FIELDS value."""
    ignore = set(ignore)
    saved, current = _jsonable(saved), _jsonable(current)
    out: list[str] = []

    def walk(a: dict, b: dict, prefix: str) -> None:
        for key in sorted(set(a) | set(b)):
            name = prefix + key
            if name in ignore:
                continue
            x, y = a.get(key, "<absent>"), b.get(key, "<absent>")
            if x == "<absent>" and (y is None or (key in ADDED_FIELDS and y == ADDED_FIELDS[key])):
                continue  # a field added after the checkpoint, left where every older run had it
            if isinstance(x, dict) and isinstance(y, dict):
                walk(x, y, name + ".")
            elif x != y:
                out.append(f"{name}: {x} -> {y}")

    walk(saved, current, "")
    return out


def load_checkpoint(
    directory: str | Path,
    config: dict,
    expected: dict[str, torch.Tensor],
    ignore: Iterable[str] = (),
) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Read a checkpoint made with the same `config` (fields in `ignore` may differ) whose weights
    have exactly the names and shapes of `expected`; returns (weights, state). Raises ValueError
    naming what differs, FileNotFoundError when there is no checkpoint."""
    directory = checkpoint_dir(directory)
    if not (directory / WEIGHTS).is_file():
        raise FileNotFoundError(f"no checkpoint in {directory} (expected {WEIGHTS}, {CONFIG}, {STATE})")
    check_complete(directory)
    saved = json.loads((directory / CONFIG).read_text())
    diffs = config_differences(saved, config, ignore)
    if diffs:
        raise ValueError(
            f"checkpoint {directory} comes from another config, refusing to load it: {'; '.join(diffs)}. "
            "Use the saved config (config.json) or start a new run with another --out."
        )
    weights = load_file(directory / WEIGHTS)
    missing = sorted(set(expected) - set(weights))
    unexpected = sorted(set(weights) - set(expected))
    shapes = [
        f"{k}: {tuple(weights[k].shape)} vs {tuple(v.shape)}"
        for k, v in expected.items()
        if k in weights and weights[k].shape != v.shape
    ]
    if missing or unexpected or shapes:
        raise ValueError(
            f"checkpoint {directory} does not fit this model: missing {missing}, unexpected {unexpected}, "
            f"shape mismatches {shapes}"
        )
    state = torch.load(directory / STATE, weights_only=True)
    return weights, state
