"""The evaluation case sets: fixed lists of feasible cases per object, reproducible from a seed.

An evaluation set holds only feasible cases: candidates are drawn in order from the seed's
generator and kept when their start passes `grasp.usable_start` (the test the env applies to its
own random draws) under the default `EnvConfig`, so no method is scored on a case that ends on a
joint limit at its first step. Deciding that needs a live env, which is why the sets live with
evaluation and not with the case definitions (`swrl_rlpd.envs.cases`), which the env itself reads.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from swrl_rlpd.envs.articulated_env import ArticulatedEnv
from swrl_rlpd.envs.cases import make_case, sample_case
from swrl_rlpd.envs.grasp import usable_start
from swrl_rlpd.envs.objects import get_object
from swrl_rlpd.envs.observation import Q_NORM

MAX_CANDIDATES_PER_CASE = 20  # draws tried for one feasible case before giving up (as the env's MAX_DRAWS)


def is_feasible(env, case: dict) -> bool:
    """Whether `case` starts usably in `env` (an ArticulatedEnv): its grasp holds and the arm starts
    below the near-limit threshold (`grasp.usable_start`, the test of the env's random draws)."""
    obs, info = env.reset(options={"case": case})
    return usable_start(info["n_finger_contacts"], obs[-1, Q_NORM], env.config.min_finger_contacts,
                        env.near_limit_threshold)


def evaluation_cases(object_name: str, spec: str | int = "paper", seed: int = 0) -> list[dict]:
    """The evaluation cases of one object, all feasible (see the module docstring).

    spec="paper": the paper's sets. Handwheel and lever: 120 cases drawn from the full ranges
    (position, orientation, size, friction loss and damping vary together). Door: 10 cases with
    the friction loss evenly spaced over its range, the rest at the defaults. Drawer: 10 cases
    cycling through drawers 1-4, the other keys drawn from their ranges.
    spec=N (an int): N cases drawn from the full ranges.
    Each set is computed once per process (one reset per candidate, ~0.03 s) and then cached.
    """
    decl = get_object(object_name)
    if spec != "paper" and (isinstance(spec, bool) or not isinstance(spec, (int, np.integer)) or spec < 1):
        raise ValueError(f"spec must be 'paper' or a positive number of cases, got {spec!r}")
    key = "paper" if spec == "paper" else int(spec)
    return [dict(case) for case in _feasible_cases(decl.name, key, int(seed))]


@lru_cache(maxsize=None)
def _feasible_cases(name: str, spec: str | int, seed: int) -> tuple[dict, ...]:
    decl = get_object(name)
    env = ArticulatedEnv(name)
    try:
        if spec == "paper" and name == "door":
            lo, hi = decl.ranges["frictionloss"]
            cases = [make_case(decl, {"frictionloss": float(f)}) for f in np.linspace(lo, hi, decl.paper_cases)]
            infeasible = [case["frictionloss"] for case in cases if not is_feasible(env, case)]
            if infeasible:
                raise RuntimeError(f"door evaluation cases with friction loss {infeasible} do not start usably")
            return tuple(cases)
        rng = np.random.default_rng(seed)
        count = decl.paper_cases if spec == "paper" else spec
        cases = []
        for i in range(count):
            for _ in range(MAX_CANDIDATES_PER_CASE):
                case = sample_case(decl, rng)
                if spec == "paper" and name == "drawer":
                    case["drawer"] = i % 4 + 1  # cycle through drawers 1-4
                if is_feasible(env, case):
                    cases.append(case)
                    break
            else:
                raise RuntimeError(
                    f"no feasible {name} case in {MAX_CANDIDATES_PER_CASE} draws (seed {seed}, case {i}): "
                    "check the object's ranges and the grasp set-up"
                )
        return tuple(cases)
    finally:
        env.close()
