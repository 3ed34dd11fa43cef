"""Run checkpoints: weights as safetensors, the config as JSON, the rest (optimizer state, step,
RNG states) with `torch.save`, read back with `weights_only=True`.

A checkpoint folder is written next to its final place and renamed over it, so a crash while saving
leaves the previous checkpoint intact. Loading checks the config and every tensor name and shape
before anything is copied into a model, so a checkpoint from another config is refused whole.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any, Iterable

import torch
from safetensors.torch import load_file, save_file

WEIGHTS, CONFIG, STATE = "model.safetensors", "config.json", "state.pt"


def _jsonable(config: dict) -> dict:
    return json.loads(json.dumps(config, default=str))


def save_checkpoint(directory: str | Path, weights: dict[str, torch.Tensor], config: dict, state: dict[str, Any]) -> Path:
    """Write `weights`, `config` (JSON-able dict) and `state` (tensors, numbers, strings, lists and
    dicts of them) to `directory`, replacing an older checkpoint there only once all is written."""
    directory = Path(directory)
    tmp = directory.with_name(directory.name + ".tmp")
    old = directory.with_name(directory.name + ".old")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    save_file({k: v.detach().cpu().contiguous() for k, v in weights.items()}, tmp / WEIGHTS)
    (tmp / CONFIG).write_text(json.dumps(_jsonable(config), indent=2, sort_keys=True) + "\n")
    torch.save(state, tmp / STATE)
    shutil.rmtree(old, ignore_errors=True)
    if directory.exists():
        directory.rename(old)
    tmp.rename(directory)
    shutil.rmtree(old, ignore_errors=True)
    return directory


def config_differences(saved: dict, current: dict, ignore: Iterable[str] = ()) -> list[str]:
    """'field: saved -> current' for every differing field (nested dicts as 'a.b')."""
    ignore = set(ignore)
    saved, current = _jsonable(saved), _jsonable(current)
    out: list[str] = []

    def walk(a: dict, b: dict, prefix: str) -> None:
        for key in sorted(set(a) | set(b)):
            name = prefix + key
            if name in ignore:
                continue
            x, y = a.get(key, "<absent>"), b.get(key, "<absent>")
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
    directory = Path(directory)
    if not (directory / WEIGHTS).is_file():
        raise FileNotFoundError(f"no checkpoint in {directory} (expected {WEIGHTS}, {CONFIG}, {STATE})")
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
