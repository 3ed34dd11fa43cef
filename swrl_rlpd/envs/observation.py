"""The observation layout shared by every SwRL env: one frame per policy step, 10 frames stacked.

Frame (27 float32 values, every one bounded so `observation_space` is exact):

| slice   | content                                                        | range        |
|---------|----------------------------------------------------------------|--------------|
| 0:7     | arm joint positions normalised to [-1, 1] over the FR3 limits | [-1, 1]      |
| 7:14    | commanded joint torques divided by the FR3 torque limits       | [-1, 1]      |
| 14:17   | TCP position in the object frame {O}, metres                   | [-2, 2]      |
| 17:26   | TCP rotation in {O}, row-major 3x3                             | [-1, 1]      |
| 26      | object joint velocity estimated from TCP displacement          | [-10, 10]    |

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


def make_frame(q_norm, tau_scaled, tcp_pos, tcp_rot, joint_vel_estimate) -> np.ndarray:
    frame = np.concatenate(
        [q_norm, tau_scaled, tcp_pos, np.asarray(tcp_rot).reshape(9), [joint_vel_estimate]]
    ).astype(np.float32)
    return np.clip(frame, FRAME_LOW, FRAME_HIGH)


def window_from_frames(frames: np.ndarray, t: int) -> np.ndarray:
    """The HISTORY-frame window ending at frame t of one episode, left-padded with frame 0."""
    idx = np.clip(np.arange(t - HISTORY + 1, t + 1), 0, None)
    return frames[idx]
