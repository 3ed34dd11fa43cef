"""`swrl-rlpd bench env`: policy steps/s of each SwRL env against the physics bound, in one run.

The bound is raw `mj_step` on the same compiled scene and the same states: the env's trajectory is
recorded (one full physics state per policy step) and each state is then stepped for the policy
step's ticks with the torques it had, with no controller and no Python in between. Actions come
from a velocity-band rule (force up below the band, down above it, S_R held) so the object
articulates as in a real episode; choosing actions, recording states and resets happen off the
clock.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from swrl_rlpd.envs.articulated_env import ArticulatedEnv, EnvConfig
from swrl_rlpd.envs.registration import ENV_IDS

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _measure(env: ArticulatedEnv, steps: int) -> tuple[float, float]:
    """(env policy steps/s, raw physics ticks/s) over one articulating trajectory."""
    _, info = env.reset(seed=0)
    lo, hi = env.velocity_band
    hold = np.zeros(env.n_redundant, dtype=np.float32)
    model, data = env.model, env.data
    states = np.zeros((steps, mujoco.mj_stateSize(model, _STATE)))
    env_time, n = 0.0, 0
    while n < steps:
        mujoco.mj_getState(model, data, states[n], _STATE)
        velocity = info["joint_vel_estimate"]
        action = {"force": 0 if velocity < lo else (2 if velocity > hi else 1), "redundant": hold}
        start = time.perf_counter()
        _, _, terminated, truncated, info = env.step(action)
        env_time += time.perf_counter() - start
        n += 1
        if terminated or truncated:
            break  # a new reset would compile a new scene; the recorded states are enough
    ticks = env.config.policy_ticks
    replay = mujoco.MjData(model)
    physics_time = 0.0
    for state in states[:n]:
        mujoco.mj_setState(model, replay, state, _STATE)
        start = time.perf_counter()
        mujoco.mj_step(model, replay, nstep=ticks)
        physics_time += time.perf_counter() - start
    return n / env_time, n * ticks / physics_time


def run(quick: bool = False) -> dict:
    steps = 200 if quick else 500
    result: dict = {}
    for name in ENV_IDS.values():
        env = ArticulatedEnv(name, config=EnvConfig(randomise=False))
        env_rate, tick_rate = _measure(env, steps)
        bound = tick_rate / env.config.policy_ticks
        env.close()
        result[f"{name}.env_steps_per_s"] = round(env_rate, 1)
        result[f"{name}.physics_bound_steps_per_s"] = round(bound, 1)
        result[f"{name}.ratio"] = round(env_rate / bound, 3)
    names = list(ENV_IDS.values())
    result["env_steps_per_s"] = round(float(np.mean([result[f"{n}.env_steps_per_s"] for n in names])), 1)
    result["physics_bound_steps_per_s"] = round(
        float(np.mean([result[f"{n}.physics_bound_steps_per_s"] for n in names])), 1
    )
    result["ratio"] = round(float(np.mean([result[f"{n}.ratio"] for n in names])), 3)
    result["target_ratio"] = 0.8
    return result
