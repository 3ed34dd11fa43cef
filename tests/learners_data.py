"""Small LeRobot datasets for the replay and BC tests, written with lerobot's own API.

Episodes follow a 1-D "valve" whose velocity (the frame's joint-velocity estimate) random-walks;
the force index is a deterministic function of the newest frame (the Manual rule's band test), so
a learner that reads the window can reach ~100 % accuracy. `marker` fills every reward, so tests can
tell which buffer a transition came from.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from swrl_rlpd.datasets import schema
from swrl_rlpd.envs.flat_action import flatten_action
from swrl_rlpd.envs.observation import FRAME_SIZE, JOINT_VEL_ESTIMATE

BAND = (0.7, 0.8)


def force_rule(frame: np.ndarray) -> int:
    """0: +dF below the band, 1: hold inside, 2: -dF above, 3: cut when a joint nears its limit."""
    if frame[0] > 0.9:
        return 3
    v = frame[JOINT_VEL_ESTIMATE][0]
    return 0 if v < BAND[0] else (2 if v > BAND[1] else 1)


def make_dataset(
    root: Path,
    episodes: int = 4,
    length: int = 12,
    n_redundant: int = 2,
    marker: float = 1.0,
    seed: int = 0,
    drop: tuple[str, ...] = (),
    terminate_last: bool = True,
) -> Path:
    """Write a dataset; `drop` removes features (to build mismatching ones). The last episode ends
    terminated, the others truncated."""
    features = schema.lerobot_features(n_redundant, ["radius"])
    for key in drop:
        del features[key]
    ds = LeRobotDataset.create(
        f"local/{root.name}", fps=100, features=features, root=root, robot_type="fr3", use_videos=False
    )
    rng = np.random.default_rng(seed)
    for ep in range(episodes):
        frames = np.zeros((length + 1, FRAME_SIZE), dtype=np.float32)
        frames[:, :26] = rng.uniform(-0.05, 0.05, (length + 1, 26))
        # a joint drifting toward its limit now and then, and a random-walk object velocity
        frames[:, 0] = np.clip(np.cumsum(rng.normal(0.0, 0.08, length + 1)) + rng.uniform(0.2, 0.9), 0.0, 1.0)
        frames[:, 26] = np.clip(np.cumsum(rng.normal(0.0, 0.15, length + 1)) + rng.uniform(0.3, 1.1), 0.0, 2.0)
        frames[:, 1] = 0.01 * ep  # lets tests find the episode of a window
        for t in range(length):
            last = t == length - 1
            terminated = last and terminate_last and ep == episodes - 1
            values = {
                schema.OBS_STATE: frames[t],
                schema.NEXT_OBS_STATE: frames[t + 1],
                schema.ACTION_FORCE: np.array([force_rule(frames[t])], dtype=np.int64),
                schema.ACTION_REDUNDANT: np.tanh(frames[t, 2 : 2 + n_redundant]).astype(np.float32),
                schema.REWARD: np.array([marker], dtype=np.float32),
                schema.REWARD_SK: np.array([marker], dtype=np.float32),
                schema.REWARD_SR: np.array([marker], dtype=np.float32),
                schema.DONE: np.array([last], dtype=bool),
                schema.TERMINATED: np.array([terminated], dtype=bool),
                schema.TRUNCATED: np.array([last and not terminated], dtype=bool),
                schema.SUCCESS: np.array([False], dtype=bool),
                schema.OBJECT_JOINT_POS: np.array([0.0], dtype=np.float32),
                schema.OBJECT_JOINT_VEL: np.array([frames[t, 26]], dtype=np.float32),
                schema.CASE_PARAMS: np.array([0.1], dtype=np.float32),
            }
            values[schema.ACTION] = flatten_action(values[schema.ACTION_FORCE][0], values[schema.ACTION_REDUNDANT], 4)
            frame = {k: v for k, v in values.items() if k in features}
            frame["task"] = "turn the handwheel valve"
            ds.add_frame(frame)
        ds.save_episode()
    ds.finalize()
    return root
