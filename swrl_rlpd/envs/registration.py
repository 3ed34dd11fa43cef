"""Registers the four SwRL Gymnasium environments on `import swrl_rlpd`."""

from __future__ import annotations

import gymnasium as gym

ENV_IDS = {
    "swrl_rlpd/HandwheelValve-v0": "handwheel",
    "swrl_rlpd/LeverValve-v0": "lever",
    "swrl_rlpd/Door-v0": "door",
    "swrl_rlpd/Drawer-v0": "drawer",
}


def register_envs() -> None:
    for env_id, object_name in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="swrl_rlpd.envs.articulated_env:ArticulatedEnv",
            kwargs={"object_name": object_name},
        )
