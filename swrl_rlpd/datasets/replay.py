"""TorchRL replay buffers for the learners and the RLPD-style mixed sampler.

- `online_buffer(capacity)`: a `TensorDictReplayBuffer` over `LazyTensorStorage` (RAM, or the
  device), or `LazyMemmapStorage` (a file on disk) above `memmap_above` transitions.
- `load_lerobot_transitions(root, ...)`: one LeRobot dataset written by the collector as a
  TensorDict of transitions with the keys of datasets/schema.py; its features are checked against
  the env's spaces first.
- `offline_buffer(roots, ...)`: those transitions, from one or more datasets, in one buffer.
- `MixedReplay`: every batch holds exactly round(ratio * B) offline and B - that online transitions.

Windows are stored stacked ([HISTORY, FRAME_SIZE] per transition, for `observation` and
`next.observation`) rather than rebuilt at sample time with a `SliceSampler`: a transition then
costs 2 x 10 x 27 x 4 B = 2.2 kB (22 MB for the ~1e4-step demonstration sets, 2.2 GB for a 1e6
online buffer, which goes to a memmap), and sampling stays one index gather. A `SliceSampler`
would save that memory but returns short slices at episode starts (or drops those steps), where
the env left-pads the window with frame 0, and it costs a gather of B x 10 rows per batch.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Iterable

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import LazyMemmapStorage, LazyTensorStorage, TensorDictReplayBuffer

from swrl_rlpd.datasets import schema
from swrl_rlpd.envs.observation import FRAME_HIGH, FRAME_LOW, FRAME_SIZE, HISTORY

EPISODE_INDEX = "episode_index"  # LeRobot's own column; kept so splits can go by episode


def online_buffer(
    capacity: int,
    memmap_above: int = 200_000,
    scratch_dir: str | Path | None = None,
    device: str | torch.device = "cpu",
) -> TensorDictReplayBuffer:
    """An empty buffer; memory is allocated on the first `extend` from the first transition's
    shapes. Above `memmap_above` transitions the storage is a memmap in `scratch_dir`."""
    if capacity < 1:
        raise ValueError(f"replay capacity must be >= 1, got {capacity}")
    if capacity > memmap_above:
        if scratch_dir is not None:
            # files an earlier process of this run left: stale, since a resumed run refills its
            # buffer from the checkpoint, and torchrl refuses to create a memmap over them
            shutil.rmtree(scratch_dir, ignore_errors=True)
        storage = LazyMemmapStorage(capacity, scratch_dir=scratch_dir, device=device)
    else:
        storage = LazyTensorStorage(capacity, device=device)
    return TensorDictReplayBuffer(storage=storage)


def expected_features(
    observation_space: gym.spaces.Box, action_space: gym.spaces.Dict
) -> dict[str, tuple[str, tuple[int, ...]]]:
    """The (dtype, shape) of every LeRobot feature the learners read, for an env with these spaces."""
    frame = (int(observation_space.shape[-1]),)
    scalar_f, scalar_b = ("float32", (1,)), ("bool", (1,))
    return {
        schema.OBS_STATE: ("float32", frame),
        schema.NEXT_OBS_STATE: ("float32", frame),
        schema.ACTION_FORCE: ("int64", (1,)),
        schema.ACTION_REDUNDANT: ("float32", tuple(action_space["redundant"].shape)),
        schema.REWARD: scalar_f,
        schema.REWARD_SK: scalar_f,
        schema.REWARD_SR: scalar_f,
        schema.DONE: scalar_b,
        schema.TERMINATED: scalar_b,
        schema.TRUNCATED: scalar_b,
    }


def check_features(features: dict[str, dict], expected: dict[str, tuple[str, tuple[int, ...]]], where: str) -> None:
    """Raise ValueError naming every expected key that is missing or has another dtype or shape."""
    problems = []
    for key, (dtype, shape) in expected.items():
        if key not in features:
            problems.append(f"{key}: missing (env wants {dtype} {shape})")
            continue
        got = (features[key]["dtype"], tuple(features[key]["shape"]))
        if got != (dtype, shape):
            problems.append(f"{key}: dataset has {got[0]} {got[1]}, env wants {dtype} {shape}")
    if problems:
        raise ValueError(
            f"{where} does not match the env's spaces; mismatched keys: {', '.join(problems)}. "
            "Record the dataset with this env (same object, same n_redundant) or pick the matching env."
        )


def dataset_spaces(root: str | Path, n_force: int) -> tuple[gym.spaces.Box, gym.spaces.Dict]:
    """The env spaces a dataset was recorded for, from its metadata (for tools that run without an
    env, such as BC): the [HISTORY, frame] window and Dict(force=Discrete(n_force), redundant=Box)."""
    features = _open(root).meta.features
    check_features(features, {schema.OBS_STATE: ("float32", (FRAME_SIZE,))}, f"dataset {root}")
    if schema.ACTION_REDUNDANT not in features:
        raise ValueError(f"dataset {root} has no {schema.ACTION_REDUNDANT} feature")
    n_redundant = int(features[schema.ACTION_REDUNDANT]["shape"][0])
    obs = gym.spaces.Box(np.tile(FRAME_LOW, (HISTORY, 1)), np.tile(FRAME_HIGH, (HISTORY, 1)), dtype=np.float32)
    action = gym.spaces.Dict(
        force=gym.spaces.Discrete(n_force), redundant=gym.spaces.Box(-1.0, 1.0, (n_redundant,), dtype=np.float32)
    )
    return obs, action


def _open(root: str | Path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = Path(root)
    if not (root / "meta" / "info.json").is_file():
        raise FileNotFoundError(f"{root} is not a LeRobot dataset (no meta/info.json); record one with `swrl-rlpd collect`")
    return LeRobotDataset(root.name, root=root)


def episode_windows(frames: np.ndarray, frame_index: np.ndarray) -> np.ndarray:
    """[N, HISTORY, F] windows ending at each frame, within its episode, left-padded with the
    episode's frame 0 (as envs/observation.window_from_frames does)."""
    offsets = np.arange(-HISTORY + 1, 1)
    back = np.maximum(frame_index[:, None] + offsets, 0) - frame_index[:, None]
    return frames[np.arange(len(frames))[:, None] + back]


def load_lerobot_transitions(
    root: str | Path,
    observation_space: gym.spaces.Box,
    action_space: gym.spaces.Dict,
) -> TensorDict:
    """All transitions of the LeRobot dataset at `root` as a TensorDict [N] (schema.py keys, plus
    `episode_index`), after checking its features against the env's spaces."""
    dataset = _open(root)
    check_features(dataset.meta.features, expected_features(observation_space, action_space), f"dataset {root}")
    n_force = int(action_space["force"].n)
    cols = dataset.hf_dataset.with_format("numpy")[:]
    order = np.argsort(cols["index"], kind="stable")
    cols = {k: v[order] for k, v in cols.items()}
    frame_index, episode = cols["frame_index"], cols[EPISODE_INDEX]
    starts = frame_index == 0
    if not np.array_equal(np.flatnonzero(starts), np.unique(episode, return_index=True)[1]):
        raise ValueError(f"dataset {root}: episodes are not stored as consecutive frames starting at frame_index 0")
    force = cols[schema.ACTION_FORCE].reshape(-1)
    if force.size and (force.min() < 0 or force.max() >= n_force):
        raise ValueError(f"dataset {root}: {schema.ACTION_FORCE} outside [0, {n_force}) (the env has {n_force} force choices)")

    for key in (schema.OBS_STATE, schema.NEXT_OBS_STATE, schema.ACTION_REDUNDANT, schema.REWARD,
                schema.REWARD_SK, schema.REWARD_SR):
        values = cols[key].reshape(len(force), -1)
        bad = np.flatnonzero(~np.isfinite(values).all(axis=1))
        if bad.size:
            first = bad[0]
            raise ValueError(
                f"dataset {root}: {key} is not finite (NaN or inf) in {bad.size} frame(s), first at episode "
                f"{int(episode[first])} frame {int(frame_index[first])}; repair or drop those episodes "
                "before training on it"
            )
    obs = episode_windows(cols[schema.OBS_STATE], frame_index)
    next_obs = np.concatenate([obs[:, 1:], cols[schema.NEXT_OBS_STATE][:, None]], axis=1)
    n = len(force)

    def col(key: str, dtype) -> torch.Tensor:
        return torch.as_tensor(cols[key].reshape(n, -1).astype(dtype))

    return TensorDict(
        {
            schema.TD_OBS: torch.as_tensor(obs),
            schema.TD_ACTION_FORCE: torch.as_tensor(force.astype(np.int64)),
            schema.TD_ACTION_REDUNDANT: col(schema.ACTION_REDUNDANT, np.float32),
            EPISODE_INDEX: torch.as_tensor(episode.astype(np.int64)),
            "next": {
                schema.TD_OBS: torch.as_tensor(next_obs),
                schema.TD_REWARD: col(schema.REWARD, np.float32),
                schema.TD_REWARD_SK: col(schema.REWARD_SK, np.float32),
                schema.TD_REWARD_SR: col(schema.REWARD_SR, np.float32),
                schema.TD_OBJECT_JOINT_VEL: col(schema.OBJECT_JOINT_VEL, np.float32),
                schema.TD_TERMINATED: col(schema.TERMINATED, bool),
                schema.TD_TRUNCATED: col(schema.TRUNCATED, bool),
                schema.TD_DONE: col(schema.DONE, bool),
            },
        },
        batch_size=[n],
    )


def load_many(roots: Iterable[str | Path], observation_space: gym.spaces.Box, action_space: gym.spaces.Dict) -> TensorDict:
    """Transitions of several datasets, concatenated; episode indices are renumbered to stay unique."""
    parts, next_episode = [], 0
    for root in roots:
        td = load_lerobot_transitions(root, observation_space, action_space)
        td[EPISODE_INDEX] = td[EPISODE_INDEX] + next_episode
        next_episode = int(td[EPISODE_INDEX].max()) + 1 if len(td) else next_episode
        parts.append(td)
    if not parts:
        raise ValueError("no dataset given: pass at least one LeRobot dataset folder")
    return torch.cat(parts)


def offline_buffer(
    roots: Iterable[str | Path], observation_space: gym.spaces.Box, action_space: gym.spaces.Dict
) -> TensorDictReplayBuffer:
    """A buffer holding every transition of the given LeRobot datasets."""
    data = load_many(roots, observation_space, action_space)
    if len(data) == 0:
        raise ValueError("the offline datasets hold no transitions")
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(len(data)))
    buffer.extend(data)
    return buffer


class MixedReplay:
    """RLPD symmetric sampling: `sample(B)` returns round(ratio * B) offline transitions followed by
    B - round(ratio * B) online ones, drawn uniformly with replacement within each buffer, each row
    flagged in `schema.TD_OFFLINE`. ratio 0 samples the online buffer only (no offline buffer
    needed). `sample(B, chunks=k)` returns k such batches one after the other, so every chunk of B
    (one critic step of a UTD > 1 update) keeps the exact ratio."""

    def __init__(self, online: TensorDictReplayBuffer, offline: TensorDictReplayBuffer | None = None, ratio: float = 0.5):
        if not 0.0 <= ratio <= 1.0:
            raise ValueError(f"offline ratio must be in [0, 1], got {ratio}")
        if ratio > 0 and offline is None:
            raise ValueError(f"offline ratio {ratio} needs an offline buffer (pass datasets, or ratio 0)")
        self.online, self.offline, self.ratio = online, offline, ratio

    def split(self, batch_size: int) -> tuple[int, int]:
        n_offline = round(self.ratio * batch_size)
        return n_offline, batch_size - n_offline

    def draw(self, batch_size: int, chunks: int = 1) -> list[tuple[torch.Tensor | None, torch.Tensor | None]]:
        """The indices `sample` would gather (offline, online) per chunk, drawn from the same random
        streams in the same order: a learner process gathers them from the shared storage itself."""
        n_offline, n_online = self.split(batch_size)
        if n_online and len(self.online) == 0:
            raise ValueError("the online buffer is empty: add transitions before sampling")
        out = []
        for _ in range(chunks):
            offline = self.offline.sampler.sample(self.offline.storage, n_offline)[0] if n_offline else None
            online = self.online.sampler.sample(self.online.storage, n_online)[0] if n_online else None
            out.append((offline, online))
        return out

    def gather(self, drawn: list[tuple[torch.Tensor | None, torch.Tensor | None]]) -> TensorDict:
        """The batch of `draw`'s indices, rows as `TensorDictReplayBuffer.sample` returns them (with
        their "index"), each flagged in `schema.TD_OFFLINE`."""
        batches = []
        for offline_index, online_index in drawn:
            rows = []
            for buffer, index, offline in ((self.offline, offline_index, True), (self.online, online_index, False)):
                if index is not None:
                    batch = buffer.storage.get(index)
                    batch["index"] = index
                    rows.append((batch, offline))
            keys = rows[-1][0].keys(include_nested=True, leaves_only=True)
            for batch, offline in rows:
                batch = batch.select(*keys)
                batch[schema.TD_OFFLINE] = torch.full((len(batch),), offline)
                batches.append(batch)
        return batches[0] if len(batches) == 1 else torch.cat(batches)

    def sample(self, batch_size: int, chunks: int = 1) -> TensorDict:
        return self.gather(self.draw(batch_size, chunks))

    def share_memory_(self) -> "MixedReplay":
        """Moves the storages to shared memory (memmaps already are), so that a process forked
        afterwards gathers the rows this one keeps writing."""
        for buffer in (self.offline, self.online):
            if buffer is not None and len(buffer):
                rows = buffer.storage._storage  # torchrl keeps no public handle on the allocated tensors
                if not (rows.is_shared() or rows.is_memmap()):
                    rows.share_memory_()
        return self
