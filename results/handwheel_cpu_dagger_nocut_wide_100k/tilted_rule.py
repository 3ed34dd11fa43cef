"""The probes' S_R stand-in: the Manual force rule without its near-limit cut, with a PD loop
driving the S_R rotation offsets to one fixed tilt (a probe, not a method: nothing is chosen per case)."""
import numpy as np
from swrl_rlpd.policies.manual import ManualPolicy


class TiltedNoCutRule(ManualPolicy):
    def __init__(self, env, tilt):
        super().__init__(env, near_limit_cut=False)
        self.base, self.tilt = env.unwrapped, np.asarray(tilt)  # its planner is built at reset

    def act(self, obs):
        action = super().act(obs)
        planner = self.base.planner
        offset, rate = np.asarray(planner.offset), np.asarray(planner.rate)
        action["redundant"] = np.clip(4.0 * (self.tilt - offset) - 3.0 * rate, -1, 1).astype(np.float32)
        return action
