"""`swrl-rlpd bench env`: policy steps/s of each SwRL env against the physics bound, in one run.

The bound is raw `mj_step` on the same compiled scene from the same grasped state, divided by the
ticks per policy step: what an env with free control, rewards and observations would reach.
Actions come from a velocity-band rule (force up below the band, down above it, S_R held) so the
object articulates as in a real episode; choosing them and resetting (which compiles a new scene)
happen outside the clock.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from swrl_rlpd.envs.articulated_env import ArticulatedEnv, EnvConfig
from swrl_rlpd.envs.registration import ENV_IDS


def _env_rate(env: ArticulatedEnv, steps: int) -> float:
    _, info = env.reset(seed=0)
    lo, hi = env.velocity_band
    hold = np.zeros(env.n_redundant, dtype=np.float32)
    elapsed = 0.0
    for _ in range(steps):
        velocity = info["joint_vel_estimate"]
        action = {"force": 0 if velocity < lo else (2 if velocity > hi else 1), "redundant": hold}
        start = time.perf_counter()
        _, _, terminated, truncated, info = env.step(action)
        elapsed += time.perf_counter() - start
        if terminated or truncated:
            _, info = env.reset()
    return steps / elapsed


def _physics_rate(env: ArticulatedEnv, ticks: int) -> float:
    env.reset(seed=0)
    model, data = env.model, mujoco.MjData(env.model)
    mujoco.mj_copyData(data, model, env.data)  # the grasped state, last torques held
    start = time.perf_counter()
    mujoco.mj_step(model, data, nstep=ticks)
    return ticks / (time.perf_counter() - start)


def run(quick: bool = False) -> dict:
    steps = 300 if quick else 1500
    result: dict = {}
    ratios = []
    for env_id, name in ENV_IDS.items():
        env = ArticulatedEnv(name, config=EnvConfig(randomise=False))
        env_rate = _env_rate(env, steps)
        bound = _physics_rate(env, steps * env.config.policy_ticks) / env.config.policy_ticks
        env.close()
        result[f"{name}.env_steps_per_s"] = round(env_rate, 1)
        result[f"{name}.physics_bound_steps_per_s"] = round(bound, 1)
        result[f"{name}.ratio"] = round(env_rate / bound, 3)
        ratios.append(env_rate / bound)
    result["env_steps_per_s"] = round(float(np.mean([result[f"{n}.env_steps_per_s"] for n in ENV_IDS.values()])), 1)
    result["physics_bound_steps_per_s"] = round(
        float(np.mean([result[f"{n}.physics_bound_steps_per_s"] for n in ENV_IDS.values()])), 1
    )
    result["ratio"] = round(float(np.mean(ratios)), 3)
    result["target_ratio"] = 0.8
    return result
