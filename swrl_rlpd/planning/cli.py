"""`swrl-rlpd plan --env ID --cases N|paper|FILE --attempts A --time-limit S --out RUN`: the CBiRRT
baseline (baseline.py), written to RUN/eval/<object>/cbirrt/ beside Manual on the same cases.

OMPL is the `planning` extra; the command says so when it is missing instead of breaking the CLI.
"""

from __future__ import annotations

import argparse
import json
import math

import gymnasium as gym

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.envs.cases import make_case
from swrl_rlpd.envs.objects import get_object
from swrl_rlpd.eval.cli import parse_cases
from swrl_rlpd.eval.evaluate import eval_dir, object_name


def _run(args: argparse.Namespace) -> int:
    try:
        from swrl_rlpd.planning import baseline
    except ModuleNotFoundError as err:
        if err.name != "ompl":
            raise
        raise ValueError("the planning baseline needs OMPL: pip install -e '.[planning]' (make install does)") from err
    if args.attempts < 1:
        raise ValueError(f"--attempts must be >= 1, got {args.attempts}")
    if not args.time_limit > 0:
        raise ValueError(f"--time-limit must be > 0 s, got {args.time_limit}")
    try:
        env = gym.make(args.env)
    except gym.error.Error as err:
        raise ValueError(f"--env {args.env}: {err}") from err
    name = object_name(env)
    cases = [make_case(get_object(name), c) for c in parse_cases(args.cases, name, args.case_seed)]
    target = None
    if args.target is not None:
        target = args.target if get_object(name).joint_type == "slide" else math.radians(args.target)
    planner = baseline.PlannerConfig(time_limit=args.time_limit, target=target, simplify_time=args.simplify_time)
    config = {"env": args.env, "cases": args.cases, "case_seed": args.case_seed}
    summary = baseline.run(env, args.env, cases, args.attempts, planner, baseline.ExecutionConfig(), args.out,
                           seed=args.seed, config=config)
    print(json.dumps(summary))
    print(f"results: {eval_dir(args.out, name, baseline.METHOD)}")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("plan", help="the CBiRRT planning baseline (OMPL), executed and measured against Manual")
    parser.add_argument("--env", default="swrl_rlpd/HandwheelValve-v0", help="SwRL env id")
    parser.add_argument("--cases", default="paper", help="'paper', N (cases drawn from the ranges) or a cases.json")
    parser.add_argument("--case-seed", type=int, default=0, help="seed of the case generator")
    parser.add_argument("--seed", type=int, default=0, help="case i is reset with seed + i")
    parser.add_argument("--attempts", type=int, default=10, help="planning attempts per case")
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds of planning per attempt")
    parser.add_argument("--target", type=float, default=None,
                        help="goal: the object joint this far past its start (deg, or m for the drawer); "
                             "default: as far as an IK continuation along the joint reaches")
    parser.add_argument("--simplify-time", type=float, default=1.0, help="seconds of path simplification (0: none)")
    parser.add_argument("--out", required=True, help="run folder: results go to OUT/eval/<object>/cbirrt/")
    parser.set_defaults(func=_run)
