"""The Manual controller's rule, on hand-made observations and on the fake env."""

import numpy as np
import pytest
from fake_articulated_env import FakeArticulatedEnv

from swrl_rlpd.envs.observation import HISTORY, JOINT_VEL_ESTIMATE, Q_NORM
from swrl_rlpd.policies.manual import ManualPolicy, force_choice_indices


def _obs(speed: float, q: float = 0.0) -> np.ndarray:
    obs = np.zeros((HISTORY, 27), dtype=np.float32)
    obs[:, Q_NORM] = q
    obs[-1, JOINT_VEL_ESTIMATE] = speed
    obs[:-1, JOINT_VEL_ESTIMATE] = 5.0  # older frames must not matter
    return obs


def test_force_steps_follow_the_velocity_band():
    env = FakeArticulatedEnv()
    policy = ManualPolicy(env)
    deltas = env.force_deltas
    low, high = env.velocity_band
    assert deltas[policy.act(_obs(low - 0.05))["force"]] == 0.1
    assert deltas[policy.act(_obs(-(low - 0.05)))["force"]] == 0.1  # the speed's sign does not matter
    assert deltas[policy.act(_obs((low + high) / 2))["force"]] == 0.0
    assert deltas[policy.act(_obs(high + 0.05))["force"]] == -0.1


def test_near_joint_limit_cuts_the_force_and_redundant_action_is_zero():
    env = FakeArticulatedEnv()
    policy = ManualPolicy(env)
    action = policy.act(_obs(0.0, q=env.near_limit_threshold + 0.01))
    assert env.force_deltas[action["force"]] == -1.0
    assert action["redundant"].shape == (env.n_redundant,)
    assert action["redundant"].dtype == np.float32 and not action["redundant"].any()
    assert env.action_space.contains(action)


def test_force_choice_roles_do_not_depend_on_order():
    assert force_choice_indices((-1.0, 0.1, 0.0, -0.1)) == {"up": 1, "hold": 2, "down": 3, "cut": 0}
    with pytest.raises(ValueError, match="force_deltas"):
        force_choice_indices((0.1, 0.2, 0.3, 0.4))


def test_manual_keeps_the_fake_valve_in_band():
    env = FakeArticulatedEnv(max_steps=400)
    policy = ManualPolicy(env)
    obs, _ = env.reset(seed=0)
    speeds = []
    for _ in range(400):
        obs, _, _, truncated, info = env.step(policy.act(obs))
        speeds.append(info["joint_vel"])
    low, high = env.velocity_band
    late = np.array(speeds[200:])
    assert np.mean((late > low - 0.1) & (late < high + 0.1)) > 0.9
    assert truncated
