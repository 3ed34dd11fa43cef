"""`swrl-rlpd report RUN [RUN ...] [--out DIR]`: report.md + PNGs from evaluated run folders."""

from __future__ import annotations

import argparse

from swrl_rlpd.eval.report import build_report


def _run(args: argparse.Namespace) -> int:
    path = build_report(args.runs, args.out or f"{args.runs[0]}/report", snapshots=not args.no_snapshots)
    print(f"report: {path}")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("report", help="Table I (ours vs the paper) and plots from run folders")
    parser.add_argument("runs", nargs="+", help="run folders holding eval/ results (and training logs)")
    parser.add_argument("--out", default=None, help="output folder (default: FIRST_RUN/report)")
    parser.add_argument("--no-snapshots", action="store_true", help="skip the final-pose renders")
    parser.set_defaults(func=_run)
