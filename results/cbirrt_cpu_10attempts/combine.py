"""Pools the per-attempt rows of this folder's `plan` runs (one object may be split over several
folders, each a slice of the paper's cases) and prints one summary line per object."""

import csv
import math
import sys
from pathlib import Path

HERE = Path(__file__).parent


def rows_of(obj: str) -> tuple[list[dict], list[dict]]:
    attempts, manual = [], []
    for run in sorted(HERE.glob(f"{obj}_*/eval/{obj}")):
        attempts += list(csv.DictReader(open(run / "cbirrt" / "per_attempt.csv")))
        manual += list(csv.DictReader(open(run / "manual" / "per_case.csv")))
    return attempts, manual


def mean(values: list[float]) -> float:
    return sum(values) / len(values) if values else math.nan


def main() -> None:
    for obj in sys.argv[1:] or ["door", "handwheel"]:
        attempts, manual = rows_of(obj)
        solved = [r for r in attempts if r["plan_success"] == "True"]
        unit = "m" if obj == "drawer" else "deg"
        print(
            f"{obj}: {len(manual)} cases, {len(attempts)} attempts, solved {len(solved)} "
            f"({100 * len(solved) / len(attempts):.0f} %); planning time {mean([float(r['planning_time_s']) for r in attempts]):.1f} s "
            f"(solved {mean([float(r['planning_time_s']) for r in solved]):.1f} s); articulated over all attempts "
            f"{mean([float(r['articulated']) for r in attempts]):.1f} {unit}, over solved {mean([float(r['articulated']) for r in solved]):.1f} {unit}; "
            f"RMP {mean([float(r['rmp']) for r in attempts]):+.1f} % (solved {mean([float(r['rmp']) for r in solved]):+.1f} %); "
            f"Manual {mean([float(r['articulated']) for r in manual]):.1f} {unit}; execution time (solved) "
            f"{mean([float(r['episode_time_s']) for r in solved]):.1f} s; path length {mean([float(r['path_length']) for r in solved]):.2f}; "
            f"reversals planned {mean([float(r['planned_reversals']) for r in solved]):.1f}, executed {mean([float(r['executed_reversals']) for r in solved]):.1f}"
        )


if __name__ == "__main__":
    main()
