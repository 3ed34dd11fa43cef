"""How often the Manual rule earns R_SK: the measure the task settings' tests (object damping,
velocity band) hold against the issue's "Manual holds the band most of the time"."""

from __future__ import annotations

import numpy as np

from swrl_rlpd.policies.manual import ManualPolicy


def band_fraction(env) -> float:
    """The share of the Manual rule's steps in one episode (reset with seed 0) that are paid R_SK,
    the object moving inside its velocity band."""
    policy = ManualPolicy(env)
    obs, _ = env.reset(seed=0)
    paid = []
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        paid.append(info["reward_sk"] == 1.0)
        if terminated or truncated:
            return float(np.mean(paid))
