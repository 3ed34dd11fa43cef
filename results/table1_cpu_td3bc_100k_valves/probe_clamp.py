# usage: probe_clamp.py OBJECT ENV_ID CLAMP METHOD: a shipped SwRL checkpoint on the same 120 cases with the S_R
# rotation offsets clamped at CLAMP rad (EnvConfig.max_rot_offset, trained at 0.6) at evaluation only: a probe, not a result
import json, sys
import numpy as np
from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.envs.cases import load_cases
from swrl_rlpd.eval import metrics
from swrl_rlpd.eval.evaluate import PolicySpec, evaluate_cases
obj, env_id, clamp, method = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
root = f"results/table1_cpu_td3bc_100k_valves/{obj}/{obj}"
manual = json.load(open(f"{root}/swrl/eval/{obj}/manual/results.json"))["per_case"]
cases = load_cases(f"{root}/swrl/eval/{obj}/manual/cases.json", obj)
per_case, _ = evaluate_cases(PolicySpec(method, env_id, f"{root}/swrl/checkpoint"), cases, 1, 0,
                             {"config": EnvConfig(max_rot_offset=clamp)})
art = np.array([c["articulated"] for c in per_case]); man = np.array([c["articulated"] for c in manual])
rmp = metrics.rmp(list(art), man)
terms = {}
for c in per_case: terms[c["termination"]] = terms.get(c["termination"], 0) + 1
print(json.dumps({"object": obj, "method": method, "clamp_rad": clamp, "articulated_mean_deg": float(art.mean()),
                  "rmp_mean": float(np.mean(rmp)), "terminations": terms}))
