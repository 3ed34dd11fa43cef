"""Stable-Baselines3 takes the flat-action variant of every env as it is (issue 14)."""

import gymnasium as gym
import numpy as np
import pytest
import torch

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.envs.flat_action import (
    FlatActionWrapper,
    continuous_to_force_index,
    flatten_action,
    force_index_to_continuous,
)
from swrl_rlpd.envs.registration import FLAT_ENV_IDS


@pytest.mark.parametrize("env_id", sorted(FLAT_ENV_IDS))
def test_sb3_check_env_accepts_every_flat_variant(env_id):
    from stable_baselines3.common.env_checker import check_env

    env = gym.make(env_id)
    check_env(env, warn=True, skip_render_check=True)
    n_r = env.unwrapped.n_redundant
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (1 + n_r,), np.float32)


def test_flat_action_drives_the_dict_env_through_the_vanilla_bins():
    flat = gym.make("swrl_rlpd/LeverValveFlat-v0")
    plain = gym.make("swrl_rlpd/LeverValve-v0")
    obs_f, _ = flat.reset(seed=4)
    obs_p, _ = plain.reset(seed=4)
    rng = np.random.default_rng(0)
    width = flat.action_space.shape[0]
    for _ in range(20):
        u = rng.uniform(-1, 1, width).astype(np.float32)
        obs_f, r_f, *_ = flat.step(u)
        obs_p, r_p, *_ = plain.step({"force": continuous_to_force_index(u[0], 4), "redundant": u[1:]})
        assert np.array_equal(obs_f, obs_p) and r_f == r_p
    with pytest.raises(ValueError, match=rf"shape \({width},\)"):
        flat.step(np.zeros(width + 1, np.float32))


def test_bin_centres_round_trip_on_ints_arrays_and_tensors():
    n = 4
    assert [continuous_to_force_index(force_index_to_continuous(i, n), n) for i in range(n)] == list(range(n))
    assert np.array_equal(force_index_to_continuous(np.arange(n), n), [-0.75, -0.25, 0.25, 0.75])
    assert force_index_to_continuous(torch.arange(n), n).dtype == torch.float32
    batch = flatten_action(np.array([0, 3]), np.array([[0.5, -0.5], [0.0, 1.0]]), n)
    assert batch.dtype == np.float32 and np.array_equal(batch, [[-0.75, 0.5, -0.5], [0.75, 0.0, 1.0]])
    with pytest.raises(ValueError, match="Dict\\(force=Discrete"):
        FlatActionWrapper(gym.make("Pendulum-v1"))


def test_a_few_hundred_sac_steps_run_on_the_flat_handwheel():
    from stable_baselines3 import SAC

    env = gym.make("swrl_rlpd/HandwheelValveFlat-v0")
    model = SAC(
        "MlpPolicy", env, learning_starts=50, batch_size=32, buffer_size=1000, train_freq=4,
        policy_kwargs={"net_arch": [16, 16]}, seed=0, device="cpu",
    )
    model.learn(total_timesteps=300)
    assert model.num_timesteps == 300 and model.replay_buffer.size() == 300
    action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
    assert env.action_space.contains(action)
