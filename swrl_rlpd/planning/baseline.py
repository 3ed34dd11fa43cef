"""The CBiRRT baseline on a case set. Per case and attempt: reset the env on the case (seed + case
index, as `eval`), plan from the held start (cbirrt.py), execute the path (execute.py). Manual runs on the same cases through `eval`'s
runner for the RMP. Written to `RUN/eval/<object>/cbirrt/` beside `RUN/eval/<object>/manual/`:
- `cases.json`, `results.json` (config, summary, one row per attempt), `per_attempt.csv`,
  `traces.json` (the executed object joint and manipulability per attempt).
A failed plan executes nothing: its row has articulated 0, termination "plan_failed", and counts in
the means over all attempts; the summary also gives the means over the successful attempts.
"""

from __future__ import annotations

import csv
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from swrl_rlpd.envs.cases import save_cases
from swrl_rlpd.eval import metrics
from swrl_rlpd.eval.evaluate import PolicySpec, eval_dir, evaluate_method, object_name
from swrl_rlpd.planning.cbirrt import PlannerConfig, plan
from swrl_rlpd.planning.constraint import HeldGrasp
from swrl_rlpd.planning.execute import ExecutionConfig, execute

METHOD = "cbirrt"
# a failed plan leaves the arm holding still
FAILED = {
    "articulated": 0.0, "final_joint_pos": float("nan"), "manipulability_mean": float("nan"),
    "manipulability_min": float("nan"), "termination": "plan_failed", "steps": 0, "episode_time_s": 0.0,
    "return_sk": 0.0, "return_sr": 0.0, "executed_reversals": 0,
}


def run_attempt(env, case: dict, reset_seed: int, attempt_seed: int, planner: PlannerConfig,
                execution: ExecutionConfig) -> tuple[dict, dict]:
    """(row, traces) of one planning attempt on one case."""
    env.reset(seed=reset_seed, options={"case": case})
    held = HeldGrasp(env.unwrapped)
    result = plan(held, planner, seed=attempt_seed)
    prismatic = env.unwrapped.decl.joint_type == "slide"
    row = {
        "plan_success": result.success, "plan_status": result.status, "planning_time_s": result.planning_time_s,
        "target": metrics.to_report_units(result.target - held.start[-1], prismatic),
        "path_states": len(result.path), "path_length": result.path_length, "planned_reversals": result.reversals,
    }
    if not result.success:
        return {**row, **FAILED}, {"joint_pos": [], "manipulability": []}
    executed, traces = execute(env, held, result.path, execution, planner.reversal_threshold)
    return {**row, **executed}, traces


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


def run(env, env_id: str, cases: list[dict], attempts: int, planner: PlannerConfig, execution: ExecutionConfig,
        out: str | Path, seed: int = 0, config: dict | None = None) -> dict:
    """Manual and CBiRRT on `cases` (`attempts` per case), written to OUT/eval/<object>/; the summary."""
    name = object_name(env)
    manual = evaluate_method(out, PolicySpec("manual", env_id), cases, seed=seed)["per_case"]
    rows, traces, manual_rows = [], [], []
    for i, case in enumerate(cases):
        for attempt in range(attempts):
            row, trace = run_attempt(env, case, seed + i, attempt, planner, execution)
            rows.append({"case": i, "attempt": attempt, **row})
            traces.append(trace)
            manual_rows.append(manual[i])
            print(f"case {i} attempt {attempt}: {row['plan_status']}, planned in {row['planning_time_s']:.2f} s, "
                  f"articulated {row['articulated']:.3g} (Manual {manual[i]['articulated']:.3g})", flush=True)
    for row, value in zip(rows, metrics.rmp([r["articulated"] for r in rows], [m["articulated"] for m in manual_rows])):
        row["rmp"] = float(value)
    summary = summarise(rows, manual_rows)
    summary.update(object=name, method=METHOD)
    config = {**(config or {}), "seed": seed, "attempts": attempts, "planner": asdict(planner),
              "execution": asdict(execution)}
    write(eval_dir(out, name, METHOD), name, cases, config, rows, traces, summary)
    return summary
