# usage: sr_posture_probe.py OBJECT ENV_ID: how much room the S_R subspace leaves the no-cut force rule.
# The force is the Manual rule without its near-limit cut (manual-nocut); the S_R rotation offsets are
# driven by a PD loop to one fixed tilt per run (a probe, not a method: no tilt is chosen per case). On
# the same cases and seeds as the shipped evaluations (case i reset with seed i); RMP against Manual.
import json, sys
import gymnasium as gym
import numpy as np
import swrl_rlpd  # noqa: F401
from swrl_rlpd.envs.cases import load_cases
from swrl_rlpd.eval import metrics
from swrl_rlpd.eval.evaluate import run_episode
from tilted_rule import TiltedNoCutRule  # this folder's

TILTS = [(0.0, 0.0), (0.3, 0.0), (-0.3, 0.0), (0.0, 0.3), (0.0, -0.3), (0.5, 0.0), (-0.5, 0.0)]

obj, env_id = sys.argv[1], sys.argv[2]
folder = f"results/manual_nocut_valves/{obj}/eval/{obj}/manual"
cases = load_cases(f"{folder}/cases.json", obj)
manual = np.array([c["articulated"] for c in json.load(open(f"{folder}/results.json"))["per_case"]])
env = gym.make(env_id)
best = np.full(len(cases), -np.inf)
for tilt in TILTS:
    policy = TiltedNoCutRule(env, tilt)
    per_case = [run_episode(env, policy, case, i)[0] for i, case in enumerate(cases)]
    art = np.array([c["articulated"] for c in per_case])
    best = np.maximum(best, art)
    terms = {}
    for c in per_case:
        terms[c["termination"]] = terms.get(c["termination"], 0) + 1
    print(json.dumps({"object": obj, "tilt_rad": tilt, "articulated_mean_deg": float(art.mean()),
                      "rmp_mean": float(np.mean(metrics.rmp(art, manual))), "terminations": terms}), flush=True)
print(json.dumps({"object": obj, "tilt_rad": "best of the above per case", "articulated_mean_deg": float(best.mean()),
                  "rmp_mean": float(np.mean(metrics.rmp(best, manual)))}))
