"""Per-episode cases (the object's parameters) and the evaluation case sets.

A case is a dict with exactly the object's case keys (`ObjectDecl.case_keys`, a fixed order).
Training episodes draw each key uniformly from its range with the env's seeded generator; the
evaluation sets are fixed lists, reproducible from their seed and storable as JSON. An evaluation set
holds only feasible cases: candidates are drawn in order from the seed's generator and kept when
their start passes `grasp.usable_start` (the test the env applies to its own random draws) under the
default `EnvConfig`, so no method is scored on a case that ends on a joint limit at its first step.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

from swrl_rlpd.envs.objects import ObjectDecl, get_object

PAPER_CASE_COUNTS = {"handwheel": 120, "lever": 120, "door": 10, "drawer": 10}
MAX_CANDIDATES_PER_CASE = 20  # draws tried for one feasible case before giving up (as the env's MAX_DRAWS)


def default_case(decl: ObjectDecl) -> dict:
    return {key: decl.defaults[key] for key in decl.case_keys}


def sample_case(decl: ObjectDecl, rng: np.random.Generator) -> dict:
    case = {}
    for key, (lo, hi) in decl.ranges.items():
        if key in decl.integer_keys:
            case[key] = int(rng.integers(int(lo), int(hi) + 1))
        else:
            case[key] = float(rng.uniform(lo, hi)) if hi > lo else float(lo)
    return case


def make_case(decl: ObjectDecl, overrides: dict) -> dict:
    """The default case with `overrides` applied; unknown keys or values outside the ranges fail."""
    if not isinstance(overrides, dict):
        raise ValueError(f"a case must be a dict of {list(decl.case_keys)}, got {type(overrides).__name__}")
    unknown = sorted(set(overrides) - set(decl.case_keys))
    if unknown:
        raise ValueError(f"unknown case keys {unknown} for {decl.name}; valid keys: {list(decl.case_keys)}")
    case = default_case(decl)
    for key, value in overrides.items():
        lo, hi = decl.ranges[key]
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"case[{key!r}] must be a number, got {value!r}") from None
        if not np.isfinite(number) or not lo - 1e-9 <= number <= hi + 1e-9:
            raise ValueError(f"case[{key!r}] = {value!r} is outside the {decl.name} range [{lo}, {hi}]")
        if key in decl.integer_keys:
            if number != int(number):
                raise ValueError(f"case[{key!r}] must be an integer, got {value!r}")
            case[key] = int(number)
        else:
            case[key] = number
    return case


def is_feasible(env, case: dict) -> bool:
    """Whether `case` starts usably in `env` (an ArticulatedEnv): its grasp holds and the arm starts
    below the near-limit threshold (`grasp.usable_start`, the test of the env's random draws)."""
    from swrl_rlpd.envs.grasp import usable_start
    from swrl_rlpd.envs.observation import Q_NORM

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
    from swrl_rlpd.envs.articulated_env import ArticulatedEnv  # the env imports this module

    decl = get_object(name)
    env = ArticulatedEnv(name)
    try:
        if spec == "paper" and name == "door":
            lo, hi = decl.ranges["frictionloss"]
            cases = [make_case(decl, {"frictionloss": float(f)}) for f in np.linspace(lo, hi, PAPER_CASE_COUNTS[name])]
            infeasible = [case["frictionloss"] for case in cases if not is_feasible(env, case)]
            if infeasible:
                raise RuntimeError(f"door evaluation cases with friction loss {infeasible} do not start usably")
            return tuple(cases)
        rng = np.random.default_rng(seed)
        count = PAPER_CASE_COUNTS[name] if spec == "paper" else spec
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


def save_cases(path: str | Path, object_name: str, cases: list[dict]) -> None:
    decl = get_object(object_name)
    checked = [make_case(decl, case) for case in cases]
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps({"object": decl.name, "cases": checked}, indent=1) + "\n")


def load_cases(path: str | Path, object_name: str | None = None) -> list[dict]:
    """The cases saved by `save_cases`; `object_name`, if given, must match the file's."""
    try:
        data = json.loads(Path(path).read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path} is not valid JSON ({err}); it should be a cases.json written by `swrl-rlpd eval`") from err
    if not isinstance(data, dict) or "object" not in data or "cases" not in data:
        raise ValueError(f"{path} is not a case file (expected {{'object': ..., 'cases': [...]}})")
    if object_name is not None and data["object"] != object_name:
        raise ValueError(f"{path} holds {data['object']} cases, not {object_name} cases")
    decl = get_object(data["object"])
    return [make_case(decl, case) for case in data["cases"]]
