"""`swrl-rlpd compare`: the paper's Table I comparison in one command.

For every object it trains each learned method (SwRL, vanilla RL, SwRL-S_R, SwRL-S_K on the env;
BC on the shipped Manual dataset), evaluates Manual once and every method on exactly the same cases,
and writes one report over all of them. The planning baseline `cbirrt` joins when `--methods`
names it: nothing to train, `--attempts` plans of `--time-limit` s per case through the same code as
`swrl-rlpd plan` (swrl_rlpd/planning/baseline.py). Layout under `--out OUT`:

- `OUT/<object>/<method>/`  one run folder per method: config, log, checkpoint and
  `eval/<object>/<method>/` (Manual's results are copied in first, so RMP is computed against the
  one Manual evaluation instead of re-running it per method);
- `OUT/<object>/manual/eval/<object>/manual/`  the Manual evaluation;
- `OUT/report/`  report.md and the PNGs.

Objects go one after the other (train, evaluate, rewrite the report), so the report fills in row by
row. It can be stopped and run again with the same flags: a finished training run is kept, an unfinished
one resumes from its last checkpoint, and an evaluation is redone only when its cases or its
checkpoint (for cbirrt: its planning options) changed. Training runs go `--jobs` at a time, each on
one torch thread (or two: parallel learners), in fresh processes.

With `--backend ray` every training run is a Ray task asking for the CPUs its threads use and, with
a GPU preset (`paper`), one GPU; evaluation cases are Ray tasks too. A task decides on its node
whether to start or resume (a checkpoint in its run folder), so `--out` must be a path every node
sees the same way (shared storage); a task whose worker died is rerun by Ray and resumes from the
last checkpoint.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import shutil
from pathlib import Path
from typing import Optional

from tqdm import tqdm

from swrl_rlpd.config import add_dataclass_args, dataclass_from_args, save_config
from swrl_rlpd.datasets.shipped import shipped_dataset
from swrl_rlpd.envs.registration import ENV_ID_OF
from swrl_rlpd.executor import BackendConfig, open_executor
from swrl_rlpd.methods import BY_NAME, LEARNED_NAMES, PLANNED_NAMES
from swrl_rlpd.planning.options import PlanOptions

SUMMARY = "train_summary.json"
CONFIG_FILE = "compare_config.json"
# settings a finished run in --out was made with: changing them needs a new folder (steps may grow,
# cases may change: those are detected per run)
FIXED_FIELDS = ("preset", "offline_ratio", "seed", "bc_epochs", "vanilla_bc_rows", "object_damping", "velocity_band")
# presets whose networks want a GPU (learners/presets.py: `paper` is ~740 ms per update on a CPU)
GPU_PRESETS = ("paper",)


@dataclasses.dataclass
class CompareConfig:
    out: str = dataclasses.field(default="runs/table1", metadata={"help": "comparison folder"})
    objects: tuple[str, ...] = dataclasses.field(
        default=("handwheel", "lever", "door", "drawer"), metadata={"help": "objects (rows of Table I)"}
    )
    methods: tuple[str, ...] = dataclasses.field(
        default=LEARNED_NAMES,
        metadata={"help": f"learned methods, and the planning baseline {', '.join(PLANNED_NAMES)} if named "
                  "(Manual is always evaluated)"},
    )
    steps: int = dataclasses.field(default=20_000, metadata={"help": "env steps per RL training run"})
    preset: str = dataclasses.field(default="cpu", metadata={"help": "SwRL preset of learners/presets.py ('cpu', 'paper', ...; `train swrl --help` lists them)"})
    offline_ratio: Optional[float] = dataclasses.field(
        default=None,
        metadata={"help": "offline share of every RL batch, from the shipped datasets/<object>_manual "
                  "(default: the trainers' own, 0.5 on the valves and 0 on door and drawer)"},
    )
    cases: str = dataclasses.field(default="paper", metadata={"help": "'paper' or N cases per object"})
    case_seed: int = dataclasses.field(default=0, metadata={"help": "seed of the case generator"})
    jobs: int = dataclasses.field(
        default=2, metadata={"help": "training runs side by side (local backend; on Ray the cluster's resources decide)"}
    )
    workers: int = dataclasses.field(default=2, metadata={"help": "evaluation worker processes (local backend)"})
    seed: int = 0
    attempts: int = dataclasses.field(default=PlanOptions.attempts, metadata={"help": "cbirrt: planning attempts per case"})
    time_limit: float = dataclasses.field(
        default=PlanOptions.time_limit, metadata={"help": "cbirrt: seconds of planning per attempt"}
    )
    bc_epochs: int = dataclasses.field(default=60, metadata={"help": "BC training epochs"})
    vanilla_bc_rows: Optional[str] = dataclasses.field(
        default=None,
        metadata={"help": "the vanilla baseline's cloning rows, 'offline' or 'all' (its force coordinate toward the "
                  "Manual rule on every row, as the dagger presets label S_K; see train swrl --vanilla-bc-rows)"},
    )
    object_damping: Optional[float] = dataclasses.field(
        default=None,
        metadata={"help": "the object joint's damping in every episode of every method, Manual included "
                  "(EnvConfig.object_damping, N m s or N s/m; the door's task setting, e.g. 50: a door closer); "
                  "default: the cases' own"},
    )
    velocity_band: Optional[tuple[float, ...]] = dataclasses.field(
        default=None,
        metadata={"help": "R_SK's band LOW HIGH (rad/s or m/s) of every method, the Manual rule's target included "
                  "(EnvConfig.velocity_band; the drawer's task setting, 0.05 0.1 with --object-damping 40); "
                  "default: the object's, the paper's"},
    )
    parallel_learners: Optional[bool] = dataclasses.field(
        default=None,
        metadata={"help": "SwRL's two policies update in two threads (default: when --jobs is 1, so the "
                  "threads do not compete with other training runs for the cores)"},
    )

    def __post_init__(self):
        unknown = [o for o in self.objects if o not in ENV_ID_OF]
        if unknown:
            raise ValueError(f"unknown objects {unknown}; choose from {', '.join(ENV_ID_OF)}")
        unknown = [m for m in self.methods if m not in LEARNED_NAMES + PLANNED_NAMES]
        if unknown:
            raise ValueError(f"unknown methods {unknown}; choose from {', '.join(LEARNED_NAMES + PLANNED_NAMES)} "
                             "(Manual always runs)")
        PlanOptions(attempts=self.attempts, time_limit=self.time_limit)  # refuses a bad --attempts / --time-limit
        if self.cases != "paper" and not (self.cases.isdigit() and int(self.cases) > 0):
            raise ValueError(f"--cases {self.cases!r}: use 'paper' or a positive number of cases per object")
        if self.offline_ratio is not None and not 0.0 <= self.offline_ratio <= 1.0:
            raise ValueError(f"--offline-ratio must be in [0, 1], got {self.offline_ratio}")
        if self.vanilla_bc_rows is not None:
            from swrl_rlpd.learners.tqc import BC_ROWS  # torch: imported only when the flag is given

            if self.vanilla_bc_rows not in BC_ROWS:
                raise ValueError(f"--vanilla-bc-rows {self.vanilla_bc_rows!r}: use one of {', '.join(BC_ROWS)}")
        if self.object_damping is not None and not self.object_damping >= 0:
            raise ValueError(f"--object-damping must be >= 0, got {self.object_damping}")
        if self.velocity_band is not None:
            from swrl_rlpd.envs.articulated_env import check_velocity_band  # mujoco: only when given

            check_velocity_band(self.velocity_band, "--velocity-band")
        task = [flag for flag, value in (("--object-damping", self.object_damping),
                                         ("--velocity-band", self.velocity_band)) if value is not None]
        unequal = [m for m in self.methods if m == "bc" or m in PLANNED_NAMES]
        if task and unequal:
            raise ValueError(f"{', '.join(task)}: {', '.join(unequal)} would not see it (BC learns from the "
                             "shipped demonstrations, recorded in the object's own task; the planner plans "
                             "without it); leave them out of --methods")
        if self.steps < 1 or self.jobs < 1 or self.workers < 1:
            raise ValueError("steps, jobs and workers must be >= 1")

    @property
    def planning(self) -> PlanOptions:
        return PlanOptions(attempts=self.attempts, time_limit=self.time_limit)


def manual_dataset(object_name: str, demonstrations: str = "manual") -> Path:
    path = shipped_dataset(object_name, demonstrations)
    if path is None:
        raise FileNotFoundError(
            f"datasets/{object_name}_{demonstrations} is missing: rebuild the shipped datasets with "
            "`bash datasets/regenerate.sh`"
        )
    return path


# --- training ------------------------------------------------------------------------------------
def _trained_steps(run: Path) -> int:
    summary = run / SUMMARY
    return int(json.loads(summary.read_text())["env_steps"]) if summary.exists() else 0


def training_tasks(config: CompareConfig, object_name: str) -> list[tuple[str, str, Path]]:
    """(method, object, run folder) of every training run on `object_name` not finished yet."""
    tasks = []
    for method in config.methods:
        if BY_NAME[method].trained_by is None:  # the planner
            continue
        run = Path(config.out) / object_name / method
        done = (run / "checkpoint").is_dir() and (method == "bc" or _trained_steps(run) >= config.steps)
        if not done:
            tasks.append((method, object_name, run))
    return tasks


def _parallel_learners(config: CompareConfig) -> bool:
    return config.jobs == 1 if config.parallel_learners is None else config.parallel_learners


def run_resources(config: CompareConfig, method: str) -> dict:
    """What one training run asks Ray for: a core per torch thread, and a GPU with a GPU preset."""
    if method == "bc":
        return {"num_cpus": 1}
    resources = {"num_cpus": 2 if _parallel_learners(config) else 1}
    if config.preset in GPU_PRESETS:
        resources["num_gpus"] = 1
    return resources


def _train_one(_state, item: tuple[CompareConfig, str, str, Path]) -> tuple[str, str, dict]:
    config, method, object_name, run = item
    if method == "bc":
        from swrl_rlpd.learners.bc import BCConfig, train_bc

        _, metrics = train_bc(BCConfig(
            dataset=(str(manual_dataset(object_name)),), out=str(run), env=ENV_ID_OF[object_name],
            epochs=config.bc_epochs, seed=config.seed, quiet=True,
        ))
        return method, object_name, metrics
    from swrl_rlpd.learners.presets import agent_config_for, demonstrations_for
    from swrl_rlpd.learners.swrl import SwRLTrainer
    from swrl_rlpd.learners.swrl_config import SwRLConfig

    resume = (run / "checkpoint").is_dir()
    offline = {}
    if config.offline_ratio is not None:
        offline = dict(offline_ratio_sk=config.offline_ratio, offline_ratio_sr=config.offline_ratio)
        if config.offline_ratio > 0:
            offline["dataset"] = (str(manual_dataset(object_name, demonstrations_for(config))),)
    train = SwRLConfig(
        env=ENV_ID_OF[object_name], steps=config.steps, out=str(run), preset=config.preset,
        seed=config.seed, resume=resume, quiet=True, checkpoint_every=max(config.steps // 4, 1), **offline,
        parallel_learners=_parallel_learners(config), vanilla_bc_rows=config.vanilla_bc_rows,
        object_damping=config.object_damping, velocity_band=config.velocity_band,
    )
    summary = SwRLTrainer(method, train, agent_config_for(config.preset)).train()
    return method, object_name, {k: summary[k] for k in ("env_steps", "wall_s", "env_steps_per_s")}


def train_object(config: CompareConfig, object_name: str, backend: BackendConfig | None = None) -> None:
    tasks = training_tasks(config, object_name)
    if not tasks:
        return
    # absolute run folders: a Ray task may run in another working directory (on another node)
    items = [(config, method, name, run.resolve()) for method, name, run in tasks]
    bar = tqdm(total=len(items), desc=f"compare: training on {object_name}", unit="run")
    try:
        with (
            open_executor(backend, config.jobs) as executor,
            # fresh_process: each run gets a fresh interpreter with its own torch thread setting
            contextlib.closing(executor.map(_train_one, items, ordered=False, fresh_process=True,
                                            resources=lambda item: run_resources(config, item[1]))) as outputs,
        ):
            for method, name, metrics in outputs:
                bar.update()
                tqdm.write(f"[compare] trained {method} on {name}: {json.dumps(metrics)}")
    finally:
        bar.close()


# --- evaluation ----------------------------------------------------------------------------------
def _up_to_date(folder: Path, cases: list[dict], object_name: str, checkpoint: Path | None) -> bool:
    from swrl_rlpd.envs.cases import load_cases

    results = folder / "results.json"
    if not results.exists() or load_cases(folder / "cases.json", object_name) != cases:
        return False
    return checkpoint is None or results.stat().st_mtime >= _newest_mtime(checkpoint)


def _newest_mtime(path: Path) -> float:
    return max((p.stat().st_mtime for p in path.rglob("*") if p.is_file()), default=0.0)


def compared_env_kwargs(config: CompareConfig) -> dict:
    """The env every method is evaluated in: the task settings of the comparison (a learned method's
    checkpoint lays its own S_R interface over them, evaluate.policy_env_kwargs)."""
    from swrl_rlpd.envs.articulated_env import with_task_fields

    return with_task_fields({}, object_damping=config.object_damping, velocity_band=config.velocity_band)


def evaluate_object(config: CompareConfig, object_name: str, backend: BackendConfig | None = None) -> list[Path]:
    """Evaluate Manual and every method on the object's cases; returns their run folders."""
    from swrl_rlpd.envs.cases import make_case
    from swrl_rlpd.envs.objects import get_object
    from swrl_rlpd.eval.cli import parse_cases
    from swrl_rlpd.eval.evaluate import PolicySpec, eval_dir, evaluate_method

    env_id = ENV_ID_OF[object_name]
    decl = get_object(object_name)
    cases = [make_case(decl, c) for c in parse_cases(config.cases, object_name, config.case_seed)]
    manual_run = Path(config.out) / object_name / "manual"
    manual = eval_dir(manual_run, object_name, "manual")
    env_kwargs = compared_env_kwargs(config)
    if not _up_to_date(manual, cases, object_name, None):
        evaluate_method(manual_run, PolicySpec("manual", env_id), cases, config.workers, config.seed, backend=backend,
                        env_kwargs=env_kwargs)
    runs = []
    for method in config.methods:
        run = Path(config.out) / object_name / method
        if method in PLANNED_NAMES:
            _plan_object(config, run, env_id, object_name, cases, manual, backend)
            runs.append(run)
            continue
        checkpoint = run / "checkpoint"
        folder = eval_dir(run, object_name, method)
        if not _up_to_date(folder, cases, object_name, checkpoint):
            # RMP against the one Manual evaluation on these cases (evaluate_method reuses it)
            shutil.copytree(manual, eval_dir(run, object_name, "manual"), dirs_exist_ok=True)
            tqdm.write(f"[compare] evaluating {method} on {len(cases)} {object_name} cases")
            evaluate_method(run, PolicySpec(method, env_id, str(checkpoint)), cases, config.workers, config.seed,
                            backend=backend, env_kwargs=env_kwargs)
        runs.append(run)
    # last: of the identical Manual evaluations the report lists the last folder's, so Manual's row
    # links to its own folder, not to a method's copy
    return runs + [manual_run]


def _plan_object(config: CompareConfig, run: Path, env_id: str, object_name: str, cases: list[dict], manual: Path,
                 backend: BackendConfig | None) -> None:
    """The planning baseline on the object's cases, unless its folder has them with these options."""
    from swrl_rlpd.eval.evaluate import eval_dir, read_results
    from swrl_rlpd.planning import baseline_module

    baseline = baseline_module()
    folder = eval_dir(run, object_name, baseline.METHOD)
    if _up_to_date(folder, cases, object_name, None):
        done = read_results(folder)["config"]
        if done.get("options") == dataclasses.asdict(config.planning) and done.get("seed") == config.seed:
            return
    shutil.copytree(manual, eval_dir(run, object_name, "manual"), dirs_exist_ok=True)
    tqdm.write(f"[compare] planning {config.planning.attempts} attempts on each of {len(cases)} {object_name} cases")
    baseline.evaluate(run, env_id, cases, config.planning, seed=config.seed, workers=config.workers, backend=backend)


def _check_same_settings(config: CompareConfig, path: Path) -> None:
    if not path.exists():
        return
    before = json.loads(path.read_text())
    # compared as JSON values: a tuple (--velocity-band) comes back from the file as a list
    changed = [f for f in FIXED_FIELDS if before.get(f) != json.loads(json.dumps(getattr(config, f)))]
    if changed:
        was = ", ".join(f"{f}={before.get(f)!r}" for f in changed)
        raise ValueError(f"{path.parent} was made with {was}: keep those flags, or choose another --out")


def run_compare(config: CompareConfig, backend: BackendConfig | None = None) -> Path:
    """Object by object: train, evaluate, rewrite the report (so a long run shows results early);
    the training runs and evaluation cases run on `backend` (default: local processes)."""
    from swrl_rlpd.eval.report import build_report

    out = Path(config.out)
    _check_same_settings(config, out / CONFIG_FILE)
    out.mkdir(parents=True, exist_ok=True)
    save_config(config, out / CONFIG_FILE)
    runs: list[Path] = []
    for object_name in config.objects:
        train_object(config, object_name, backend)
        runs += evaluate_object(config, object_name, backend)
        report = build_report(runs, out / "report")
        print(f"[compare] {object_name} done; report: {report}")
    return report


def _run(args: argparse.Namespace) -> int:
    run_compare(dataclass_from_args(CompareConfig, args), dataclass_from_args(BackendConfig, args))
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "compare", help="Table I: train every method on every object, evaluate on the same cases, report"
    )
    add_dataclass_args(parser, CompareConfig)
    add_dataclass_args(parser, BackendConfig)  # where it runs, not what: not part of compare_config.json
    parser.set_defaults(func=_run)
