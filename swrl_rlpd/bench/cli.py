"""`swrl-rlpd bench <name> [--json]`: each benchmark lives in `swrl_rlpd/bench/<name>.py` and
exposes `run() -> dict`; figures are measured side by side in one run."""

from __future__ import annotations

import argparse
import importlib
import json

BENCHMARKS = ("controller", "env", "dataset", "learner", "train", "scale", "paper")
# `all` leaves out `paper`: sized for a GPU, it takes about half an hour on a CPU (--quick: two minutes)
ALL = tuple(name for name in BENCHMARKS if name != "paper")


def _print(name: str, result: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(result))
        return
    print(f"[bench {name}]")
    for key, value in result.items():
        print(f"  {key:32s} {value:.4g}" if isinstance(value, float) else f"  {key:32s} {value}")


def _run(args: argparse.Namespace) -> int:
    names = ALL if args.name == "all" else (args.name,)
    for name in names:
        module = importlib.import_module(f"swrl_rlpd.bench.{name}")
        _print(name, module.run(quick=args.quick), args.json)
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("bench", help="speed benchmarks (figures and ratios in one run)")
    parser.add_argument("name", choices=BENCHMARKS + ("all",))
    parser.add_argument("--json", action="store_true", help="print one JSON object per benchmark")
    parser.add_argument("--quick", action="store_true", help="shorter measurement (noisier)")
    parser.set_defaults(func=_run)
