# usage: sr_late_tilt_probe.py TRIGGER [TILT_GAMMA TILT_BETA]: does the S_R tilt that pays (+0.3 rad
# about the handle's bar axis, sr_posture_probe.py) pay when it is taken only once a joint nears its
# limit? A policy whose critic sees ~100 steps ahead (gamma 0.99) can learn a reaction to an
# approaching limit, not a choice made 600 steps before it. The no-cut force rule; the S_R offsets
# held at 0 until the newest frame's max |normalised q| first exceeds TRIGGER, then driven to the tilt
# (the probe's PD loop). The paper's 120 handwheel cases, seeds as the shipped evaluations.
import json, sys
import gymnasium as gym
import numpy as np
import swrl_rlpd  # noqa: F401
from swrl_rlpd.envs import observation as layout
from swrl_rlpd.envs.cases import load_cases
from swrl_rlpd.eval import metrics
from swrl_rlpd.eval.evaluate import run_episode
from tilted_rule import TiltedNoCutRule  # this folder's


class LateTiltedNoCutRule(TiltedNoCutRule):
    def __init__(self, env, tilt, trigger):
        super().__init__(env, (0.0, 0.0))
        self.late_tilt, self.trigger = np.asarray(tilt), trigger

    def reset(self):
        super().reset()
        self.tilt = np.zeros(2)

    def act(self, obs):
        if np.abs(np.asarray(obs)[-1][layout.Q_NORM]).max() > self.trigger:
            self.tilt = self.late_tilt  # latched for the rest of the episode
        return super().act(obs)


trigger = float(sys.argv[1])
tilt = (float(sys.argv[2]), float(sys.argv[3])) if len(sys.argv) > 3 else (0.3, 0.0)
folder = "results/manual_nocut_valves/handwheel/eval/handwheel/manual"
cases = load_cases(f"{folder}/cases.json", "handwheel")
manual = np.array([c["articulated"] for c in json.load(open(f"{folder}/results.json"))["per_case"]])
env = gym.make("swrl_rlpd/HandwheelValve-v0")
policy = LateTiltedNoCutRule(env, tilt, trigger)
per_case = [run_episode(env, policy, case, i)[0] for i, case in enumerate(cases)]
art = np.array([c["articulated"] for c in per_case])
terms = {}
for c in per_case:
    terms[c["termination"]] = terms.get(c["termination"], 0) + 1
print(json.dumps({"trigger_max_abs_q_norm": trigger, "tilt_rad": tilt, "articulated_mean_deg": float(art.mean()),
                  "rmp_mean": float(np.mean(metrics.rmp(art, manual))), "terminations": terms}), flush=True)
