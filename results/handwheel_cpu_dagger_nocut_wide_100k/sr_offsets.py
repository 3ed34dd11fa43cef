# usage: sr_offsets.py RUN METHOD OBJECT: where a trained policy carries the S_R rotation offsets on
# the same cases and seeds as its shipped evaluation (case i reset with seed i, deterministic actions).
# Prints, per S_R component, the mean and the spread of the offset at the end of the episodes, and
# the fraction of steps with |offset| > 0.05 rad: did the S_R policy learn a tilt, and which?
import json, sys
import gymnasium as gym
import numpy as np
import swrl_rlpd  # noqa: F401
from swrl_rlpd.envs.cases import load_cases
from swrl_rlpd.eval.evaluate import PolicySpec, make_policy, policy_env_kwargs

run, method, obj = sys.argv[1], sys.argv[2], sys.argv[3]
env_id = {"handwheel": "swrl_rlpd/HandwheelValve-v0", "lever": "swrl_rlpd/LeverValve-v0"}[obj]
cases = load_cases(f"{run}/eval/{obj}/manual/cases.json", obj)
spec = PolicySpec(method, env_id, f"{run}/checkpoint")
env = gym.make(env_id, **policy_env_kwargs(spec, {}))
policy = make_policy(spec, env)
final, tilted, steps = [], 0, 0
for i, case in enumerate(cases):
    obs, _ = env.reset(seed=i, options={"case": case})
    policy.reset()
    done = False
    while not done:
        obs, _, terminated, truncated, _ = env.step(policy.act(obs))
        offset = np.asarray(env.unwrapped.planner.offset)
        tilted += int(np.abs(offset).max() > 0.05)
        steps += 1
        done = terminated or truncated
    final.append(offset.copy())
final = np.array(final)
names = env.unwrapped.subspaces.names(env.unwrapped.subspaces.redundant)
print(json.dumps({"run": run, "method": method, "components": names, "final_offset_mean_rad": final.mean(0).round(3).tolist(),
                  "final_offset_std_rad": final.std(0).round(3).tolist(), "steps_tilted_over_0.05_rad": round(tilted / steps, 3),
                  "clamp_rad": env.unwrapped.config.max_rot_offset}))
