"""Registers the four SwRL Gymnasium environments, and their flat-action variants
(`envs/flat_action.py`), on `import swrl_rlpd`."""

from __future__ import annotations

import gymnasium as gym

ENV_IDS = {
    "swrl_rlpd/HandwheelValve-v0": "handwheel",
    "swrl_rlpd/LeverValve-v0": "lever",
    "swrl_rlpd/Door-v0": "door",
    "swrl_rlpd/Drawer-v0": "drawer",
}
# object name -> its env id (the one inversion of ENV_IDS)
ENV_ID_OF = {object_name: env_id for env_id, object_name in ENV_IDS.items()}
# the same envs with one Box action [force, S_R accelerations]
FLAT_ENV_IDS = {
    "swrl_rlpd/HandwheelValveFlat-v0": "handwheel",
    "swrl_rlpd/LeverValveFlat-v0": "lever",
    "swrl_rlpd/DoorFlat-v0": "door",
    "swrl_rlpd/DrawerFlat-v0": "drawer",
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
    for env_id, object_name in FLAT_ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="swrl_rlpd.envs.flat_action:make_flat_env", kwargs={"object_name": object_name})
