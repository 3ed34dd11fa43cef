"""The report builds from short runs and shows every method and object of the paper's Table I."""

from __future__ import annotations

import json
from pathlib import Path

from tiny_agent import TINY

from swrl_rlpd.eval.cases import evaluation_cases
from swrl_rlpd.eval.evaluate import PolicySpec, evaluate_method
from swrl_rlpd.eval.paper_table import OBJECT_TITLES, PAPER_TABLE_I
from swrl_rlpd.eval.report import build_report
from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.methods import TABLE_I_NAMES, TITLES

ENV = "swrl_rlpd/HandwheelValve-v0"


def _train_and_eval(run, trainer: str) -> dict:
    SwRLTrainer(
        trainer,
        SwRLConfig(env=ENV, steps=40, out=str(run), episode_time_limit=0.1, learning_starts=10, update_every=1, updates_per_round=1, quiet=True),
        agent_config_for("cpu", **TINY),
    ).train()
    cases = evaluation_cases("handwheel", 1, seed=0)
    return evaluate_method(run, PolicySpec(trainer, ENV, str(run / "checkpoint")), cases)


def test_report_from_short_runs(tmp_path):
    swrl = _train_and_eval(tmp_path / "swrl", "swrl")
    _train_and_eval(tmp_path / "vanilla", "vanilla")
    out = tmp_path / "report"
    text = build_report([tmp_path / "swrl", tmp_path / "vanilla"], out).read_text()
    for title in [TITLES[m] for m in TABLE_I_NAMES] + list(OBJECT_TITLES.values()):
        assert f"| {title} |" in text or f" {title} |" in text, title
    # our SwRL number and the paper's, side by side in the handwheel row
    row = next(line for line in text.splitlines() if line.startswith("| handwheel valve |"))
    ours = swrl["summary"]
    assert f"**{ours['articulated_mean']:.1f} deg ({ours['rmp_mean']:+.1f}%)**" in row
    assert f"paper {PAPER_TABLE_I['handwheel']['swrl'][0]:.1f} deg" in row
    assert "not run" in next(line for line in text.splitlines() if line.startswith("| door |"))
    # traceability: the results and the training configs are linked
    assert "eval/handwheel/swrl/results.json" in text and "config.json" in text
    assert (out / "training_return_handwheel.png").stat().st_size > 0
    assert (out / "manipulability_handwheel.png").stat().st_size > 0
    assert "training_return_handwheel.png" in text and "manipulability_handwheel.png" in text
    assert (out / "snapshot_handwheel.png").exists() or "snapshot of handwheel skipped" in text


def test_report_shows_the_planning_baseline_beside_the_papers_figures(tmp_path):
    """`swrl-rlpd plan` writes RUN/eval/<object>/cbirrt/; the report gives it its own section."""
    shipped = Path(__file__).resolve().parents[1] / "results" / "cbirrt_cpu" / "handwheel_default"
    path = build_report([shipped], tmp_path / "report", snapshots=False)
    text = path.read_text()
    section = text.split("## Planning baseline (CBiRRT)", 1)[1]
    row = next(line for line in section.splitlines() if line.startswith("| handwheel"))
    assert "297.9 deg (+193.8%), 380.56 s" in row  # the paper's CBiRRT on the valve
    assert "cbirrt/results.json" in row
    assert "| handwheel | Manual |" in text  # the Manual evaluation of the same run is in the main details


def test_a_stochastic_evaluation_is_its_own_row_and_never_replaces_the_deterministic_one(tmp_path):
    shipped = Path(__file__).resolve().parents[1] / "results" / "table1_cpu_td3bc_100k_valves" / "handwheel" / "handwheel"
    text = build_report([shipped / "manual", shipped / "swrl"], tmp_path / "report", snapshots=False).read_text()
    summaries = {}
    for folder in ("swrl", "swrl-stochastic"):
        summaries[folder] = json.loads((shipped / "swrl" / "eval" / "handwheel" / folder / "results.json").read_text())["summary"]
    deterministic, stochastic = summaries["swrl"], summaries["swrl-stochastic"]
    assert deterministic["articulated_mean"] != stochastic["articulated_mean"]
    row = next(line for line in text.splitlines() if line.startswith("| handwheel valve |"))
    assert f"**{deterministic['articulated_mean']:.1f} deg ({deterministic['rmp_mean']:+.1f}%)**" in row
    details = [line for line in text.splitlines() if line.startswith("| handwheel | SwRL")]
    assert any(line.startswith("| handwheel | SwRL, stochastic actions |") and f"{stochastic['rmp_mean']:+.1f}%" in line
               for line in details)
    assert any(line.startswith("| handwheel | SwRL |") and f"{deterministic['rmp_mean']:+.1f}%" in line for line in details)


def _evaluation_rows(text: str, title: str) -> list[str]:
    """The handwheel rows of one method in the report's Evaluations table."""
    section = text.split("## Evaluations", 1)[1].split("\n## ", 1)[0]
    return [line for line in section.splitlines() if line.startswith(f"| handwheel | {title} |")]


def test_two_runs_of_one_method_are_both_listed_and_table_i_shows_the_first(tmp_path):
    shipped = Path(__file__).resolve().parents[1] / "results"
    first = shipped / "table1_cpu_dagger_100k_valves" / "baselines" / "handwheel" / "handwheel" / "vanilla"
    second = shipped / "handwheel_seeds_cpu_dagger_100k" / "seed1" / "handwheel" / "vanilla"
    summaries = [json.loads((run / "eval" / "handwheel" / "vanilla" / "results.json").read_text())["summary"]
                 for run in (first, second)]
    assert summaries[0]["rmp_mean"] != summaries[1]["rmp_mean"]
    text = build_report([first, second], tmp_path / "report", snapshots=False).read_text()
    row = next(line for line in text.splitlines() if line.startswith("| handwheel valve |"))
    assert f"**{summaries[0]['articulated_mean']:.1f} deg ({summaries[0]['rmp_mean']:+.1f}%)**" in row
    vanilla = _evaluation_rows(text, TITLES["vanilla"])
    assert [f"{s['rmp_mean']:+.1f}%" in line for line, s in zip(vanilla, summaries)] == [True, True]
    assert [line.split(" | ")[2] for line in vanilla] == ["seed 0", "seed 1"]  # the run each came from
    # both runs evaluated Manual on the same cases: one Manual row, not two
    assert len([line for line in text.splitlines() if line.startswith("| handwheel | Manual |")]) == 1


def test_the_evaluations_table_names_the_flags_that_set_a_runs_setting_apart(tmp_path):
    shipped = Path(__file__).resolve().parents[1] / "results"
    plain = shipped / "table1_cpu_dagger_100k_valves" / "baselines" / "handwheel" / "handwheel" / "vanilla"
    labelled = shipped / "vanilla_bc_rows_all_cpu_dagger_100k" / "handwheel_seed1" / "handwheel" / "vanilla"
    text = build_report([plain, labelled], tmp_path / "report", snapshots=False).read_text()
    runs = [line.split(" | ")[2] for line in _evaluation_rows(text, TITLES["vanilla"])]
    assert runs == ["seed 0", "seed 1, --vanilla-bc-rows all"]
    manual = next(line for line in text.splitlines() if line.startswith("| handwheel | Manual |"))
    assert manual.split(" | ")[2] == "-"  # a rule has no training run
