# usage: pf_choices.py CHECKPOINT METHOD ENV_ID N CASES_JSON: how often the policy picks each delta-F
# index, deterministically, over the first N cases of CASES_JSON (case i reset with seed i, as eval does),
# over all steps and over the first 20 steps of each episode.
import collections
import sys

import gymnasium as gym

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.envs.cases import load_cases
from swrl_rlpd.eval.evaluate import PolicySpec, make_policy, policy_env_kwargs

checkpoint, method, env_id, n, cases_json = sys.argv[1:6]
spec = PolicySpec(method, env_id, checkpoint)
env = gym.make(env_id, **policy_env_kwargs(spec, {}))
policy = make_policy(spec, env)
every, first = collections.Counter(), collections.Counter()
for i, case in enumerate(load_cases(cases_json, env.unwrapped.object_name)[: int(n)]):
    obs, _ = env.reset(seed=i, options={"case": case})
    policy.reset()
    for t in range(100_000):
        action = policy.act(obs)
        every[int(action["force"])] += 1
        first[int(action["force"])] += t < 20
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
print("deltas", env.unwrapped.force_deltas, "all steps", dict(sorted(every.items())),
      "first 20 steps", dict(sorted(first.items())))
