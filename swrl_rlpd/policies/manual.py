"""The paper's Manual baseline as a policy over the env's action space.

S_R is held at the initial grasp pose (redundant acceleration 0). The force magnitude is stepped by
the measured object velocity against the desired band: below it +dF, above it -dF, inside it no
change; when any normalised joint position passes the near-limit threshold, the large decrease is
chosen instead, so the arm backs off before the joint-limit termination. The same object is the
source of demonstrations and the Manual baseline of the evaluation.

`near_limit_cut=False` is a diagnostic, not the paper's rule (method `manual-nocut`): the band rule
alone, which drives on into the joint limit. It measures what the cut costs on the
articulated-position metric, which counts how far the object turned whether or not the episode
then ended at a joint limit.
"""

from __future__ import annotations

import numpy as np
import torch

from swrl_rlpd.envs.observation import JOINT_VEL_ESTIMATE, Q_NORM


def force_choice_indices(force_deltas) -> dict[str, int]:
    """Indices of the delta-F choices by role: up (the smallest +dF), hold (0), down (the smallest
    -dF) and cut (the largest decrease). Under the paper's printed set (0.1, 0, -0.1, 1) there is no
    large decrease, so the cut is the -dF step, and the rule never picks the large increase."""
    deltas = np.asarray(force_deltas, dtype=float)
    positives = np.flatnonzero(deltas > 0)
    negatives = np.flatnonzero(deltas < 0)
    zeros = np.flatnonzero(deltas == 0)
    if len(positives) < 1 or len(zeros) != 1 or len(negatives) < 1:
        raise ValueError(
            f"force_deltas {tuple(force_deltas)} must hold a positive step, one 0 and a negative step, "
            "e.g. the authors' (0.1, 0, -0.1, -1) or the paper's (0.1, 0, -0.1, 1)"
        )
    return {
        "up": int(positives[np.argmin(deltas[positives])]),
        "hold": int(zeros[0]),
        "down": int(negatives[np.argmax(deltas[negatives])]),
        "cut": int(np.argmin(deltas)),
    }


class ManualPolicy:
    """`ManualPolicy(env).act(obs) -> {"force": int, "redundant": np.ndarray}`; stateless."""

    def __init__(self, env, near_limit_cut: bool = True):
        base = env.unwrapped
        self.near_limit_cut = near_limit_cut
        self.velocity_band = tuple(float(v) for v in base.velocity_band)
        self.near_limit_threshold = float(base.near_limit_threshold)
        self.choices = force_choice_indices(base.force_deltas)
        self.n_redundant = int(base.n_redundant)
        if self.velocity_band[0] > self.velocity_band[1]:
            raise ValueError(f"velocity_band {self.velocity_band} must be (low, high) with low <= high")

    def reset(self) -> None:
        """Nothing to forget between episodes: the rule reads only the current observation."""

    def force_index(self, frame: np.ndarray) -> int:
        if self.near_limit_cut and np.max(np.abs(frame[Q_NORM])) > self.near_limit_threshold:
            return self.choices["cut"]
        speed = abs(float(frame[JOINT_VEL_ESTIMATE][0]))
        low, high = self.velocity_band
        if speed < low:
            return self.choices["up"]
        if speed > high:
            return self.choices["down"]
        return self.choices["hold"]

    def force_indices(self, frames: torch.Tensor) -> torch.Tensor:
        """`force_index` of each frame of a [N, FRAME_SIZE] tensor at once (int64 [N]): the labels
        of a whole offline dataset, for cloning toward the rule in every state (TQCConfig.bc_rows)."""
        c = self.choices
        # compared as force_index compares: the speed as a float64, the joints in the frame's float32
        speed = frames[:, JOINT_VEL_ESTIMATE.start].double().abs()
        low, high = self.velocity_band
        out = torch.full(speed.shape, c["hold"], dtype=torch.int64)
        out[speed < low] = c["up"]
        out[speed > high] = c["down"]
        if self.near_limit_cut:
            out[frames[:, Q_NORM].abs().amax(dim=-1) > self.near_limit_threshold] = c["cut"]
        return out

    def act(self, obs: np.ndarray) -> dict:
        obs = np.asarray(obs)
        frame = obs[-1] if obs.ndim == 2 else obs  # the window's newest frame, or a single frame
        return {
            "force": self.force_index(frame),
            "redundant": np.zeros(self.n_redundant, dtype=np.float32),
        }
