"""Physics sanity of the four envs: grasps hold, constant pushes articulate, nothing blows up."""

import math

import numpy as np
import pytest

from swrl_rlpd.envs.articulated_env import ArticulatedEnv, EnvConfig
from swrl_rlpd.envs.grasp import move_along_joint

HOLD = 1  # index of delta F = 0


def _push(name, force, seconds, stop_at=None):
    """Default case under a constant S_K force, S_R held; returns the trace of the episode."""
    env = ArticulatedEnv(name, config=EnvConfig(randomise=False, initial_force=force, time_limit=seconds))
    obs, info = env.reset(seed=0)
    handle = np.array(env.decl.handle(env.case).position)
    trace = {"q": [], "grasped": [], "penetration": [], "tcp_off_handle": [], "termination": ""}
    while True:
        obs, _, terminated, truncated, info = env.step({"force": HOLD, "redundant": np.zeros(env.n_redundant, np.float32)})
        grasp_point, _ = move_along_joint(env.decl.joint_type, handle, np.eye(3), info["joint_pos"])
        trace["q"].append(info["joint_pos"])
        trace["grasped"].append(info["grasped"])
        trace["penetration"].append(max(0.0, -env.data.contact.dist.min()) if env.data.ncon else 0.0)
        trace["tcp_off_handle"].append(float(np.linalg.norm(obs[-1, 14:17] - grasp_point)))
        if terminated or truncated or (stop_at is not None and info["joint_pos"] > stop_at):
            trace["termination"] = info["termination"]
            return trace


def _assert_held(trace):
    assert trace["termination"] not in ("grasp_lost", "diverged")
    assert all(trace["grasped"])
    # nothing passes through the hand: contacts stay shallow and the handle stays between the fingers
    assert max(trace["penetration"]) < 0.005
    assert max(trace["tcp_off_handle"]) < 0.015


def test_grasp_holds_for_two_seconds_without_articulation():
    trace = _push("handwheel", 0.0, 2.0)
    assert trace["termination"] == "time_limit" and len(trace["q"]) == 200
    _assert_held(trace)
    assert abs(trace["q"][-1]) < 0.05


def test_constant_tangential_force_turns_the_handwheel_past_90_degrees():
    trace = _push("handwheel", 30.0, 4.0, stop_at=math.radians(100))
    _assert_held(trace)
    assert trace["q"][-1] > math.radians(90)


@pytest.mark.parametrize("name, force, moved", [("lever", 25.0, 0.5), ("door", 10.0, 0.1)])
def test_lever_and_door_move_under_a_push(name, force, moved):
    trace = _push(name, force, 2.0, stop_at=2 * moved)
    _assert_held(trace)
    assert trace["q"][-1] > moved


def test_drawer_opens_under_a_constant_pull():
    trace = _push("drawer", 20.0, 2.0, stop_at=0.25)
    _assert_held(trace)
    assert trace["q"][-1] > 0.2


def test_no_nan_over_100_random_action_episodes():
    # short episodes (0.1 s of articulation each) keep this cheap; 25 per object
    finite, steps, terminations = True, 0, set()
    for k, name in enumerate(("handwheel", "lever", "door", "drawer")):
        env = ArticulatedEnv(name, config=EnvConfig(time_limit=0.1))
        env.action_space.seed(k)
        obs, info = env.reset(seed=100 * k)
        for _ in range(25):
            done = False
            while not done:
                obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
                finite &= bool(np.isfinite(obs).all() and np.isfinite(reward))
                finite &= all(np.isfinite(info[key]) for key in ("joint_pos", "joint_vel", "force", "manipulability"))
                steps += 1
                done = terminated or truncated
            terminations.add(info["termination"])
            obs, info = env.reset()
    assert finite
    assert steps >= 100
    assert "diverged" not in terminations
