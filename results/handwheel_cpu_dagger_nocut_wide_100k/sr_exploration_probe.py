# usage: sr_exploration_probe.py RUN [N]: how far a trained SwRL policy's acting noise carries the S_R
# rotation offsets, with white noise (TQC's, noise_beta 0) and with pink noise (noise_beta 1), on the
# first N (default 30) of its shipped evaluation cases, every action sampled (as in training; torch
# seeded with the case index). Prints, per noise, the mean final |offset| per S_R component and the
# fraction of steps with |offset| > 0.05 rad and at the clamp: does pink noise visit the tilts?
import dataclasses, json, sys
import gymnasium as gym
import numpy as np
import torch
import swrl_rlpd  # noqa: F401
from swrl_rlpd.envs.cases import load_cases
from swrl_rlpd.eval.evaluate import PolicySpec, make_policy, policy_env_kwargs

run, n = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 30
env_id = "swrl_rlpd/HandwheelValve-v0"
cases = load_cases(f"{run}/eval/handwheel/manual/cases.json", "handwheel")[:n]
spec = PolicySpec("swrl", env_id, f"{run}/checkpoint", stochastic=True)
env = gym.make(env_id, **policy_env_kwargs(spec, {}))
policy = make_policy(spec, env)
sr = policy.agents["sr"]
clamp = env.unwrapped.config.max_rot_offset
for beta in (0.0, 1.0):
    sr.config = dataclasses.replace(sr.config, noise_beta=beta)
    final, tilted, at_clamp, steps = [], 0, 0, 0
    for i, case in enumerate(cases):
        torch.manual_seed(i)
        obs, _ = env.reset(seed=i, options={"case": case})
        policy.reset()
        done = False
        while not done:
            obs, _, terminated, truncated, _ = env.step(policy.act(obs))
            offset = np.abs(np.asarray(env.unwrapped.planner.offset))
            tilted += int(offset.max() > 0.05)
            at_clamp += int(offset.max() >= clamp - 1e-6)
            steps += 1
            done = terminated or truncated
        final.append(offset.copy())
    print(json.dumps({"run": run, "noise_beta": beta, "cases": len(cases),
                      "final_abs_offset_mean_rad": np.round(np.mean(final, 0), 3).tolist(),
                      "steps_tilted_over_0.05_rad": round(tilted / steps, 3), "steps_at_clamp": round(at_clamp / steps, 3)}))
