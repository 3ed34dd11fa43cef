"""TorchRL's stock info reader gets the per-subspace rewards into the TensorDict (issue 14)."""

import gymnasium as gym
import numpy as np
import pytest
import torch

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.envs.torchrl_env import make_torchrl_env


def test_stock_default_info_dict_reader_reads_the_subspace_rewards():
    from torchrl.envs import GymWrapper
    from torchrl.envs.gym_like import default_info_dict_reader

    env = GymWrapper(gym.make("swrl_rlpd/LeverValve-v0"))
    env.set_info_dict_reader(default_info_dict_reader(["reward_sk", "reward_sr"]))
    env.set_seed(3)
    rollout = env.rollout(4)
    total = rollout["next", "reward_sk"] + rollout["next", "reward_sr"]
    assert rollout["next", "reward_sk"].shape == (4,)
    assert torch.allclose(rollout["next", "reward"].squeeze(-1).double(), total, atol=1e-5)


def test_every_numeric_info_value_has_a_dtype():
    env = gym.make("swrl_rlpd/Drawer-v0")
    _, info = env.reset(seed=0)
    _, _, _, _, step_info = env.step(env.action_space.sample())
    for values in (info, step_info):
        numeric = {k: v for k, v in values.items() if k not in ("termination", "case")}
        assert all(isinstance(v, np.generic) for v in numeric.values()), numeric


def test_make_torchrl_env_carries_the_rewards_and_passes_check_env_specs():
    from torchrl.envs.utils import check_env_specs

    env = make_torchrl_env("handwheel", info_keys=("reward_sk", "reward_sr", "grasped", "n_finger_contacts"))
    check_env_specs(env)
    rollout = env.rollout(3)
    assert rollout["next", "reward_sk"].dtype == torch.float64 and rollout["next", "grasped"].dtype == torch.bool
    assert torch.allclose(
        rollout["next", "reward"].squeeze(-1).double(), rollout["next", "reward_sk"] + rollout["next", "reward_sr"], atol=1e-5
    )
    with pytest.raises(ValueError, match="not numeric info values"):
        make_torchrl_env("handwheel", info_keys=("termination",))
