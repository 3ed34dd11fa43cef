"""The SwRL envs with one flat Box action, for libraries that take no Dict action (Stable-Baselines3,
sb3-contrib, CleanRL-style code), and the force mapping every flat encoding shares.

Flat action = [u, S_R accelerations], all in [-1, 1]. The force coordinate u maps to the K delta-F
indices by equal bins, index = min(floor((u + 1) / 2 * K), K - 1); an index is written back as its
bin centre -1 + (2 i + 1) / K, which maps to the same index again. The vanilla baseline, the
datasets' `action` column and the HDF5 export all use these two functions.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from swrl_rlpd.envs.articulated_env import ArticulatedEnv


def continuous_to_force_index(u: float, n: int) -> int:
    return int(min(max(math.floor((float(u) + 1.0) / 2.0 * n), 0), n - 1))


def force_index_to_continuous(index, n: int):
    """The bin centre of each index; plain arithmetic, so ints, numpy arrays and torch tensors all
    work (a torch integer tensor becomes torch's default float dtype)."""
    return -1.0 + (2.0 * index + 1.0) / n


def flatten_action(force_index, redundant, n: int) -> np.ndarray:
    """[bin centre, redundant...] as float32, for one action (index, (n_R,)) or a batch ((T,), (T, n_R))."""
    index = np.asarray(force_index)
    redundant = np.asarray(redundant, dtype=np.float32)
    centre = np.asarray(force_index_to_continuous(index.astype(np.int64), n), dtype=np.float32)
    return np.concatenate([centre[..., None], redundant], axis=-1)


class FlatActionWrapper(gym.ActionWrapper):
    """Box(-1, 1, (1 + n_R,)) over an env whose action is Dict(force=Discrete(K), redundant=Box)."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        space = env.action_space
        if not (
            isinstance(space, gym.spaces.Dict) and set(space.spaces) == {"force", "redundant"}
            and isinstance(space["force"], gym.spaces.Discrete) and isinstance(space["redundant"], gym.spaces.Box)
        ):
            raise ValueError(f"FlatActionWrapper needs a Dict(force=Discrete, redundant=Box) action space, got {space}")
        self.n_force = int(space["force"].n)
        self.n_redundant = int(space["redundant"].shape[0])
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1 + self.n_redundant,), dtype=np.float32)

    def action(self, action) -> dict:
        u = np.asarray(action, dtype=np.float32)
        if u.shape != self.action_space.shape:
            raise ValueError(f"flat action must have shape {self.action_space.shape} ([force, S_R...]), got {u.shape}")
        return {"force": continuous_to_force_index(u[0], self.n_force), "redundant": u[1:]}


def make_flat_env(object_name: str, **env_kwargs) -> FlatActionWrapper:
    """The entry point of the registered `...Flat-v0` ids."""
    return FlatActionWrapper(ArticulatedEnv(object_name, **env_kwargs))
