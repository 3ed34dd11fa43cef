# usage: sr_margin_probe.py [N_CASES]: does a joint-limit margin early in a handwheel episode tell which
# S_R tilt turns the wheel furthest? The probe's fixed tilts (sr_posture_probe.py) with the no-cut force
# rule on the paper's cases; per case the tilt with the largest margin (0.98 - max |normalised q|, the
# distance to the env's joint-limit threshold) at 30, 60 and 90 deg turned, or summed over the whole
# episode, against the tilt that turned furthest. A reward paying for that margin step by step would
# pay for the first pick.
import json, sys
import gymnasium as gym
import numpy as np
import swrl_rlpd  # noqa: F401
from swrl_rlpd.envs import observation as layout
from swrl_rlpd.envs.cases import load_cases
from tilted_rule import TiltedNoCutRule  # this folder's

TILTS = [(0.0, 0.0), (0.3, 0.0), (-0.3, 0.0), (0.0, 0.3)]


def episode(env, policy, case, seed):
    """(turned deg per step, margin per step)"""
    obs, info = env.reset(seed=seed, options={"case": case})
    policy.reset()
    threshold = env.unwrapped.config.joint_limit_threshold
    start, turned, margin = info["joint_pos"], [0.0], [threshold - np.abs(obs[-1][layout.Q_NORM]).max()]
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        done = terminated or truncated
        turned.append(np.degrees(abs(info["joint_pos"] - start)))
        margin.append(threshold - np.abs(obs[-1][layout.Q_NORM]).max())
    return np.array(turned), np.array(margin)


def margin_at(turned, margin, deg):
    """the margin when the wheel first reached `deg`; -inf where it never did"""
    reached = np.flatnonzero(turned >= deg)
    return float(margin[reached[0]]) if reached.size else -np.inf


n = int(sys.argv[1]) if len(sys.argv) > 1 else 120
folder = "results/manual_nocut_valves/handwheel/eval/handwheel/manual"
cases = load_cases(f"{folder}/cases.json", "handwheel")[:n]
env = gym.make("swrl_rlpd/HandwheelValve-v0")
final = np.zeros((len(cases), len(TILTS)))
scores = {f"margin at {d} deg": np.zeros_like(final) for d in (30, 60, 90)} | {"margin summed over the episode": np.zeros_like(final)}
for i, case in enumerate(cases):
    for j, tilt in enumerate(TILTS):
        turned, margin = episode(env, TiltedNoCutRule(env, tilt), case, i)
        final[i, j] = turned[-1]
        for d in (30, 60, 90):
            scores[f"margin at {d} deg"][i, j] = margin_at(turned, margin, d)
        scores["margin summed over the episode"][i, j] = margin.sum()
best = final.argmax(1)
print(json.dumps({"cases": len(cases), "tilts_rad": TILTS, "turned_mean_deg_per_tilt": final.mean(0).round(1).tolist(),
                  "best_tilt_per_case_mean_deg": round(float(final.max(1).mean()), 1)}))
for name, score in scores.items():
    pick = score.argmax(1)
    print(json.dumps({"pick": name, "picks_the_furthest_tilt": round(float((pick == best).mean()), 3),
                      "turned_mean_deg_of_pick": round(float(final[np.arange(len(cases)), pick].mean()), 1)}))
