"""A tiny stand-in for the SwRL envs, with the same spaces, info keys and unwrapped attributes.

A 1-D "valve": the commanded force accelerates the joint against friction, so the Manual controller
can keep it inside the velocity band. Importing this module registers `FakeValve-v0` and the slow
`FakeValveSlow-v0`, so a CLI subprocess can use `--env fake_articulated_env:FakeValveSlow-v0` with
tests/ on PYTHONPATH.
"""

from __future__ import annotations

import os
import signal
import time

import gymnasium as gym
import numpy as np

from swrl_rlpd.envs.observation import FRAME_HIGH, FRAME_LOW, HISTORY, make_frame

ENV_ID = "FakeValve-v0"


class FakeArticulatedEnv(gym.Env):
    metadata = {"render_modes": []}
    object_name = "handwheel"
    velocity_band = (0.7, 0.8)
    case_keys = ("radius", "frictionloss")
    n_redundant = 2
    force_deltas = (0.1, 0.0, -0.1, -1.0)
    near_limit_threshold = 0.92

    def __init__(
        self,
        max_steps: int = 40,
        step_sleep: float = 0.0,
        fail_in_episode: int | None = None,
        sigterm_in_episode: int | None = None,
    ):
        self.max_steps = max_steps
        self.step_sleep = step_sleep  # lets a test signal a subprocess in the middle of an episode
        # in the middle of this episode (0-based): raise, or send SIGTERM to the process that built
        # the env (the collector; its one-worker episodes then run in a forked look-ahead child)
        self.fail_in_episode = fail_in_episode
        self.sigterm_in_episode = sigterm_in_episode
        self.collector_pid = os.getpid()
        self.episodes_started = 0
        self.observation_space = gym.spaces.Box(
            np.tile(FRAME_LOW, (HISTORY, 1)), np.tile(FRAME_HIGH, (HISTORY, 1)), dtype=np.float32
        )
        self.action_space = gym.spaces.Dict(
            force=gym.spaces.Discrete(4),
            redundant=gym.spaces.Box(-1.0, 1.0, (self.n_redundant,), dtype=np.float32),
        )

    def _frame(self) -> np.ndarray:
        q_norm = np.full(7, 0.5 * np.tanh(self.angle / 6.0))
        tau = np.full(7, np.tanh(self.force / 10.0))
        return make_frame(q_norm, tau, np.zeros(3), np.eye(3), self.vel)

    def _info(self, reward_sk=0.0, termination="") -> dict:
        return {
            "reward_sk": reward_sk,
            "reward_sr": 1.0,
            "joint_pos": self.angle,
            "joint_vel": self.vel,
            "joint_vel_estimate": self.vel,
            "grasped": True,
            "n_finger_contacts": 10,
            "manipulability": 0.1,
            "force": self.force,
            "termination": termination,
            "success": termination == "time_limit",
            "case": dict(self.case),
        }

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.case = {
            "radius": float(self.np_random.uniform(0.085, 0.136)),
            "frictionloss": float(self.np_random.uniform(1.0, 5.0)),
        }
        self.angle, self.vel, self.force, self.t = 0.0, 0.0, 0.0, 0
        self.episodes_started += 1
        self.window = np.tile(self._frame(), (HISTORY, 1))
        return self.window.copy(), self._info()

    def step(self, action):
        midway = self.t == self.max_steps // 2
        if midway and self.episodes_started - 1 == self.fail_in_episode:
            raise RuntimeError("fake env failure")
        if midway and self.episodes_started - 1 == self.sigterm_in_episode:
            os.kill(self.collector_pid, signal.SIGTERM)
        if self.step_sleep:
            time.sleep(self.step_sleep)
        self.force = max(0.0, self.force + self.force_deltas[int(action["force"])])
        friction = self.case["frictionloss"] * 0.1
        self.vel = max(0.0, self.vel + 0.05 * (self.force - friction - self.vel))
        self.angle += self.vel * 0.01
        self.t += 1
        self.window = np.concatenate([self.window[1:], self._frame()[None]])
        in_band = self.velocity_band[0] <= self.vel <= self.velocity_band[1]
        truncated = self.t >= self.max_steps
        termination = "time_limit" if truncated else ""
        reward_sr = 1.0 - float(np.abs(action["redundant"]).sum())
        info = self._info(float(in_band), termination)
        info["reward_sr"] = reward_sr
        return self.window.copy(), float(in_band) + reward_sr, False, truncated, info


SLOW_ENV_ID = "FakeValveSlow-v0"
if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point=FakeArticulatedEnv)
    gym.register(id=SLOW_ENV_ID, entry_point=FakeArticulatedEnv, kwargs={"step_sleep": 0.01})
