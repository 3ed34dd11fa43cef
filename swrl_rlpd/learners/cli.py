"""`swrl-rlpd train <trainer> ...`: one sub-command per trainer.

To add a trainer, add `name: module` to TRAINERS; the module defines `add_arguments(parser)` and
`main(args) -> int`. `args.trainer` holds the name, so one module can serve several trainers.
"""

from __future__ import annotations

import importlib

from swrl_rlpd.methods import BY_NAME, RL_NAMES

TRAINERS = {
    "tqc": ("swrl_rlpd.learners.train_tqc", "TQC on any Gymnasium env with a Box or Discrete action space"),
    "bc": ("swrl_rlpd.learners.bc", "behaviour cloning (LSTM + MLP) on LeRobot datasets"),
    **{name: ("swrl_rlpd.learners.swrl", BY_NAME[name].help) for name in RL_NAMES},
}


def _run(args) -> int:
    return importlib.import_module(TRAINERS[args.trainer][0]).main(args)


def register(subparsers) -> None:
    parser = subparsers.add_parser("train", help="train a learner")
    trainers = parser.add_subparsers(dest="trainer", required=True)
    for name, (module_name, help_text) in TRAINERS.items():
        sub = trainers.add_parser(name, help=help_text)
        importlib.import_module(module_name).add_arguments(sub)
        sub.set_defaults(func=_run, trainer=name)
