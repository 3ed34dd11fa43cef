"""The observation layout shared by every SwRL env: one frame per policy step, 10 frames stacked.

Frame (27 float32 values, every one bounded so `observation_space` is exact):

| slice   | content                                                        | range        |
|---------|----------------------------------------------------------------|--------------|
| 0:7     | arm joint positions normalised to [-1, 1] over the FR3 limits | [-1, 1]      |
| 7:14    | commanded joint torques divided by the FR3 torque limits       | [-1, 1]      |
| 14:17   | TCP position in the object frame {O}, metres                   | [-2, 2]      |
| 17:26   | TCP rotation in {O}, row-major 3x3                             | [-1, 1]      |
| 26      | object joint velocity estimated from TCP displacement          | [-10, 10]    |

With `EnvConfig.observe_force` (a named task setting, off by default) every frame carries K + 1 more
values after these 27, the S_K policy's own state, which the torques show only faintly (one 0.5 N
step moves a scaled torque by at most 0.006):

| slice          | content                                                        | range   |
|----------------|----------------------------------------------------------------|---------|
| 27             | applied force F / max_force                                    | [0, 1]  |
| 28:28+K        | the last S_K action, one-hot over the K force choices (0 at the first frame) | [0, 1] |

Datasets store the 27 base values only: the force slots follow from the recorded force actions and
the env's force rule, so `force_slots` rebuilds them exactly for an env that observes the force.

The window holds the last HISTORY frames, oldest first; at reset it is filled with the first frame.
"""

from __future__ import annotations

import numpy as np

HISTORY = 10
Q_NORM = slice(0, 7)
TAU_SCALED = slice(7, 14)
TCP_POS = slice(14, 17)
TCP_ROT = slice(17, 26)
JOINT_VEL_ESTIMATE = slice(26, 27)
FRAME_SIZE = 27

FRAME_LOW = np.concatenate(
    [-np.ones(7), -np.ones(7), -2.0 * np.ones(3), -np.ones(9), [-10.0]]
).astype(np.float32)
FRAME_HIGH = -FRAME_LOW


APPLIED_FORCE = FRAME_SIZE  # the first force slot, when the env observes the force


def frame_bounds(observe_force: bool, n_force: int) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of one frame, float32, for an env with or without the force slots."""
    if not observe_force:
        return FRAME_LOW, FRAME_HIGH
    extra = np.zeros(1 + n_force, dtype=np.float32)
    return np.concatenate([FRAME_LOW, extra]), np.concatenate([FRAME_HIGH, extra + 1.0])


def apply_force_delta(force: float, delta: float, force_scale: float, max_force: float) -> float:
    """The S_K force rule: F <- min(F_max, max(0, F + dF * force_scale)), once per policy step."""
    return min(max_force, max(0.0, force + delta * force_scale))


def force_slots(force_index: np.ndarray, episode_start: np.ndarray, force_deltas, force_scale: float,
                initial_force: float, max_force: float) -> tuple[np.ndarray, np.ndarray]:
    """The force slots ([N, 1 + K] float32) of the frames before and after each of N recorded steps,
    stored episode after episode (`episode_start` True on each episode's first step): what an env
    with `observe_force` and this force rule would have shown along those force choices."""
    n, k = len(force_index), len(force_deltas)
    before, after = np.zeros((n, 1 + k), np.float32), np.zeros((n, 1 + k), np.float32)
    force, last = initial_force, -1
    for i, (index, start) in enumerate(zip(force_index.tolist(), episode_start.tolist())):
        if start:
            force, last = initial_force, -1
        before[i, 0] = force / max_force
        if last >= 0:
            before[i, 1 + last] = 1.0
        force, last = apply_force_delta(force, float(force_deltas[index]), force_scale, max_force), index
        after[i, 0] = force / max_force
        after[i, 1 + last] = 1.0
    return before, after


def make_frame(q_norm, tau_scaled, tcp_pos, tcp_rot, joint_vel_estimate) -> np.ndarray:
    frame = np.concatenate(
        [q_norm, tau_scaled, tcp_pos, np.asarray(tcp_rot).reshape(9), [joint_vel_estimate]]
    ).astype(np.float32)
    return np.clip(frame, FRAME_LOW, FRAME_HIGH)


def window_from_frames(frames: np.ndarray, t: int) -> np.ndarray:
    """The HISTORY-frame window ending at frame t of one episode, left-padded with frame 0."""
    idx = np.clip(np.arange(t - HISTORY + 1, t + 1), 0, None)
    return frames[idx]
