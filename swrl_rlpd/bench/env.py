"""`swrl-rlpd bench env`: policy steps/s of each SwRL env against the physics bound, in one run.

Method, per object (its default case, so every round compiles the same scene):
- Rounds: each resets the env (off the clock) and runs up to `steps` policy steps of one
  articulating episode. Actions come from the Manual rule (policies/manual.py), chosen off the
  clock, so the object moves as in a real episode.
- Side by side, same states: before each env step the full integration state (qpos, qvel, ctrl,
  warm start, ...) is saved; right after the episode, a second MjData of the same model is set to
  each saved state in turn and advanced by the policy step's ticks with plain `mj_step` (the
  torques held at their last value, no controller, no Python in between). Env and physics thus
  alternate round by round on the same scene and states, so the bound runs with warm caches, as
  physics alone would (step-by-step alternation evicts each side's data from the caches:
  docs/design_notes.md).
- Clock: CPU time of the measuring thread (`time.thread_time`), which leaves out time spent waiting
  for a core on a busy machine; both sides pay the same timer calls.
- Figures: each object reports its median round (by ratio), so one disturbed round cannot move
  it: env steps/s, the bound (physics ticks/s / ticks per policy step) and their ratio;
  `<name>.ratio_min` / `ratio_max` are the extremes over the rounds, i.e. the noise of one run.
  The top-level figures are means over the objects.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from swrl_rlpd.envs.articulated_env import ArticulatedEnv, EnvConfig
from swrl_rlpd.envs.registration import ENV_IDS
from swrl_rlpd.policies.manual import ManualPolicy

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION  # includes ctrl and the solver's warm start
TARGET_RATIO = 0.8


def _round(env: ArticulatedEnv, steps: int) -> tuple[int, float, float]:
    """(policy steps, env seconds, physics seconds) of one episode and its physics replay."""
    obs, _ = env.reset(seed=0)  # compiles this round's model; the replay data must belong to it
    model, data, ticks = env.model, env.data, env.config.policy_ticks
    states = np.zeros((steps, mujoco.mj_stateSize(model, _STATE)))
    policy = ManualPolicy(env)
    clock = time.thread_time
    env_time, n = 0.0, 0
    while n < steps:
        mujoco.mj_getState(model, data, states[n], _STATE)
        action = policy.act(obs)
        start = clock()
        obs, _, terminated, truncated, _ = env.step(action)
        env_time += clock() - start
        n += 1
        if terminated or truncated:
            break
    replay = mujoco.MjData(model)
    physics_time = 0.0
    for state in states[:n]:
        mujoco.mj_setState(model, replay, state, _STATE)
        start = clock()
        mujoco.mj_step(model, replay, nstep=ticks)
        physics_time += clock() - start
    return n, env_time, physics_time


def _measure(name: str, steps: int, rounds: int) -> dict:
    env = ArticulatedEnv(name, config=EnvConfig(randomise=False))
    results = sorted((physics / env_time, n, env_time, physics) for n, env_time, physics in
                     (_round(env, steps) for _ in range(rounds)))
    env.close()
    ratio, n, env_time, physics_time = results[len(results) // 2]
    return {
        f"{name}.env_steps_per_s": round(n / env_time, 1),
        f"{name}.physics_bound_steps_per_s": round(n / physics_time, 1),  # a bound step = policy_ticks ticks
        f"{name}.ratio": round(ratio, 3),
        f"{name}.ratio_min": round(results[0][0], 3),
        f"{name}.ratio_max": round(results[-1][0], 3),
    }


def run(quick: bool = False) -> dict:
    steps, rounds = (100, 3) if quick else (300, 7)  # odd: the median round is one round
    names = list(ENV_IDS.values())
    result: dict = {}
    for name in names:
        result.update(_measure(name, steps, rounds))
    for key in ("env_steps_per_s", "physics_bound_steps_per_s", "ratio"):
        result[key] = round(float(np.mean([result[f"{n}.{key}"] for n in names])), 3 if key == "ratio" else 1)
    result["target_ratio"] = TARGET_RATIO
    result["steps_per_round"], result["rounds"] = steps, rounds
    return result
