"""The SwRL envs as TorchRL envs: `GymWrapper` around the Gymnasium env, keeping the Dict action.

TorchRL turns the Dict action into a Composite action spec whose entries are top-level keys of the
TensorDict: `force` (one-hot over the delta-F choices, TorchRL's encoding of Discrete; the wrapper
maps it back to an index) and `redundant` (the S_R accelerations)."""

from __future__ import annotations

import gymnasium as gym

from swrl_rlpd.envs.registration import ENV_IDS

_BY_OBJECT = {name: env_id for env_id, name in ENV_IDS.items()}


def make_torchrl_env(env: str, device: str = "cpu", **env_kwargs):
    """A TorchRL env for an env id ("swrl_rlpd/Drawer-v0") or an object name ("drawer")."""
    from torchrl.envs import GymWrapper

    env_id = _BY_OBJECT.get(env, env)
    if env_id not in ENV_IDS:
        raise ValueError(f"unknown SwRL env {env!r}; choose an id {sorted(ENV_IDS)} or an object {sorted(_BY_OBJECT)}")
    return GymWrapper(gym.make(env_id, **env_kwargs), device=device)
