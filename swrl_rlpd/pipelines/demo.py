"""`swrl-rlpd demo` (what `make demo` runs): the main job end to end on the embedded defaults.

1. Manual demonstrations: the shipped `datasets/handwheel_manual` (collected into the demo folder
   when it is missing);
2. SwRL training on the handwheel valve (the best CPU variant on the paper's metric over two seeds, preset
   `cpu-dagger-nocut`: behaviour cloning of the S_K actor on every row toward the Manual rule
   without its near-limit cut, of the S_R actor on the demonstrations, the S_R rotations clamped at
   0.1 rad; 1:1 offline Manual data; the two policies in parallel threads), briefly;
3. evaluation of SwRL and Manual on the same few cases, in parallel workers (the printout counts
   the episodes that end at an arm joint limit too: the metric does not, and this preset drives
   into them; `--preset cpu-dagger` keeps to them);
4. the report (Table I beside the paper's, plots, a snapshot).

Everything goes to `--out` (runs/demo): `swrl/` (config, logs, checkpoint, eval results) and
`report/`. Defaults fit about 15 minutes on 2 cores; bigger budgets are flags (--steps, --cases).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import time
from pathlib import Path

from swrl_rlpd.config import add_dataclass_args, dataclass_from_args
from swrl_rlpd.datasets.shipped import SHIPPED_ROOT

ENV = "swrl_rlpd/HandwheelValve-v0"
MARKER = "demo.json"  # written into --out, so a rerun only ever deletes a folder the demo made


@dataclasses.dataclass
class DemoConfig:
    out: str = dataclasses.field(default="runs/demo", metadata={"help": "demo folder (replaced on rerun)"})
    steps: int = dataclasses.field(default=15_000, metadata={"help": "SwRL env steps"})
    cases: int = dataclasses.field(default=6, metadata={"help": "evaluation cases (drawn from the ranges)"})
    workers: int = dataclasses.field(default=2, metadata={"help": "evaluation worker processes"})
    dataset: str = dataclasses.field(default=str(SHIPPED_ROOT / "handwheel_manual"), metadata={"help": "Manual LeRobot dataset"})
    collect_episodes: int = dataclasses.field(default=4, metadata={"help": "episodes to collect if the dataset is missing"})
    preset: str = dataclasses.field(default="cpu-dagger-nocut", metadata={"help": "SwRL preset (see `train swrl --help`)"})
    seed: int = 0


def _prepare_out(out: Path) -> None:
    if out.exists():
        if not (out / MARKER).exists():
            raise FileExistsError(f"{out} exists and was not made by the demo: choose another --out")
        print(f"[demo] replacing the previous demo in {out}")
        shutil.rmtree(out)
    out.mkdir(parents=True)


def _dataset(config: DemoConfig, out: Path) -> str:
    if (Path(config.dataset) / "meta" / "info.json").is_file():
        return config.dataset
    from swrl_rlpd.collect.collector import CollectConfig, collect_episodes

    target = out / "dataset"
    print(f"[demo] {config.dataset} not found: collecting {config.collect_episodes} Manual episodes into {target}")
    collect_episodes(CollectConfig(env=ENV, episodes=config.collect_episodes, out=str(target), seed=config.seed,
                                   workers=config.workers))
    return str(target)


def run_demo(config: DemoConfig) -> Path:
    # imported here so that `swrl-rlpd --help` does not load torch and MuJoCo
    from swrl_rlpd.eval.cases import evaluation_cases
    from swrl_rlpd.eval.evaluate import PolicySpec, evaluate_method, read_results
    from swrl_rlpd.eval.report import build_report
    from swrl_rlpd.learners.presets import agent_config_for
    from swrl_rlpd.learners.swrl import SwRLTrainer
    from swrl_rlpd.learners.swrl_config import SwRLConfig

    out = Path(config.out)
    _prepare_out(out)
    (out / MARKER).write_text(json.dumps(dataclasses.asdict(config), indent=2) + "\n")
    t0 = time.monotonic()
    dataset = _dataset(config, out)
    run = out / "swrl"
    print(f"[demo] training SwRL for {config.steps} env steps on {ENV} with {dataset} ({config.preset} preset)")
    train = SwRLConfig(env=ENV, steps=config.steps, out=str(run), dataset=(dataset,), seed=config.seed,
                       learning_starts=500, checkpoint_every=max(config.steps, 1), preset=config.preset)
    summary = SwRLTrainer("swrl", train, agent_config_for(train.preset)).train()
    print(f"[demo] trained: {summary['env_steps_per_s']:.1f} env steps/s, {summary['sim_fraction']:.0%} in simulation")
    cases = evaluation_cases("handwheel", config.cases, seed=config.seed)
    print(f"[demo] evaluating SwRL and Manual on {len(cases)} cases with {config.workers} workers")
    result = evaluate_method(run, PolicySpec("swrl", ENV, str(run / "checkpoint")), cases, workers=config.workers)
    report = build_report([run], out / "report")
    s = result["summary"]
    manual = read_results(run / "eval" / "handwheel" / "manual")["summary"]
    print(f"[demo] SwRL: {s['articulated_mean']:.1f} deg on average against Manual's {manual['articulated_mean']:.1f} deg "
          f"on the same {len(cases)} cases: RMP {s['rmp_mean']:+.1f}%")
    limits = [summary["terminations"].get("joint_limit", 0) for summary in (s, manual)]
    print(f"[demo] episodes ending at an arm joint limit (a failure the metric does not count): SwRL {limits[0]}, "
          f"Manual {limits[1]} of {len(cases)}")
    print(f"[demo] done in {time.monotonic() - t0:.0f} s. Outputs:")
    print(f"  report:      {report}")
    print(f"  training:    {run}/config.json, {run}/train_log.csv, {run}/checkpoint/")
    print(f"  evaluation:  {run}/eval/handwheel/{{swrl,manual}}/ (cases.json, results.json, per_case.csv)")
    return report


def _run(args: argparse.Namespace) -> int:
    run_demo(dataclass_from_args(DemoConfig, args))
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("demo", help="collect/use Manual data, train SwRL briefly, evaluate vs Manual, report")
    add_dataclass_args(parser, DemoConfig)
    parser.set_defaults(func=_run)
