"""Per-episode cases (the object's parameters): defaults, random draws, checked overrides, JSON.

A case is a dict with exactly the object's case keys (`ObjectDecl.case_keys`, a fixed order).
Training episodes draw each key uniformly from its range with the env's seeded generator. The
evaluation sets, which need a live env to keep only feasible cases, live in `swrl_rlpd.eval.cases`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from swrl_rlpd.envs.objects import ObjectDecl, get_object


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
