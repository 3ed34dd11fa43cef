"""Exploratory demonstrations: the band force rule with the S_R rotations held at a tilt drawn per episode.

The Manual demonstrations hold S_R at the grasp pose, so their rows show the S_R critic one action
in every state and nothing of what another would have done (deterministic demonstrations give no
counterfactuals). This demonstrator draws one tilt per episode, uniform within +-`max_tilt` rad on
each S_R rotation (translations stay at 0), and drives the offsets there with the planner's
critically damped PD loop (`ArticulatedEnv.redundant_action_toward`). The force is the band rule,
by default without its near-limit cut (the labels `cpu-dagger-nocut` clones the S_K policy
toward), so that each episode shows how far its tilt lets that force turn the object before an arm
joint limit ends it.

The tilt is drawn from the env's own generator right after its reset: the episode seed fixes it,
and the case, drawn during the reset, is the one the Manual demonstrations of that seed meet.
"""

from __future__ import annotations

import numpy as np

from swrl_rlpd.envs.subspaces import ROTATION
from swrl_rlpd.policies.manual import ManualPolicy


class TiltedDemonstrator(ManualPolicy):
    """`TiltedDemonstrator(env, max_tilt).act(obs)`: reset() after each env reset draws the tilt."""

    def __init__(self, env, max_tilt: float = 0.3, near_limit_cut: bool = False):
        super().__init__(env, near_limit_cut=near_limit_cut)
        if not max_tilt > 0:
            raise ValueError(f"max_tilt must be above 0 rad (0 is the Manual demonstrator), got {max_tilt}")
        self.base, self.max_tilt = env.unwrapped, float(max_tilt)
        self.is_rotation = np.array([index >= ROTATION for index in self.base.subspaces.redundant])
        self.tilt = np.zeros(self.n_redundant)

    def reset(self) -> None:
        draw = self.base.np_random.uniform(-self.max_tilt, self.max_tilt, size=self.n_redundant)
        self.tilt = np.where(self.is_rotation, draw, 0.0)

    def act(self, obs: np.ndarray) -> dict:
        action = super().act(obs)
        action["redundant"] = self.base.redundant_action_toward(self.tilt)
        return action
