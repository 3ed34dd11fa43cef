"""The evaluation runner: one method on one case set, on an executor (swrl_rlpd/executor.py:
local worker processes, or Ray tasks across a cluster).

A policy is built inside each worker from a picklable `PolicySpec` (method name + checkpoint path),
so nothing with open files or torch threads crosses a process boundary. Each worker owns one env
and runs whole episodes; the parent collects per-case metrics and traces behind a tqdm bar. A case
is reset with its own seed (and, for sampled actions, seeds torch with it) and every worker runs
torch on one thread, so the metrics do not depend on which worker or backend ran the case.

Layout written for `--run RUN`: `RUN/eval/<object>/<method>/` with
- `cases.json`    the evaluated cases (the exact dicts passed to `reset(options={"case": ...})`);
- `results.json`  the spec, the aggregate, and the metrics of every case (RMP included);
- `per_case.csv`  the same per-case metrics as a table;
- `traces.json`   per case, the object joint position and the manipulability at every step (plots).
RMP needs Manual on the same cases: it is read from `RUN/eval/<object>/manual/` when that holds the
same cases, and evaluated there first otherwise.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import json
import multiprocessing as mp
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import swrl_rlpd  # noqa: F401  (registers the envs, also inside spawned workers)
from swrl_rlpd.envs.cases import load_cases, make_case, save_cases
from swrl_rlpd.envs.objects import get_object
from swrl_rlpd.eval import metrics
from swrl_rlpd.executor import BackendConfig, open_executor
from swrl_rlpd.methods import NAMES, PLANNED_NAMES, RL_NAMES, RULE_NAMES


@dataclass(frozen=True)
class PolicySpec:
    """`stochastic`: the RL policies sample their actions (seeded per case) instead of taking the
    mode; deterministic argmax can stall a force policy on a stuck object, whose window then barely
    changes, so both are reported. Its results go to `<method>-stochastic/`."""

    method: str
    env_id: str
    checkpoint: str | None = None
    stochastic: bool = False

    def __post_init__(self):
        if self.method not in NAMES:
            raise ValueError(f"unknown method {self.method!r}; choose one of {', '.join(NAMES)}")
        if self.method in PLANNED_NAMES:
            raise ValueError(f"{self.method!r} is a planner, not a policy: `swrl-rlpd eval --method {self.method}` "
                             "runs it through swrl_rlpd/planning/baseline.py")
        if self.method not in RULE_NAMES and not self.checkpoint:
            raise ValueError(f"method {self.method!r} needs a checkpoint (--checkpoint or a trained --run)")
        if self.stochastic and self.method not in RL_NAMES:
            raise ValueError(f"--stochastic applies to the RL methods ({', '.join(RL_NAMES)}), not {self.method!r}")

    @property
    def label(self) -> str:
        """The results folder's name: the method, and `-stochastic` for sampled actions."""
        return f"{self.method}-stochastic" if self.stochastic else self.method


def make_policy(spec: PolicySpec, env: gym.Env):
    """An object with `reset()` and `act(obs) -> {"force": int, "redundant": array}`; deterministic
    unless `spec.stochastic`."""
    if spec.method in RULE_NAMES:
        from swrl_rlpd.policies.manual import ManualPolicy

        return ManualPolicy(env, near_limit_cut=spec.method == "manual")
    if spec.method == "bc":
        from swrl_rlpd.learners.bc import BCPolicy

        return BCPolicy.load(spec.checkpoint, object_name(env))
    from swrl_rlpd.learners.swrl_policy import load_policy

    return load_policy(spec.method, spec.checkpoint, env, deterministic=not spec.stochastic)


def policy_env_kwargs(spec: PolicySpec, env_kwargs: dict) -> dict:
    """`env_kwargs` with the `EnvConfig` fields the spec's checkpoint was trained with laid over its
    config: a policy acts through the S_R interface (e.g. the offset clamp) it learned with."""
    if spec.method not in RL_NAMES:
        return env_kwargs
    from swrl_rlpd.envs.articulated_env import EnvConfig
    from swrl_rlpd.learners.swrl_policy import trained_env_settings

    settings = trained_env_settings(spec.checkpoint, spec.method)
    if not settings:
        return env_kwargs
    return {**env_kwargs, "config": dataclasses.replace(env_kwargs.get("config") or EnvConfig(), **settings)}


def object_name(env: gym.Env) -> str:
    return str(env.unwrapped.object_name)


def run_episode(env: gym.Env, policy, case: dict, seed: int) -> tuple[dict, dict]:
    """One evaluation episode on an exact case: (metrics, traces)."""
    obs, info = env.reset(seed=seed, options={"case": case})
    policy.reset()
    joint_pos, manipulability = [info["joint_pos"]], [info["manipulability"]]
    return_sk = return_sr = 0.0
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        joint_pos.append(info["joint_pos"])
        manipulability.append(info["manipulability"])
        return_sk += info["reward_sk"]
        return_sr += info["reward_sr"]
        done = terminated or truncated
    base = env.unwrapped
    result = metrics.episode_metrics(
        joint_pos,
        manipulability,
        termination=info["termination"],
        policy_dt=float(base.dt),
        prismatic=get_object(object_name(env)).prismatic,
        return_sk=return_sk,
        return_sr=return_sr,
    )
    traces = {
        "joint_pos": [float(v) for v in joint_pos],
        "manipulability": [float(v) for v in manipulability],
    }
    return result, traces


# --- workers: one env + one policy each, built once per worker process -------------------------
def _make_worker(spec: PolicySpec, env_kwargs: dict) -> tuple:
    import torch

    torch.set_num_threads(1)  # W workers on W cores; intra-op threads would oversubscribe them
    env = gym.make(spec.env_id, **policy_env_kwargs(spec, env_kwargs))
    return env, make_policy(spec, env), spec.stochastic


def _run_case(worker: tuple, item: tuple[int, dict, int]) -> tuple[int, dict, dict]:
    env, policy, stochastic = worker
    index, case, seed = item
    if stochastic:
        import torch

        torch.manual_seed(seed)  # the sampled actions depend on the case, not on the worker's history
    result, traces = run_episode(env, policy, case, seed)
    return index, result, traces


def evaluate_cases(
    spec: PolicySpec, cases: list[dict], workers: int = 1, seed: int = 0, env_kwargs: dict | None = None,
    backend: BackendConfig | None = None,
) -> tuple[list[dict], list[dict]]:
    """Per-case metrics and traces, in case order; case i is reset with seed + i. The cases run on
    `backend` (default: `workers` local processes)."""
    if spec.checkpoint:  # a worker may start elsewhere (a Ray worker, another node's cwd)
        spec = dataclasses.replace(spec, checkpoint=str(Path(spec.checkpoint).resolve()))
    items = [(i, case, seed + i) for i, case in enumerate(cases)]
    results: list = [None] * len(cases)
    traces: list = [None] * len(cases)
    bar = tqdm(total=len(cases), desc=f"eval {spec.label}", unit="case")
    try:
        with (
            open_executor(backend, workers) as executor,
            contextlib.closing(executor.map(_run_case, items, setup=_make_worker,
                                            setup_args=(spec, env_kwargs or {}), ordered=False)) as outputs,
        ):
            for index, result, trace in outputs:
                results[index], traces[index] = result, trace
                bar.update()
                bar.set_postfix(articulated=f"{result['articulated']:.3g}")
    finally:
        bar.close()
    return results, traces


# --- run-folder layout -------------------------------------------------------------------------
def eval_dir(run: str | Path, object_name: str, method: str) -> Path:
    return Path(run) / "eval" / object_name / method


def read_results(folder: str | Path) -> dict:
    path = Path(folder) / "results.json"
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: run `swrl-rlpd eval` for this method first")
    return json.loads(path.read_text())


def _write(folder: Path, spec: PolicySpec, env: dict, cases: list[dict], per_case: list[dict], traces: list[dict],
           summary: dict) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    save_cases(folder / "cases.json", summary["object"], cases)
    (folder / "traces.json").write_text(json.dumps(traces) + "\n")
    results = {"spec": asdict(spec), "env": env, "summary": summary, "per_case": per_case}
    (folder / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    with open(folder / "per_case.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["case"] + list(per_case[0]))
        writer.writeheader()
        for i, row in enumerate(per_case):
            writer.writerow({"case": i, **row})


def task_settings(env_fields: dict) -> dict:
    """The task fields (articulated_env.TASK_FIELDS) among a results file's changed EnvConfig fields."""
    from swrl_rlpd.envs.articulated_env import TASK_FIELDS

    return {k: env_fields[k] for k in TASK_FIELDS if k in env_fields}


def with_task_settings(env_kwargs: dict, env_fields: dict) -> dict:
    """`env_kwargs` with the task of `env_fields` (a method's episodes) laid over its config: Manual,
    the reference of every RMP, runs with the same values as the method it is compared with."""
    from swrl_rlpd.envs.articulated_env import with_task_fields

    return with_task_fields(env_kwargs, **task_settings(env_fields))


def manual_results(run: Path, env_id: str, name: str, cases: list[dict], workers: int, seed: int, env_kwargs: dict,
                   backend: BackendConfig | None) -> list[dict]:
    """Manual's per-case metrics on `cases` in the task of `env_kwargs`: from RUN/eval/<object>/manual/
    when it holds these cases in that task, else evaluated there now (the RMP's reference for every
    other method, the planner's too)."""
    from swrl_rlpd.envs.articulated_env import changed_fields, env_config_from

    folder = eval_dir(run, name, "manual")
    wanted = task_settings(changed_fields(env_config_from(env_kwargs.get("config"))))
    if (folder / "results.json").exists() and load_cases(folder / "cases.json", name) == cases:
        stored = read_results(folder)
        if task_settings(stored.get("env", {})) == wanted:
            return stored["per_case"]
    return evaluate_method(run, PolicySpec("manual", env_id), cases, workers, seed, env_kwargs, backend)["per_case"]


def evaluate_method(
    run: str | Path,
    spec: PolicySpec,
    cases: list[dict],
    workers: int = 1,
    seed: int = 0,
    env_kwargs: dict | None = None,
    backend: BackendConfig | None = None,
) -> dict:
    """Evaluate `spec` on `cases` (on `backend`), compute RMP against Manual on the same cases,
    write the folder."""
    from swrl_rlpd.envs.articulated_env import EnvConfig, changed_fields

    env_kwargs = env_kwargs or {}
    probe = gym.make(spec.env_id, **policy_env_kwargs(spec, env_kwargs))
    name = object_name(probe)
    make_policy(spec, probe)  # a bad checkpoint fails here, not in a pool initializer (which respawns)
    # the EnvConfig fields the episodes ran with that differ from the defaults (the force set, a
    # checkpoint's S_R interface), so that a results file says which task it measured
    env_fields = changed_fields(probe.unwrapped.config) if isinstance(getattr(probe.unwrapped, "config", None), EnvConfig) else {}
    probe.close()
    cases = [make_case(get_object(name), case) for case in cases]  # the form cases.json stores
    per_case, traces = evaluate_cases(spec, cases, workers, seed, env_kwargs, backend)
    if spec.method == "manual":
        manual = per_case
    else:
        manual = manual_results(Path(run), spec.env_id, name, cases, workers, seed,
                                with_task_settings(env_kwargs, env_fields), backend)
    theta_manual = np.array([c["articulated"] for c in manual])
    for case_metrics, value in zip(per_case, metrics.rmp([c["articulated"] for c in per_case], theta_manual)):
        case_metrics["rmp"] = float(value)
    summary = metrics.aggregate(per_case, manual)
    summary.update(object=name, method=spec.method, seed=seed, stochastic=spec.stochastic)
    _write(eval_dir(run, name, spec.label), spec, env_fields, cases, per_case, traces, summary)
    return {"summary": summary, "per_case": per_case}


def _render_in_process(spec: PolicySpec, case: dict, seed: int, env_kwargs: dict) -> np.ndarray:
    env = gym.make(spec.env_id, render_mode="rgb_array", **policy_env_kwargs(spec, env_kwargs))
    try:
        run_episode(env, make_policy(spec, env), case, seed)
        return np.asarray(env.render())
    finally:
        env.close()


def render_final_pose(spec: PolicySpec, case: dict, seed: int, env_kwargs: dict | None = None) -> np.ndarray:
    """Replay one case with rendering on and return the RGB image of the last state.

    It runs in a fresh process because MuJoCo picks its OpenGL backend when it is first imported:
    MUJOCO_GL as the user set it, else EGL when there is no display (headless machines)."""
    previous = os.environ.get("MUJOCO_GL")
    os.environ["MUJOCO_GL"] = previous or ("glfw" if os.environ.get("DISPLAY") else "egl")
    try:
        with mp.get_context("spawn").Pool(1) as pool:
            return pool.apply(_render_in_process, (spec, case, seed, env_kwargs or {}))
    finally:
        if previous is None:
            os.environ.pop("MUJOCO_GL")
