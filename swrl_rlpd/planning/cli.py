"""`swrl-rlpd plan --env ID --cases N|paper|FILE --attempts A --time-limit S --out RUN`: the CBiRRT
baseline (baseline.py), written to RUN/eval/<object>/cbirrt/ beside Manual on the same cases; the
same as `swrl-rlpd eval --run RUN --method cbirrt`.

OMPL is the `planning` extra; the command says so when it is missing instead of breaking the CLI.
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.config import add_dataclass_args, dataclass_from_args
from swrl_rlpd.eval.cli import parse_cases
from swrl_rlpd.eval.evaluate import eval_dir, object_name
from swrl_rlpd.planning import baseline_module
from swrl_rlpd.planning.options import PlanOptions


def _run(args: argparse.Namespace) -> int:
    options = dataclass_from_args(PlanOptions, args)
    baseline = baseline_module()
    try:
        env = gym.make(args.env)
    except gym.error.Error as err:
        raise ValueError(f"--env {args.env}: {err}") from err
    name = object_name(env)
    env.close()
    cases = parse_cases(args.cases, name, args.case_seed)
    config = {"cases": args.cases, "case_seed": args.case_seed}
    result = baseline.evaluate(args.out, args.env, cases, options, seed=args.seed, config=config)
    print(json.dumps(result["summary"]))
    print(f"results: {eval_dir(args.out, name, baseline.METHOD)}")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("plan", help="the CBiRRT planning baseline (OMPL), executed and measured against Manual")
    parser.add_argument("--env", default="swrl_rlpd/HandwheelValve-v0", help="SwRL env id")
    parser.add_argument("--cases", default="paper", help="'paper', N (cases drawn from the ranges) or a cases.json")
    parser.add_argument("--case-seed", type=int, default=0, help="seed of the case generator")
    parser.add_argument("--seed", type=int, default=0,
                        help="case i is reset with seed + i; attempt k of case i plans with a seed drawn from (seed, i, k)")
    add_dataclass_args(parser, PlanOptions)
    parser.add_argument("--out", required=True, help="run folder: results go to OUT/eval/<object>/cbirrt/")
    parser.set_defaults(func=_run)
