"""The CBiRRT baseline on a case set: the one code path of `swrl-rlpd plan`, `eval --method cbirrt`
and `compare --methods ...,cbirrt`. Per case and attempt: reset the env on the case (seed + case
index, as `eval`), plan from the held start (cbirrt.py), execute the path (execute.py). Attempt k
of case i is seeded by `attempt_seed(seed, i, k)` and runs in a fresh process, the only way OMPL
takes a seed (cbirrt.py), which also bounds it by a hard time limit: a planner that overruns its
own limit far (a hang in a callback) is killed and reported as a failed attempt. Manual runs on
the same cases through `eval`'s runner for the RMP (or is reused from RUN/eval/<object>/manual/
when that holds the same cases). Written to `RUN/eval/<object>/cbirrt/` beside Manual:
- `cases.json`, `results.json` (config, summary, one row per attempt), `per_attempt.csv`,
  `traces.json` (the executed object joint and manipulability per attempt).
A failed plan executes nothing: its row has articulated 0, termination "plan_failed", and counts in
the means over all attempts; the summary also gives the means over the successful attempts.
"""

from __future__ import annotations

import csv
import json
import math
import multiprocessing as mp
import time
import traceback
from dataclasses import asdict
from pathlib import Path

import gymnasium as gym
import numpy as np

import swrl_rlpd  # noqa: F401  (registers the envs, also in the attempts' spawned processes)
from swrl_rlpd.envs.cases import make_case, save_cases
from swrl_rlpd.envs.objects import get_object
from swrl_rlpd.eval import metrics
from swrl_rlpd.eval.evaluate import eval_dir, manual_results, object_name
from swrl_rlpd.executor import BackendConfig
from swrl_rlpd.methods import BY_NAME
from swrl_rlpd.planning.cbirrt import PlannerConfig, attempt_seed, plan
from swrl_rlpd.planning.constraint import DIM, HeldGrasp
from swrl_rlpd.planning.execute import ExecutionConfig, execute
from swrl_rlpd.planning.options import PlanOptions

METHOD = BY_NAME["cbirrt"].name
# a failed plan leaves the arm holding still
FAILED = {
    "articulated": 0.0, "final_joint_pos": float("nan"), "manipulability_mean": float("nan"),
    "manipulability_min": float("nan"), "termination": "plan_failed", "steps": 0, "episode_time_s": 0.0,
    "return_sk": 0.0, "return_sr": 0.0, "executed_reversals": 0,
}
# an attempt's process may run this long past twice its planning and simplification budget (env
# start, reach probe, execution: seconds here) before it counts as hung
HARD_LIMIT_MARGIN_S = 120.0


def planner_config(options: PlanOptions, prismatic: bool) -> PlannerConfig:
    """The planner settings of `options` (its target in deg, or m for a prismatic joint)."""
    target = None if options.target is None else (options.target if prismatic else math.radians(options.target))
    return PlannerConfig(time_limit=options.time_limit, target=target, simplify_time=options.simplify_time)


def hard_limit_s(planner: PlannerConfig) -> float:
    """Seconds an attempt's process may run before it counts as hung."""
    return 2.0 * (planner.time_limit + planner.simplify_time) + HARD_LIMIT_MARGIN_S


def run_attempt(env, case: dict, reset_seed: int, seed: int, planner: PlannerConfig,
                execution: ExecutionConfig) -> tuple[dict, dict, np.ndarray]:
    """(row, traces, planned path) of one planning attempt on one case, in this process (reproducible
    only as the process's first attempt: `row["reproducible"]`)."""
    env.reset(seed=reset_seed, options={"case": case})
    held = HeldGrasp(env.unwrapped)
    result = plan(held, planner, seed=seed)
    prismatic = env.unwrapped.decl.joint_type == "slide"
    row = {
        "seed": seed, "reproducible": result.reproducible,
        "plan_success": result.success, "plan_status": result.status, "planning_time_s": result.planning_time_s,
        "target": metrics.to_report_units(result.target - held.start[-1], prismatic),
        "path_states": len(result.path), "path_length": result.path_length, "planned_reversals": result.reversals,
    }
    if not result.success:
        return {**row, **FAILED}, {"joint_pos": [], "manipulability": []}, result.path
    executed, traces = execute(env, held, result.path, execution, planner.reversal_threshold)
    return {**row, **executed}, traces, result.path


def _attempt_process(conn, env_id: str, case: dict, reset_seed: int, seed: int, planner: PlannerConfig,
                     execution: ExecutionConfig) -> None:
    """An attempt's process: sends ("done", run_attempt's result) or ("error", the traceback)."""
    try:
        env = gym.make(env_id)
        try:
            conn.send(("done", run_attempt(env, case, reset_seed, seed, planner, execution)))
        finally:
            env.close()
    except BaseException:
        conn.send(("error", traceback.format_exc()))
    finally:
        conn.close()


def attempt_in_fresh_process(env_id: str, case: dict, reset_seed: int, seed: int, planner: PlannerConfig,
                             execution: ExecutionConfig, hard_limit: float | None = None) -> tuple[dict, dict, np.ndarray]:
    """`run_attempt` in a fresh (spawned) process, so OMPL's samplers are seeded by `seed`. A process
    that outlives `hard_limit` (default `hard_limit_s(planner)`) is killed, one that dies silently is
    reaped: both are failed attempts; an exception in it is raised here with its traceback."""
    hard_limit = hard_limit_s(planner) if hard_limit is None else hard_limit
    context = mp.get_context("spawn")
    receive, send = context.Pipe(duplex=False)
    process = context.Process(target=_attempt_process, args=(send, env_id, case, reset_seed, seed, planner, execution),
                              daemon=True)
    began = time.perf_counter()
    process.start()
    send.close()  # the child's end: EOF here when the child dies
    message, died = None, False
    try:
        if receive.poll(hard_limit):
            message = receive.recv()
    except EOFError:
        died = True
    finally:
        if process.is_alive():
            process.kill()
        process.join()
        receive.close()
    if message is None:
        status = (f"the attempt's process died (exit code {process.exitcode})" if died
                  else f"killed at the hard time limit ({hard_limit:.3g} s)")
        row = {"seed": seed, "reproducible": False, "plan_success": False, "plan_status": status,
               "planning_time_s": time.perf_counter() - began, "target": float("nan"), "path_states": 0,
               "path_length": 0.0, "planned_reversals": 0, **FAILED}
        return row, {"joint_pos": [], "manipulability": []}, np.zeros((0, DIM))
    kind, payload = message
    if kind == "error":
        raise RuntimeError(f"planning attempt with seed {seed} failed in its process:\n{payload}")
    return payload


def summarise(rows: list[dict], manual_rows: list[dict]) -> dict:
    """The evaluation's aggregate over all attempts (RMP against Manual on each attempt's case),
    with the planning figures and the means over the successful attempts."""
    summary = metrics.aggregate(rows, manual_rows)
    ok = [r for r in rows if r["plan_success"]]
    mean = (lambda key: float(np.mean([r[key] for r in ok])) if ok else float("nan"))
    summary.update(
        n_attempts=len(rows),
        plan_success_rate=len(ok) / len(rows),
        planning_time_mean_s=float(np.mean([r["planning_time_s"] for r in rows])),
        planning_time_success_mean_s=mean("planning_time_s"),
        articulated_success_mean=mean("articulated"),
        path_length_mean=mean("path_length"),
        planned_reversals_mean=mean("planned_reversals"),
        reproducible=all(r["reproducible"] for r in rows),
        executed_reversals_mean=mean("executed_reversals"),
        execution_time_mean_s=mean("episode_time_s"),
    )
    if ok:
        theta = np.array([r["articulated"] for r in ok])
        theta_manual = np.array([m["articulated"] for r, m in zip(rows, manual_rows) if r["plan_success"]])
        summary["rmp_success_mean"] = float(metrics.rmp(theta, theta_manual).mean())
    return summary


def write(folder: Path, name: str, cases: list[dict], config: dict, rows: list[dict], traces: list[dict], summary: dict) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    save_cases(folder / "cases.json", name, cases)
    (folder / "traces.json").write_text(json.dumps(traces) + "\n")
    (folder / "results.json").write_text(json.dumps({"config": config, "summary": summary, "per_attempt": rows}, indent=1) + "\n")
    with open(folder / "per_attempt.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def evaluate(run: str | Path, env_id: str, cases: list[dict], options: PlanOptions, seed: int = 0,
             workers: int = 1, backend: BackendConfig | None = None, config: dict | None = None,
             execution: ExecutionConfig | None = None) -> dict:
    """Manual and CBiRRT on `cases` (`options.attempts` per case, one after the other so that each
    plans on a core of its own; `workers` and `backend` run Manual's episodes), written to
    RUN/eval/<object>/; {"summary", "per_attempt"}."""
    if seed < 0:
        raise ValueError(f"--seed must be >= 0 (the attempts' seeds derive from it), got {seed}")
    execution = execution or ExecutionConfig()
    probe = gym.make(env_id)
    name = object_name(probe)
    probe.close()
    decl = get_object(name)
    cases = [make_case(decl, c) for c in cases]  # the form cases.json stores
    planner = planner_config(options, decl.prismatic)
    manual = manual_results(Path(run), env_id, name, cases, workers, seed, {}, backend)
    rows, traces, manual_rows = [], [], []
    for i, case in enumerate(cases):
        for k in range(options.attempts):
            row, trace, _ = attempt_in_fresh_process(env_id, case, seed + i, attempt_seed(seed, i, k), planner, execution)
            rows.append({"case": i, "attempt": k, **row})
            traces.append(trace)
            manual_rows.append(manual[i])
            print(f"case {i} attempt {k}: {row['plan_status']}, planned in {row['planning_time_s']:.2f} s, "
                  f"articulated {row['articulated']:.3g} (Manual {manual[i]['articulated']:.3g})", flush=True)
    for row, value in zip(rows, metrics.rmp([r["articulated"] for r in rows], [m["articulated"] for m in manual_rows])):
        row["rmp"] = float(value)
    summary = summarise(rows, manual_rows)
    summary.update(object=name, method=METHOD, seed=seed)
    config = {**(config or {}), "env": env_id, "seed": seed, "options": asdict(options), "planner": asdict(planner),
              "execution": asdict(execution)}
    write(eval_dir(run, name, METHOD), name, cases, config, rows, traces, summary)
    return {"summary": summary, "per_attempt": rows}
