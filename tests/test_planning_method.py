"""`cbirrt` as an evaluation method: `eval --method cbirrt` and `compare --methods cbirrt` run the
planning baseline's one code path and write its results where `report` finds them."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("ompl", reason="the planning extra (make install installs it)")

from swrl_rlpd.cli import main  # noqa: E402
from swrl_rlpd.eval.evaluate import PolicySpec  # noqa: E402
from swrl_rlpd.eval.report import build_report  # noqa: E402
from swrl_rlpd.methods import PLANNED_NAMES, TABLE_I_NAMES  # noqa: E402
from swrl_rlpd.pipelines.compare import CompareConfig, run_compare, training_tasks  # noqa: E402
from swrl_rlpd.planning.baseline import METHOD  # noqa: E402
from swrl_rlpd.planning.cbirrt import attempt_seed  # noqa: E402
from swrl_rlpd.planning.options import PlanOptions  # noqa: E402

PLANNING_FIELDS = ("n_attempts", "plan_success_rate", "planning_time_mean_s", "path_length_mean",
                   "executed_reversals_mean", "reproducible")


def _mtimes(folder):
    return {p: p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


def test_cbirrt_is_a_method_but_not_a_table_i_column():
    assert METHOD in PLANNED_NAMES and METHOD not in TABLE_I_NAMES
    with pytest.raises(ValueError, match="is a planner, not a policy"):
        PolicySpec(METHOD, "swrl_rlpd/HandwheelValve-v0")


def test_compare_with_cbirrt_plans_writes_the_planning_fields_and_reports_the_row(tmp_path):
    config = CompareConfig(out=str(tmp_path / "t"), objects=("handwheel",), methods=("cbirrt",), cases="1",
                           attempts=1, time_limit=1.0, workers=1)
    assert training_tasks(config, "handwheel") == []  # nothing to train
    report = run_compare(config).read_text()
    folder = tmp_path / "t/handwheel/cbirrt/eval/handwheel/cbirrt"
    results = json.loads((folder / "results.json").read_text())
    summary, (row,) = results["summary"], results["per_attempt"]
    assert summary["method"] == "cbirrt" and summary["n_cases"] == 1
    assert all(key in summary for key in PLANNING_FIELDS) and summary["n_attempts"] == 1
    assert results["config"]["options"]["time_limit"] == 1.0 and results["config"]["planner"]["time_limit"] == 1.0
    assert row["seed"] == attempt_seed(0, 0, 0) and row["reproducible"]
    assert row["planning_time_s"] < 30.0  # a 1 s limit, whether or not it solved
    manual = json.loads((tmp_path / "t/handwheel/manual/eval/handwheel/manual/cases.json").read_text())
    assert json.loads((folder / "cases.json").read_text()) == manual  # planned on Manual's cases
    section = report.split("## Planning baseline (CBiRRT)", 1)[1]
    line = next(line for line in section.splitlines() if line.startswith("| handwheel |"))
    assert line.startswith("| handwheel | 1 | ") and "cbirrt/results.json" in line
    assert "CBiRRT" not in report.split("## Evaluations", 1)[0]  # not a Table I column

    # the same command again plans nothing; other planning options plan again
    before = _mtimes(folder)
    run_compare(config)
    assert _mtimes(folder) == before
    run_compare(CompareConfig(**{**config.__dict__, "time_limit": 0.5}))
    results = json.loads((folder / "results.json").read_text())
    assert results["config"]["options"]["time_limit"] == 0.5


def test_eval_method_cbirrt_runs_the_planner_and_the_report_shows_it(tmp_path, capsys):
    run = tmp_path / "run"
    rc = main(["eval", "--run", str(run), "--method", "cbirrt", "--cases", "1", "--attempts", "1",
               "--time-limit", "0.5", "--seed", "3"])
    assert rc == 0, capsys.readouterr().err
    results = json.loads((run / "eval/handwheel/cbirrt/results.json").read_text())
    assert results["config"]["options"] == {"attempts": 1, "time_limit": 0.5, "target": None, "simplify_time": 1.0}
    assert results["per_attempt"][0]["seed"] == attempt_seed(3, 0, 0)
    text = build_report([run], tmp_path / "report", snapshots=False).read_text()
    assert "## Planning baseline (CBiRRT)" in text and "eval/handwheel/cbirrt/results.json" in text


@pytest.mark.parametrize("argv, message", [
    (["--method", "manual", "--attempts", "2"], "--attempts: planning options, for --method cbirrt only"),
    (["--method", "cbirrt", "--stochastic"], "takes no --checkpoint and no --stochastic"),
    (["--method", "cbirrt", "--time-limit", "0"], "--time-limit must be"),
    (["--method", "cbirrt", "--seed", "-1"], "--seed must be >= 0"),
])
def test_eval_refuses_planning_input_that_does_not_fit(tmp_path, capsys, argv, message):
    assert main(["eval", "--run", str(tmp_path / "run"), "--cases", "1", *argv]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "run").exists()  # refused before anything ran


def test_planning_options_and_compare_refuse_bad_values():
    with pytest.raises(ValueError, match="--attempts must be >= 1"):
        PlanOptions(attempts=0)
    with pytest.raises(ValueError, match="--target must be > 0"):
        PlanOptions(target=-10.0)
    with pytest.raises(ValueError, match="--time-limit must be"):
        CompareConfig(methods=("cbirrt",), time_limit=float("inf"))
