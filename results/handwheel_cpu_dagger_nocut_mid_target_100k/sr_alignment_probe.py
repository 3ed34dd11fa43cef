# usage: sr_alignment_probe.py: does R_SR pay for what the metric counts? The no-cut force rule with the
# S_R rotations held at one of five fixed tilts (the posture probe's PD loop,
# ../handwheel_cpu_dagger_nocut_wide_100k/tilted_rule.py), in the env as `cpu-dagger-nocut-mid` trains
# (R_SR gated by progress, 0.3 rad clamp), on the paper's 120 handwheel cases. Per tilt: the mean
# articulated angle, episode length and returns; across tilts, per case, how the change in articulated
# angle follows the change in length and in the R_SR return, and how much of it the longer episode
# explains at the tilt-0 episode's own speed.
import sys
import gymnasium as gym
import numpy as np
sys.path.insert(0, "results/handwheel_cpu_dagger_nocut_wide_100k")
import swrl_rlpd  # noqa: F401
from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.envs.cases import load_cases
from swrl_rlpd.eval.evaluate import run_episode
from tilted_rule import TiltedNoCutRule  # noqa: E402

TILTS = [(0.0, 0.0), (0.3, 0.0), (-0.3, 0.0), (0.0, 0.3), (0.0, -0.3)]
folder = "results/manual_nocut_valves/handwheel/eval/handwheel/manual"
cases = load_cases(f"{folder}/cases.json", "handwheel")
env = gym.make("swrl_rlpd/HandwheelValve-v0", config=EnvConfig(sr_alive="progress", max_rot_offset=0.3))
runs = {t: [run_episode(env, TiltedNoCutRule(env, t), c, i)[0] for i, c in enumerate(cases)] for t in TILTS}
A, S, R, K = (np.array([[c[key] for c in runs[t]] for t in TILTS]) for key in ("articulated", "steps", "return_sr", "return_sk"))
for i, t in enumerate(TILTS):
    print(f"tilt {t}: articulated {A[i].mean():.1f} deg, {S[i].mean():.0f} steps, R_SR {R[i].mean():.1f}, R_SK {K[i].mean():.1f}")
dA, dS, dR = A[1:] - A[0], S[1:] - S[0], R[1:] - R[0]
print(f"per case, against tilt 0: corr(d articulated, d steps) {np.corrcoef(dA.ravel(), dS.ravel())[0, 1]:.2f}, "
      f"corr(d articulated, d R_SR return) {np.corrcoef(dA.ravel(), dR.ravel())[0, 1]:.2f}")
longer = dS * (A[0] / np.maximum(S[0], 1))  # what the extra steps give at the tilt-0 episode's speed
for i, t in enumerate(TILTS[1:]):
    print(f"tilt {t}: {dA[i].mean():+.1f} deg, of which {longer[i].mean():+.1f} from a longer episode, "
          f"{dA[i].mean() - longer[i].mean():+.1f} from turning faster")
