# usage: python results/random_force_drift/random_force.py > results/random_force_drift/random_force.txt
# The cause 2 measured on the task itself, no learning: a uniform random force policy (S_R
# held at 0) on each object's default case, under the authors' force deltas (+0.1, 0, -0.1, -1; the
# env's default) and the paper's printed ones (+0.1, 0, -0.1, +1), both x 5 N per policy step.
import numpy as np

from swrl_rlpd.envs.articulated_env import ArticulatedEnv, EnvConfig

for deltas in [(0.1, 0.0, -0.1, -1.0), (0.1, 0.0, -0.1, 1.0)]:
    for name in ["handwheel", "lever", "door", "drawer"]:
        env = ArticulatedEnv(name, config=EnvConfig(randomise=False, force_deltas=deltas))
        rng = np.random.default_rng(0)
        env.reset(seed=0)
        forces, in_band = [], 0
        while True:
            action = {"force": int(rng.integers(len(deltas))), "redundant": np.zeros(env.n_redundant, np.float32)}
            _, _, terminated, truncated, info = env.step(action)
            forces.append(info["force"])
            in_band += info["reward_sk"] == 1.0
            if terminated or truncated:
                break
        moved = np.degrees(info["joint_pos"]) if name != "drawer" else info["joint_pos"]
        unit = "m" if name == "drawer" else "deg"
        print(f"deltas {deltas} {name}: mean force {np.mean(forces):.2f} N, steps {len(forces)}, "
              f"R_SK {in_band}, moved {moved:.3g} {unit}, ended by {info['termination']}")
