"""`report.md` + PNGs from run folders: the paper's Table I with our numbers beside the paper's.

Inputs are only what the runs wrote: `RUN/eval/<object>/<method>/results.json` (+ `traces.json`,
`cases.json`) from `swrl-rlpd eval`, and for training runs `RUN/config.json` + `RUN/train_log.csv`.
Every number in the report names the folder it comes from, so it can be traced to its command.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

from swrl_rlpd.envs.cases import load_cases
from swrl_rlpd.envs.objects import get_object
from swrl_rlpd.envs.registration import ENV_IDS
from swrl_rlpd.eval import plots
from swrl_rlpd.eval.evaluate import PolicySpec, render_final_pose
from swrl_rlpd.eval.seeds import run_labels, seeds_section
from swrl_rlpd.eval.paper_table import (
    OBJECT_TITLES,
    OBJECTS,
    PAPER_PLANNING,
    PAPER_TABLE_I,
)
from swrl_rlpd.methods import PLANNED_NAMES, TABLE_I_NAMES, TITLES

TRAIN_CONFIG = "config.json"
STOCHASTIC = "-stochastic"  # the key suffix (and folder suffix) of a sampled-action evaluation
TRAIN_LOG = "train_log.csv"


@dataclass
class EvalEntry:
    folder: Path
    results: dict

    @property
    def summary(self) -> dict:
        return self.results["summary"]

    def traces(self) -> list[dict]:
        return json.loads((self.folder / "traces.json").read_text())

    def cases(self) -> list[dict]:
        return load_cases(self.folder / "cases.json")


def find_evaluations(runs: list[Path]) -> list[EvalEntry]:
    """Every evaluation under the run folders, in their order (the Table I methods, the rules and the
    planning baseline), once each: a rule's evaluation that several runs repeat on the same cases
    (each run's Manual) counts once, from the last of those folders (`compare` gives Manual's own
    folder last)."""
    found: dict[str, EvalEntry] = {}
    for run in runs:
        for path in sorted(run.glob("eval/*/*/results.json")):
            results = json.loads(path.read_text())
            # what was run and what came of each case: a rule's summary also names its run's seed
            identity = json.dumps([results.get("spec"), results.get("per_case", results["summary"])], sort_keys=True)
            found[identity] = EvalEntry(path.parent, results)  # keeps the first one's place in the order
    return list(found.values())


def _key(entry: EvalEntry) -> tuple[str, str]:
    """(object, method), a sampled-action evaluation under "<method>-stochastic" so that it never
    stands in for the deterministic one."""
    s = entry.summary
    return s["object"], f"{s['method']}{STOCHASTIC}" if s.get("stochastic") else s["method"]


def first_evaluations(entries: list[EvalEntry]) -> dict[tuple[str, str], EvalEntry]:
    """(object, method) -> the evaluation of the first run folder that has it: Table I shows one
    number a cell, the run given first (list the main row first); the Evaluations table lists every
    one."""
    first: dict[tuple[str, str], EvalEntry] = {}
    for entry in entries:
        first.setdefault(_key(entry), entry)
    return first


def find_training_runs(runs: list[Path]) -> list[tuple[Path, dict]]:
    out = []
    for run in runs:
        if (run / TRAIN_CONFIG).exists() and (run / TRAIN_LOG).exists():
            out.append((run, json.loads((run / TRAIN_CONFIG).read_text())))
    return out


def _fmt(value: float | None, prismatic: bool) -> str:
    if value is None or math.isnan(value):
        return "-"
    return f"{value:.3f} m" if prismatic else f"{value:.1f} deg"


def _cell(object_name: str, method: str, evals: dict) -> str:
    prismatic = get_object(object_name).prismatic
    paper_value, paper_rmp = PAPER_TABLE_I[object_name][method]
    paper = f"paper {_fmt(paper_value, prismatic)} ({paper_rmp:+.1f}%)"
    entry = evals.get((object_name, method))
    if entry is None:
        return f"not run / {paper}"
    s = entry.summary
    return f"**{_fmt(s['articulated_mean'], prismatic)} ({s['rmp_mean']:+.1f}%)** / {paper}"


def _table_i(evals: dict) -> list[str]:
    lines = ["| object | " + " | ".join(TITLES[m] for m in TABLE_I_NAMES) + " |"]
    lines.append("|---" * (len(TABLE_I_NAMES) + 1) + "|")
    for obj in OBJECTS:
        lines.append(f"| {OBJECT_TITLES[obj]} | " + " | ".join(_cell(obj, m, evals) for m in TABLE_I_NAMES) + " |")
    return lines


def _details(entries: list[EvalEntry], out: Path) -> list[str]:
    lines = [
        "| object | method | run | cases | articulated mean +- std | RMP | manipulability mean | "
        "episode time [s] | terminations | checkpoint | results |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    entries = sorted(entries, key=_key)  # stable: a method's runs stay in the order given
    keys = [_key(e) for e in entries]
    methods = [key.removesuffix(STOCHASTIC) for _, key in keys]
    runs = run_labels([(e.folder, obj, method) for e, (obj, _), method in zip(entries, keys, methods)])
    for entry, (obj, key), method, run in zip(entries, keys, methods, runs):
        if method in PLANNED_NAMES:
            continue  # the planning baseline has its own section
        title = TITLES[method] + (", stochastic actions" if key != method else "")
        s = entry.summary
        prismatic = get_object(obj).prismatic
        terminations = ", ".join(f"{k or 'running'}: {v}" for k, v in sorted(s["terminations"].items()))
        checkpoint = entry.results["spec"].get("checkpoint") or "-"
        rel = Path(_relative(entry.folder, out))
        lines.append(
            f"| {obj} | {title} | {run} | {s['n_cases']} | {_fmt(s['articulated_mean'], prismatic)} "
            f"+- {_fmt(s['articulated_std'], prismatic)} | {s['rmp_mean']:+.1f}% | "
            f"{s['manipulability_mean']:.4f} | {s['episode_time_mean_s']:.2f} | {terminations} | "
            f"`{checkpoint}` | [{rel}]({rel / 'results.json'}) |"
        )
    return lines


def _planning(evals: dict, out: Path) -> list[str]:
    """The CBiRRT rows (`swrl-rlpd plan`, `eval --method cbirrt`), beside the paper's figures, where a
    run folder has them."""
    rows = [(obj, entry) for (obj, method), entry in sorted(evals.items()) if method in PLANNED_NAMES]
    if not rows:
        return []
    lines = [
        "",
        "## Planning baseline (CBiRRT)",
        "",
        "| object | attempts | solved | planning time [s] | articulated (all attempts) | RMP | object-joint reversals | "
        "the paper | results |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for obj, entry in rows:
        s, prismatic = entry.summary, get_object(obj).prismatic
        paper = PAPER_PLANNING.get(obj)
        paper_cell = (f"{_fmt(paper['articulated'], prismatic)} ({paper['rmp']:+.1f}%), {paper['planning_time_s']} s"
                      if paper else "-")
        rel = Path(_relative(entry.folder, out))
        lines.append(
            f"| {obj} | {s['n_attempts']} | {s['plan_success_rate']:.0%} | {s['planning_time_mean_s']:.1f} | "
            f"**{_fmt(s['articulated_mean'], prismatic)}** | {s['rmp_mean']:+.1f}% | {s['executed_reversals_mean']:.1f} | "
            f"{paper_cell} | [{rel}]({rel / 'results.json'}) |"
        )
    return lines


def _relative(path: Path, start: Path) -> str:
    return os.path.relpath(path.resolve(), start.resolve())


def _training_section(training: list[tuple[Path, dict]], out: Path) -> tuple[list[str], list[str]]:
    lines = ["| run | trainer | env | preset | env steps | episodes | wall time [s] | config |", "|---|---|---|---|---|---|---|---|"]
    figures = []
    by_object: dict[str, dict[str, dict]] = {}
    for run, config in training:
        log = plots.read_train_log(run / TRAIN_LOG)
        episodes = len(log.get("env_step", []))
        summary_path = run / "train_summary.json"
        summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
        trainer, settings = config.get("trainer", "?"), config.get("run", {})
        env_id = settings.get("env", "?")
        rel = _relative(run, out)
        lines.append(
            f"| {rel} | {trainer} | {env_id} | {settings.get('preset', '?')} | "
            f"{summary.get('env_steps', '?')} | {episodes} | {summary.get('wall_s', float('nan')):.0f} | "
            f"[config.json]({rel}/{TRAIN_CONFIG}) |"
        )
        obj = ENV_IDS.get(env_id, env_id)
        if trainer in ("swrl", "vanilla") and episodes:
            by_object.setdefault(obj, {})[TITLES[trainer]] = log
    for obj, logs in sorted(by_object.items()):
        name = f"training_return_{obj}.png"
        plots.training_returns(logs, f"episode return during training: {OBJECT_TITLES.get(obj, obj)}", out / name)
        figures.append(f"![training return {obj}]({name})")
    return lines, figures


def _manipulability_figures(evals: dict, out: Path) -> list[str]:
    figures = []
    for obj in OBJECTS:
        traces = {
            TITLES[m]: evals[(obj, m)].traces() for m in ("swrl", "manual")
            if (obj, m) in evals and (evals[(obj, m)].folder / "traces.json").exists()  # shipped results keep none
        }
        if not traces:
            continue
        name = f"manipulability_{obj}.png"
        title = f"manipulability vs joint position: {OBJECT_TITLES[obj]}"
        plots.manipulability(traces, get_object(obj).prismatic, title, out / name)
        figures.append(f"![manipulability {obj}]({name})")
    return figures


def _snapshots(evals: dict, out: Path) -> tuple[list[str], list[str]]:
    """Final pose of case 0 per object, with SwRL where it was evaluated, else Manual."""
    figures, notes = [], []
    for obj in OBJECTS:
        entry = evals.get((obj, "swrl")) or evals.get((obj, "manual"))
        if entry is None:
            continue
        spec = PolicySpec(**entry.results["spec"])
        try:
            image = render_final_pose(spec, entry.cases()[0], seed=entry.summary.get("seed", 0))
        except Exception as err:  # no OpenGL backend (EGL/OSMesa), or a renderer that cannot start
            notes.append(f"- snapshot of {obj} skipped: rendering unavailable ({type(err).__name__}: {err})")
            continue
        name = f"snapshot_{obj}.png"
        plots.snapshot(image, f"{OBJECT_TITLES[obj]}: final pose, {TITLES[spec.method]}, case 0", out / name)
        figures.append(f"![snapshot {obj}]({name})")
    return figures, notes


def build_report(runs: list[str | Path], out: str | Path, snapshots: bool = True) -> Path:
    runs = [Path(r) for r in runs]
    missing = [str(r) for r in runs if not r.is_dir()]
    if missing:
        raise FileNotFoundError(f"run folders not found: {', '.join(missing)}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    entries = find_evaluations(runs)
    evals = first_evaluations(entries)
    if not evals:
        raise FileNotFoundError(
            f"no evaluations under {', '.join(map(str, runs))}: run `swrl-rlpd eval --run RUN ...` first"
        )
    training_lines, training_figures = _training_section(find_training_runs(runs), out)
    snapshot_figures, notes = _snapshots(evals, out) if snapshots else ([], ["- snapshots not requested"])
    lines = [
        "# SwRL results",
        "",
        "Average articulated joint position over the evaluated cases and RMP against Manual on the",
        "same cases (per case, clipped to [-100, 100] %, then averaged). **Ours in bold** / the paper's",
        "Table I. Runs: " + ", ".join(f"`{r}`" for r in runs) + ". Where several runs evaluate a method",
        "on an object, Table I shows the first of them given, and Evaluations lists them all.",
        "",
        *_table_i(evals),
        "",
        "## Evaluations",
        "",
        *_details(entries, out),
        *seeds_section(runs),
        *_planning(evals, out),
        "",
        "## Training runs",
        "",
        *training_lines,
        "",
        *training_figures,
        "",
        "## Manipulability along the motion",
        "",
        *_manipulability_figures(evals, out),
        "",
        "## Final poses",
        "",
        *snapshot_figures,
        *notes,
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
