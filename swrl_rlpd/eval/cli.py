"""`swrl-rlpd eval --run RUN --env ID --method M [--checkpoint C] --cases paper|N|FILE --workers W
[--backend ray [--address auto|HOST:PORT]]`.

Evaluates one method on one case set and writes `RUN/eval/<object>/<method>/` (see evaluate.py).
The checkpoint defaults to the run's own (`RUN/checkpoint` for the SwRL trainers, `RUN` for BC), so
`--run` is both where the policy comes from and where its results go. `--method cbirrt` plans
instead (swrl_rlpd/planning/baseline.py, as `swrl-rlpd plan`), with the planning flags
`--attempts`, `--time-limit`, `--target`, `--simplify-time`; `--workers` and `--backend` then run
Manual's episodes, the attempts run one at a time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import gymnasium as gym

from swrl_rlpd.config import add_dataclass_args, dataclass_from_args
from swrl_rlpd.envs.articulated_env import FORCE_DELTA_SETS, with_force_deltas, with_task_fields
from swrl_rlpd.envs.cases import load_cases
from swrl_rlpd.eval.cases import evaluation_cases
from swrl_rlpd.eval.evaluate import PolicySpec, evaluate_method, object_name
from swrl_rlpd.executor import BackendConfig
from swrl_rlpd.methods import BY_NAME, NAMES, PLANNED_NAMES, RULE_NAMES
from swrl_rlpd.planning import baseline_module
from swrl_rlpd.planning.options import PlanOptions


def parse_cases(spec: str, object_name: str, seed: int) -> list[dict]:
    """`paper`, a number of cases, or a case file written by an earlier evaluation."""
    if spec == "paper":
        return evaluation_cases(object_name, "paper", seed)
    if spec.isdigit():
        return evaluation_cases(object_name, int(spec), seed)
    if Path(spec).is_file():
        return load_cases(spec, object_name)
    raise ValueError(f"--cases {spec!r}: use 'paper', a positive number of cases, or a cases.json file")


def default_checkpoint(run: Path, method: str) -> str | None:
    if BY_NAME[method].trained_by is None:  # a rule or a planner
        return None
    if method == "bc":
        return str(run)
    return str(run / "checkpoint")


def _run(args: argparse.Namespace) -> int:
    run = Path(args.run)
    if run.exists() and not run.is_dir():
        raise ValueError(f"--run {run} is a file: give a run folder (results go to RUN/eval/<object>/<method>/)")
    try:
        probe = gym.make(args.env)
    except gym.error.Error as err:
        raise ValueError(f"--env {args.env}: {err}") from err
    name = object_name(probe)
    probe.close()
    cases = parse_cases(args.cases, name, args.case_seed)
    backend = dataclass_from_args(BackendConfig, args)
    if args.method in PLANNED_NAMES:
        if args.checkpoint or args.stochastic:
            raise ValueError(f"--method {args.method} plans: it takes no --checkpoint and no --stochastic")
        result = baseline_module().evaluate(run, args.env, cases, dataclass_from_args(PlanOptions, args),
                                            seed=args.seed, workers=args.workers, backend=backend,
                                            config={"cases": args.cases, "case_seed": args.case_seed})
        print(json.dumps(result["summary"]))
        print(f"results: {run / 'eval' / name / args.method}")
        return 0
    planning_flags = ["--" + f.name.replace("_", "-") for f in dataclasses.fields(PlanOptions)
                      if getattr(args, f.name) is not None]
    if planning_flags:
        raise ValueError(f"{', '.join(planning_flags)}: planning options, for --method {' or '.join(PLANNED_NAMES)} only")
    checkpoint = args.checkpoint or default_checkpoint(run, args.method)
    if checkpoint and not Path(checkpoint).exists():
        raise FileNotFoundError(
            f"checkpoint {checkpoint} does not exist: train first (`swrl-rlpd train {args.method} --out {run}`) "
            "or pass --checkpoint"
        )
    spec = PolicySpec(args.method, args.env, checkpoint, stochastic=args.stochastic)
    if args.force_deltas != "authors" and args.method not in RULE_NAMES:
        raise ValueError(f"--force-deltas is for the rule methods ({', '.join(RULE_NAMES)}): --method "
                         f"{args.method} acts with the delta-F set its checkpoint was trained with")
    task = {"object_damping": args.object_damping, "velocity_band": args.velocity_band}
    given = [f"--{k.replace('_', '-')}" for k, v in task.items() if v is not None]
    if given and args.method not in RULE_NAMES:
        raise ValueError(f"{', '.join(given)}: for the rule methods ({', '.join(RULE_NAMES)}): --method "
                         f"{args.method} is evaluated in the task its checkpoint was trained in")
    env_kwargs = with_task_fields(with_force_deltas({}, args.force_deltas), **task)
    result = evaluate_method(run, spec, cases, workers=args.workers, seed=args.seed, backend=backend,
                             env_kwargs=env_kwargs)
    print(json.dumps(result["summary"]))
    print(f"results: {run / 'eval' / name / spec.label}")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("eval", help="evaluate a method on the paper's (or N) cases, RMP vs Manual")
    parser.add_argument("--run", required=True, help="run folder: results go to RUN/eval/<object>/<method>/")
    parser.add_argument("--env", default="swrl_rlpd/HandwheelValve-v0", help="SwRL env id")
    parser.add_argument("--method", required=True, choices=NAMES)
    parser.add_argument("--checkpoint", default=None, help="default: the run's own checkpoint")
    parser.add_argument("--cases", default="paper", help="'paper', N (cases drawn from the ranges) or a cases.json")
    parser.add_argument("--case-seed", type=int, default=0, help="seed of the case generator")
    parser.add_argument("--seed", type=int, default=0,
                        help="case i is reset with seed + i (cbirrt: attempt k of case i plans with a seed drawn from (seed, i, k))")
    parser.add_argument("--workers", type=int, default=1, help="local worker processes (one env each)")
    add_dataclass_args(parser, BackendConfig)  # each case a Ray task with --backend ray
    parser.add_argument("--stochastic", action="store_true",
                        help="RL methods sample their actions (seeded per case) instead of the mode; "
                             "results go to <method>-stochastic/")
    parser.add_argument("--force-deltas", default="authors", choices=tuple(FORCE_DELTA_SETS),
                        help="the rule methods' delta-F set: authors (0.1 0 -0.1 -1, the env's default) or paper "
                             "(the paper's printed 0.1 0 -0.1 1); an RL checkpoint acts with its own (default: authors)")
    parser.add_argument("--object-damping", type=float, default=None,
                        help="the rule methods' object joint damping in every episode, N m s or N s/m "
                             "(EnvConfig.object_damping; the door's task setting, e.g. 50); an RL checkpoint "
                             "runs with its own, and so does the Manual reference of its RMP")
    parser.add_argument("--velocity-band", type=float, nargs=2, default=None, metavar=("LOW", "HIGH"),
                        help="the rule methods' R_SK band and target, rad/s or m/s (EnvConfig.velocity_band; the "
                             "drawer's task setting, 0.05 0.1); an RL checkpoint runs with its own")
    add_dataclass_args(parser, PlanOptions)  # --method cbirrt only
    parser.set_defaults(func=_run)
