"""Each method across its training seeds, and SwRL's lead over it paired over the same cases.

One run folder is one trained seed of one method: its `config.json` (RL trainers) or
`checkpoint/config.json` (BC) names the trainer and the seed, and its deterministic evaluation of
that method (`eval/<object>/<method>/results.json`) holds the per-case RMP against Manual. Per
object and method: the RMP of every seed, their mean and the standard error over seeds. Where SwRL
has the same seed evaluated on the same cases, SwRL's per-case RMP minus the method's, averaged
over the cases for each seed, then over the seeds: with one seed the case-to-case spread says
little, since another seed moves every case at once.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

from swrl_rlpd.methods import TITLES

REFERENCE = "swrl"


def _trainer_and_seed(run: Path) -> tuple[str, int] | None:
    config = run / "config.json"
    if config.exists():
        data = json.loads(config.read_text())
        if "trainer" in data and "run" in data:
            return data["trainer"], int(data["run"].get("seed", 0))
    bc = run / "checkpoint" / "config.json"
    if bc.exists():
        data = json.loads(bc.read_text())
        if "bc" in data:
            return "bc", int(data["bc"].get("seed", 0))
    return None


def seeded_evaluations(runs: list[Path]) -> dict[tuple[str, str], dict[int, Path]]:
    """(object, method) -> {training seed: the folder of its deterministic evaluation}. Two run
    folders with the same object, method and seed are refused: which one counts would be a guess."""
    found: dict[tuple[str, str], dict[int, Path]] = {}
    for run in runs:
        trained = _trainer_and_seed(run)
        if trained is None:
            continue
        method, seed = trained
        for path in sorted(run.glob(f"eval/*/{method}/results.json")):
            summary = json.loads(path.read_text())["summary"]
            if summary.get("stochastic"):
                continue
            by_seed = found.setdefault((summary["object"], method), {})
            if seed in by_seed:
                raise ValueError(
                    f"{by_seed[seed].parent} and {path.parent} both hold {method} seed {seed} on {summary['object']}: "
                    "pass one run folder per seed"
                )
            by_seed[seed] = path.parent
    return found


def _per_case(folder: Path) -> tuple[list[float], list]:
    results = json.loads((folder / "results.json").read_text())
    cases = json.loads((folder / "cases.json").read_text()) if (folder / "cases.json").exists() else None
    return [float(row["rmp"]) for row in results["per_case"]], cases


def _mean_se(values: list[float]) -> str:
    mean = statistics.fmean(values)
    if len(values) < 2:
        return f"{mean:+.1f} %"
    return f"{mean:+.1f} +- {statistics.stdev(values) / math.sqrt(len(values)):.1f} %"


def paired_with_swrl(evaluations: dict[tuple[str, str], dict[int, Path]]) -> list[dict]:
    """One row per (object, method), SwRL first: RMP per seed, and SwRL's per-case lead per shared seed."""
    per_case = {(key, seed): _per_case(folder) for key, by_seed in evaluations.items() for seed, folder in by_seed.items()}
    rows = []
    for (obj, method), by_seed in sorted(evaluations.items(), key=lambda item: (item[0][0], item[0][1] != REFERENCE, item[0][1])):
        row = {"object": obj, "method": method, "lead": {},
               "rmp": {s: statistics.fmean(per_case[(obj, method), s][0]) for s in sorted(by_seed)}}
        reference = evaluations.get((obj, REFERENCE), {})
        for seed in sorted(by_seed):
            if method == REFERENCE or seed not in reference:
                continue
            (values, cases), (ours, our_cases) = per_case[(obj, method), seed], per_case[(obj, REFERENCE), seed]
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
        per_seed = ", ".join(f"{s}: {v:+.1f}" for s, v in row["rmp"].items())
        lead = ", ".join(f"{s}: {_mean_se(v)}" for s, v in row["lead"].items()) or "-"
        lead_over = _mean_se([statistics.fmean(v) for v in row["lead"].values()]) if row["lead"] else "-"
        lines.append(
            f"| {row['object']} | {TITLES[row['method']]} | {len(row['rmp'])} | {per_seed} | "
            f"{_mean_se(list(row['rmp'].values()))} | {lead} | {lead_over} |"
        )
    return lines
