"""`swrl-rlpd collect`: Manual-controller demonstrations into a LeRobot dataset."""

from __future__ import annotations

import argparse
import signal
import sys

from swrl_rlpd.config import add_dataclass_args, dataclass_from_args
from swrl_rlpd.executor import BackendConfig


def _run(args: argparse.Namespace) -> int:
    from swrl_rlpd.collect.collector import (
        CollectConfig,
        CollectionFailed,
        collect_episodes,
    )
    from swrl_rlpd.datasets.info import articulation_unit

    config = dataclass_from_args(CollectConfig, args)
    try:
        result = collect_episodes(config, progress=not args.no_progress,
                                  backend=dataclass_from_args(BackendConfig, args))
    except CollectionFailed as failed:
        print(f"collect: {failed}", file=sys.stderr)
        raise
    if result.stopped_by:
        if result.total_episodes:
            print(
                f"collect: stopped by {result.stopped_by}: {result.episodes_written} finished episodes "
                f"saved ({result.total_episodes} in {result.root}), the partial episode was dropped; "
                f"the dataset is finalized and loadable; add episodes with --resume"
            )
        else:
            print(f"collect: stopped by {result.stopped_by} before any episode finished; nothing was kept")
        return 128 + signal.Signals[result.stopped_by].value
    print(
        f"collect: wrote {result.episodes_written} episodes ({result.frames_written} frames) to "
        f"{result.root}; {result.total_episodes} episodes in total; mean articulation "
        f"{result.mean_articulation:.4g} {articulation_unit(result.object_name)}"
    )
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "collect", help="collect Manual-controller demonstrations into a LeRobot dataset (v3.0)"
    )
    from swrl_rlpd.collect.collector import CollectConfig

    add_dataclass_args(parser, CollectConfig)
    add_dataclass_args(parser, BackendConfig)  # where the episodes run; the writer stays here
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=_run)
