"""Each method across its training seeds, and SwRL's lead over it paired over the same cases.

One run folder is one trained seed of one method: its `config.json` (RL trainers) or
`checkpoint/config.json` (BC) names the trainer and the seed, and its deterministic evaluation of
that method (`eval/<object>/<method>/results.json`) holds the per-case RMP against Manual. Per
object and method: the RMP of every seed, their mean and the standard error over seeds. Where SwRL
has the same seed evaluated on the same cases, SwRL's per-case RMP minus the method's, averaged
over the cases for each seed, then over the seeds: with one seed the case-to-case spread says
little, since another seed moves every case at once.

A rule other than Manual (the diagnostic `manual-nocut`) has no training seed: its one evaluation
is paired with every SwRL seed.

Runs of one method with different settings (another preset, a flag such as `--vanilla-bc-rows
all`) are rows of their own, named by the flags that set them apart; SwRL, the reference, must
come in one setting.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

from swrl_rlpd.methods import RULE_NAMES, TITLES

REFERENCE = "swrl"
RULE_SEED = None  # the by-seed key of a rule's one evaluation
PAIRED_RULES = tuple(r for r in RULE_NAMES if r != "manual")  # Manual is every RMP's reference
# run-config fields that say how a run was executed or where it went, not what it learnt
NOT_SETTINGS = frozenset({"out", "seed", "resume", "quiet", "device", "torch_threads", "parallel_learners",
                          "learner_backend", "act_while_learning", "checkpoint_every", "dataset"})

Setting = tuple[tuple[str, str], ...]


def _trainer_seed_setting(run: Path) -> tuple[str, int, Setting] | None:
    config = run / "config.json"
    if config.exists():
        data = json.loads(config.read_text())
        if "trainer" in data and "run" in data:
            fields = data["run"]
            # a field an older run lacks is one it left at its default (None)
            setting = tuple(sorted((k, json.dumps(v)) for k, v in fields.items() if k not in NOT_SETTINGS and v is not None))
            return data["trainer"], int(fields.get("seed", 0)), setting
    bc = run / "checkpoint" / "config.json"
    if bc.exists():
        data = json.loads(bc.read_text())
        if "bc" in data:
            return "bc", int(data["bc"].get("seed", 0)), ()
    return None


def seeded_evaluations(runs: list[Path]) -> dict[tuple[str, str, Setting], dict[int, Path]]:
    """(object, method, setting) -> {training seed (RULE_SEED for a rule): the folder of its
    deterministic evaluation}. Two
    run folders with the same object, method, setting and seed are refused: which one counts would
    be a guess."""
    found: dict[tuple[str, str, Setting], dict[int, Path]] = {}
    for run in runs:
        trained = _trainer_seed_setting(run)
        evaluated = [(r, RULE_SEED, ()) for r in PAIRED_RULES] + ([trained] if trained else [])
        for method, seed, setting in evaluated:
            _add_evaluations(found, run, method, seed, setting)
    return found


def _add_evaluations(found: dict, run: Path, method: str, seed: int | None, setting: Setting) -> None:
    for path in sorted(run.glob(f"eval/*/{method}/results.json")):
        summary = json.loads(path.read_text())["summary"]
        if summary.get("stochastic"):
            continue
        by_seed = found.setdefault((summary["object"], method, setting), {})
        if seed in by_seed:
            which = "an evaluation of the rule" if seed is RULE_SEED else f"seed {seed} in the same setting"
            raise ValueError(
                f"{by_seed[seed].parent} and {path.parent} both hold {method} {which} on {summary['object']}: "
                "pass one run folder per seed"
            )
        by_seed[seed] = path.parent


def _labels(keys) -> dict:
    """Each (object, method, setting) -> the flags that set it apart from the method's other
    settings on that object ("" where it has one setting, or for the setting the others add to)."""
    labels = {}
    for obj, method, setting in keys:
        others = [s for o, m, s in keys if (o, m) == (obj, method) and s != setting]
        shared = set.intersection(set(setting), *map(set, others)) if others else set(setting)
        labels[obj, method, setting] = ", ".join(
            f"--{k.replace('_', '-')} {json.loads(v)}" for k, v in setting if (k, v) not in shared
        )
    return labels


def run_labels(evaluations: list[tuple[Path, str, str]]) -> list[str]:
    """For (evaluation folder RUN/eval/<object>/<method>, object, method): the training seed of RUN
    and the flags that set its setting apart from the method's other settings among them, as the
    seeds section names its rows ("-" for a rule or a run that names no trainer)."""
    found = [_trainer_seed_setting(folder.parents[2]) for folder, _, _ in evaluations]
    keys = [(obj, method, f[2]) for (_, obj, method), f in zip(evaluations, found) if f and f[0] == method]
    labels = _labels(keys)
    out = []
    for (_, obj, method), f in zip(evaluations, found):
        if not f or f[0] != method:
            out.append("-")
            continue
        flags = labels[obj, method, f[2]]
        out.append(f"seed {f[1]}" + (f", {flags}" if flags else ""))
    return out


def _per_case(folder: Path) -> tuple[list[float], list]:
    results = json.loads((folder / "results.json").read_text())
    cases = json.loads((folder / "cases.json").read_text()) if (folder / "cases.json").exists() else None
    return [float(row["rmp"]) for row in results["per_case"]], cases


def _mean_se(values: list[float]) -> str:
    mean = statistics.fmean(values)
    if len(values) < 2:
        return f"{mean:+.1f} %"
    return f"{mean:+.1f} +- {statistics.stdev(values) / math.sqrt(len(values)):.1f} %"


def paired_with_swrl(evaluations: dict[tuple[str, str, Setting], dict[int, Path]]) -> list[dict]:
    """One row per (object, method, setting), SwRL first: RMP per seed, and SwRL's per-case lead
    per shared seed."""
    per_case = {(key, seed): _per_case(folder) for key, by_seed in evaluations.items() for seed, folder in by_seed.items()}
    labels = _labels(list(evaluations))
    rows = []
    for key, by_seed in sorted(evaluations.items(), key=lambda item: (item[0][0], item[0][1] != REFERENCE, item[0][1:])):
        obj, method, _ = key
        references = [k for k in evaluations if k[:2] == (obj, REFERENCE)]
        if len(references) > 1:
            raise ValueError(
                f"SwRL on {obj} comes in {len(references)} settings ("
                + "; ".join(labels[k] or "the shared one" for k in references)
                + "): pass the run folders of one SwRL setting, the reference every row is paired with"
            )
        row = {"object": obj, "method": method, "setting": labels[key], "lead": {},
               "rmp": {s: statistics.fmean(per_case[key, s][0]) for s in sorted(by_seed, key=str)}}
        reference = evaluations[references[0]] if references else {}
        rule = RULE_SEED in by_seed
        for seed in sorted(reference) if rule else sorted(by_seed):
            if method == REFERENCE or seed not in reference:
                continue
            (values, cases), (ours, our_cases) = per_case[key, RULE_SEED if rule else seed], per_case[references[0], seed]
            if our_cases != cases or len(ours) != len(values):
                raise ValueError(
                    f"{reference[seed]} and {by_seed[seed]} were evaluated on different cases: "
                    "evaluate both with the same --cases file to pair them"
                )
            row["lead"][seed] = [a - b for a, b in zip(ours, values)]
        rows.append(row)
    return rows


def seeds_section(runs: list[Path]) -> list[str]:
    """The report's section, or nothing when no run folder names a trainer and a seed."""
    rows = paired_with_swrl(seeded_evaluations(runs))
    if not rows:
        return []
    lines = [
        "",
        "## Across training seeds, paired with SwRL",
        "",
        "RMP against Manual per training seed, and SwRL's per-case RMP minus the method's on the same",
        "cases: per seed (mean +- standard error over its cases), then over the seeds (mean +- standard",
        "error over the seeds' means).",
        "",
        "| object | method | seeds | RMP per seed | RMP over seeds | SwRL minus it, per seed | SwRL minus it, over seeds |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        per_seed = ", ".join(f"{'rule' if s is RULE_SEED else s}: {v:+.1f}" for s, v in row["rmp"].items())
        lead = ", ".join(f"{s}: {_mean_se(v)}" for s, v in row["lead"].items()) or "-"
        lead_over = _mean_se([statistics.fmean(v) for v in row["lead"].values()]) if row["lead"] else "-"
        title = TITLES[row["method"]] + (f" ({row['setting']})" if row["setting"] else "")
        lines.append(
            f"| {row['object']} | {title} | {'-' if RULE_SEED in row['rmp'] else len(row['rmp'])} | {per_seed} | "
            f"{_mean_se(list(row['rmp'].values()))} | {lead} | {lead_over} |"
        )
    return lines
