"""The SwRL envs as TorchRL envs: `GymWrapper` around the Gymnasium env, keeping the Dict action.

TorchRL turns the Dict action into a Composite action spec whose entries are top-level keys of the
TensorDict: `force` (one-hot over the delta-F choices, TorchRL's encoding of Discrete; the wrapper
maps it back to an index) and `redundant` (the S_R accelerations).

The per-subspace rewards come through TorchRL's stock `default_info_dict_reader`: beside TorchRL's
`("next", "reward")` (float32, shape (1,), R_SK + R_SR) each step carries `("next", "reward_sk")`
and `("next", "reward_sr")` as float64 scalars, the env's info values unrounded. Any other numeric
info key (`joint_pos`, `manipulability`, ...) can be asked for by name; `termination` (a string)
and `case` (a dict) are not tensors and cannot."""

from __future__ import annotations

import gymnasium as gym

from swrl_rlpd.envs.registration import ENV_ID_OF, ENV_IDS

REWARD_INFO_KEYS = ("reward_sk", "reward_sr")
_NUMERIC_INFO = {
    "reward_sk": "float64", "reward_sr": "float64", "joint_pos": "float64", "joint_vel": "float64",
    "joint_vel_estimate": "float64", "manipulability": "float64", "force": "float64",
    "grasped": "bool", "success": "bool", "n_finger_contacts": "int64",
}


def make_torchrl_env(env: str, device: str = "cpu", info_keys: tuple[str, ...] = REWARD_INFO_KEYS, **env_kwargs):
    """A TorchRL env for an env id ("swrl_rlpd/Drawer-v0") or an object name ("drawer"), reading
    `info_keys` from the env's info into each step's TensorDict."""
    import torch
    from torchrl.data import Composite, Unbounded
    from torchrl.envs import GymWrapper
    from torchrl.envs.gym_like import default_info_dict_reader

    env_id = ENV_ID_OF.get(env, env)
    if env_id not in ENV_IDS:
        raise ValueError(f"unknown SwRL env {env!r}; choose an id {sorted(ENV_IDS)} or an object {sorted(ENV_ID_OF)}")
    unknown = [key for key in info_keys if key not in _NUMERIC_INFO]
    if unknown:
        raise ValueError(f"info_keys {unknown} are not numeric info values; choose from {sorted(_NUMERIC_INFO)}")
    wrapped = GymWrapper(gym.make(env_id, **env_kwargs), device=device)
    # the spec states the info values' own dtypes, so that check_env_specs' fake and real steps agree
    spec = Composite({key: Unbounded((), dtype=getattr(torch, _NUMERIC_INFO[key])) for key in info_keys}, shape=())
    wrapped.set_info_dict_reader(default_info_dict_reader(list(info_keys), spec=spec))
    return wrapped
