"""Demonstration collection speed, in frames per second, measured side by side in one run:
- `collect_frames_per_s`: end to end (`collect_episodes`: env + Manual controller + journal +
  LeRobot writer, one process);
- `env_frames_per_s`: the same episodes (same env, seeds, controller) with nothing written, i.e.
  the speed collection would have with a free writer;
- `collect_vs_env_ratio`: the first over the second (`target_ratio` is what issue 14 asks for);
- `write_frames_per_s`: the LeRobot writer alone (synthetic episodes of the handwheel's shape)."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

from swrl_rlpd.collect.collector import CollectConfig, collect_episodes, run_episode
from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.policies.manual import ManualPolicy

ENV_ID = "swrl_rlpd/HandwheelValve-v0"
TARGET_RATIO = 0.7


def _synthetic_episode(length: int, n_redundant: int, n_case: int, rng) -> dict[str, np.ndarray]:
    features = schema.lerobot_features(n_redundant, [f"k{i}" for i in range(n_case)])
    episode = {}
    for name, ft in features.items():
        shape = (length, *ft["shape"])
        if ft["dtype"] == "bool":
            episode[name] = np.zeros(shape, dtype=bool)
        elif ft["dtype"] == "int64":
            episode[name] = rng.integers(0, 4, shape)
        else:
            episode[name] = rng.standard_normal(shape).astype(np.float32)
    episode[schema.DONE][-1] = episode[schema.TRUNCATED][-1] = True
    return episode


def _write_speed(root: Path, episodes: int, length: int) -> float:
    rng = np.random.default_rng(0)
    data = [_synthetic_episode(length, 2, 9, rng) for _ in range(episodes)]
    features = schema.lerobot_features(2, [f"k{i}" for i in range(9)])
    start = time.perf_counter()
    dataset = lerobot_io.create_dataset(root, features)
    for episode in data:
        lerobot_io.write_episode(dataset, episode, "benchmark")
    dataset.finalize()
    return episodes * length / (time.perf_counter() - start)


def _env_speed(episodes: int) -> float:
    """Frames/s of the episodes `collect_episodes` runs (seeds 0..episodes-1), nothing written."""
    start = time.perf_counter()
    env = gym.make(ENV_ID)
    policy = ManualPolicy(env)
    frames = sum(len(run_episode(env, policy, seed)[schema.DONE]) for seed in range(episodes))
    env.close()
    return frames / (time.perf_counter() - start)


def run(quick: bool = False) -> dict:
    import lerobot.datasets.lerobot_dataset  # noqa: F401 - import once, outside the timed parts

    episodes = 2 if quick else 5
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        result = collect_episodes(
            CollectConfig(env=ENV_ID, episodes=episodes, out=str(Path(tmp) / "collect")), progress=False
        )
        collect_fps = result.frames_written / (time.perf_counter() - start)
        env_fps = _env_speed(episodes)
        write_fps = _write_speed(Path(tmp) / "write", episodes=episodes * 2, length=800)
    return {
        "env": ENV_ID,
        "collect_episodes": result.episodes_written,
        "collect_frames": result.frames_written,
        "collect_frames_per_s": collect_fps,
        "env_frames_per_s": env_fps,
        "collect_vs_env_ratio": round(collect_fps / env_fps, 3),
        "target_ratio": TARGET_RATIO,
        "write_frames_per_s": write_fps,
    }
