"""`swrl-rlpd`: one entry point. Each area owns its sub-commands in a `cli.py` of its own; this file
only wires them together so that `swrl-rlpd --help` lists everything."""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from swrl_rlpd.interrupts import terminate_as_interrupt

# TorchRL logs each buffer it allocates at INFO, on stdout: that broke `--json` output (bench, report)
# and filled the logs of long runs. Read when torchrl is first imported, here and in every worker
# process this one starts; a user's own RL_LOGGING_LEVEL wins.
os.environ.setdefault("RL_LOGGING_LEVEL", "WARNING")

# sub-command -> module that defines `register(subparsers)`; imported lazily to keep --help fast.
COMMANDS = {
    "collect": "swrl_rlpd.collect.cli",
    "dataset": "swrl_rlpd.datasets.cli",
    "train": "swrl_rlpd.learners.cli",
    "eval": "swrl_rlpd.eval.cli",
    "report": "swrl_rlpd.eval.report_cli",
    "compare": "swrl_rlpd.pipelines.compare",
    "plan": "swrl_rlpd.planning.cli",
    "bench": "swrl_rlpd.bench.cli",
    "demo": "swrl_rlpd.pipelines.demo",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="swrl-rlpd", description=__doc__)
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name, module_name in COMMANDS.items():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as err:
            if err.name != module_name:
                raise
            continue  # an area that has not landed yet
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        # SIGTERM (kill, a scheduler) stops a command as Ctrl-C does: its worker pools are ended and
        # a training run saves, instead of the process dying with its workers orphaned
        with terminate_as_interrupt():
            return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError, FileExistsError, FloatingPointError, ConnectionError) as err:
        print(f"swrl-rlpd {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as stop:
        print(f"swrl-rlpd {args.command}: interrupted ({stop or 'SIGINT'}); what was saved is kept "
              "(a training run continues with --resume)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
