"""`report`'s seeds section: one run folder per trained seed, SwRL's lead paired over the same
cases per seed, then averaged over the seeds; ambiguous or unpaired inputs are refused."""

from __future__ import annotations

import json
import math
import statistics

import pytest

from swrl_rlpd.eval.seeds import paired_with_swrl, seeded_evaluations, seeds_section

CASES = [{"pose": [0.0, 0.1]}, {"pose": [0.2, 0.3]}, {"pose": [0.4, 0.5]}]


def _run(root, name, trainer, seed, rmp, cases=CASES, extra_evals=(), flags=None):
    run = root / name
    run.mkdir(parents=True)
    fields = {"seed": seed, "preset": "cpu-dagger", "out": str(run), "vanilla_bc_rows": None, **(flags or {})}
    (run / "config.json").write_text(json.dumps({"trainer": trainer, "run": fields}))
    for method, stochastic in ((trainer, False), *extra_evals):
        folder = run / "eval" / "handwheel" / (method + ("-stochastic" if stochastic else ""))
        folder.mkdir(parents=True)
        summary = {"object": "handwheel", "method": method, "stochastic": stochastic}
        (folder / "results.json").write_text(json.dumps({"summary": summary, "per_case": [{"rmp": r} for r in rmp]}))
        (folder / "cases.json").write_text(json.dumps(cases))
    return run


def test_lead_is_paired_per_seed_then_averaged_over_seeds(tmp_path):
    runs = [
        _run(tmp_path, "swrl0", "swrl", 0, [10.0, 0.0, 5.0], extra_evals=(("swrl", True), ("swrl-sk", False))),
        _run(tmp_path, "swrl1", "swrl", 1, [2.0, 4.0, 6.0]),
        _run(tmp_path, "van0", "vanilla", 0, [12.0, -3.0, 0.0]),
        _run(tmp_path, "van1", "vanilla", 1, [1.0, 1.0, 1.0]),
        _run(tmp_path, "van2", "vanilla", 2, [50.0, 50.0, 50.0]),  # no SwRL seed 2: in its RMP, not in the lead
    ]
    found = seeded_evaluations(runs)
    # the stochastic evaluation and the S_K half of the SwRL checkpoint are not trained seeds
    assert {key[:2] for key in found} == {("handwheel", "swrl"), ("handwheel", "vanilla")} and len(found) == 2
    rows = {row["method"]: row for row in paired_with_swrl(found)}
    assert rows["swrl"]["rmp"] == {0: 5.0, 1: 4.0} and rows["swrl"]["lead"] == {}
    assert rows["vanilla"]["rmp"] == pytest.approx({0: 3.0, 1: 1.0, 2: 50.0})
    assert rows["vanilla"]["lead"] == {0: [-2.0, 3.0, 5.0], 1: [1.0, 3.0, 5.0]}
    line = next(li for li in seeds_section(runs) if "| RL |" in li)
    per_seed_0 = f"{statistics.fmean([-2.0, 3.0, 5.0]):+.1f} +- {statistics.stdev([-2.0, 3.0, 5.0]) / math.sqrt(3):.1f} %"
    over = f"{statistics.fmean([2.0, 3.0]):+.1f} +- {statistics.stdev([2.0, 3.0]) / math.sqrt(2):.1f} %"
    assert f"0: {per_seed_0}" in line and line.rstrip(" |").endswith(over)
    assert "| 3 |" in line  # three vanilla seeds, two of them paired


def test_two_folders_of_one_seed_and_unpaired_cases_are_refused(tmp_path):
    a = _run(tmp_path, "a", "swrl", 0, [1.0, 2.0, 3.0])
    b = _run(tmp_path, "b", "swrl", 0, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="pass one run folder per seed"):
        seeded_evaluations([a, b])
    other = _run(tmp_path, "c", "vanilla", 0, [1.0, 2.0, 3.0], cases=CASES[::-1])
    with pytest.raises(ValueError, match="different cases"):
        paired_with_swrl(seeded_evaluations([a, other]))


def test_folders_without_a_trainer_give_no_section(tmp_path):
    plain = tmp_path / "manual_only"
    (plain / "eval" / "handwheel" / "manual").mkdir(parents=True)
    assert seeds_section([plain]) == []


def test_a_method_in_two_settings_gives_two_rows_named_by_their_flags(tmp_path):
    runs = [
        _run(tmp_path, "swrl0", "swrl", 0, [10.0, 0.0, 5.0]),
        _run(tmp_path, "van0", "vanilla", 0, [12.0, -3.0, 0.0]),
        # same seed, another setting; a run folder older than the flag lacks the field altogether
        _run(tmp_path, "van0_all", "vanilla", 0, [4.0, 4.0, 4.0], flags={"vanilla_bc_rows": "all"}),
        _run(tmp_path, "van1_old", "vanilla", 1, [1.0, 1.0, 1.0]),
    ]
    (runs[-1] / "config.json").write_text(json.dumps({"trainer": "vanilla", "run": {"seed": 1, "preset": "cpu-dagger"}}))
    rows = {(row["method"], row["setting"]): row for row in paired_with_swrl(seeded_evaluations(runs))}
    assert set(rows) == {("swrl", ""), ("vanilla", ""), ("vanilla", "--vanilla-bc-rows all")}
    assert rows["vanilla", ""]["rmp"] == pytest.approx({0: 3.0, 1: 1.0})
    assert rows["vanilla", "--vanilla-bc-rows all"]["lead"] == {0: [6.0, -4.0, 1.0]}
    assert any("| RL (--vanilla-bc-rows all) | 1 |" in line for line in seeds_section(runs))


def test_swrl_in_two_settings_is_refused_as_the_reference(tmp_path):
    runs = [
        _run(tmp_path, "a", "swrl", 0, [1.0, 2.0, 3.0]),
        _run(tmp_path, "b", "swrl", 0, [1.0, 2.0, 3.0], flags={"sk_bc_rows": "offline"}),
    ]
    with pytest.raises(ValueError, match="one SwRL setting"):
        paired_with_swrl(seeded_evaluations(runs))


def test_a_rules_one_evaluation_is_paired_with_every_swrl_seed(tmp_path):
    runs = [_run(tmp_path, "swrl0", "swrl", 0, [10.0, 0.0, 5.0]), _run(tmp_path, "swrl1", "swrl", 1, [2.0, 4.0, 6.0])]
    rule = tmp_path / "nocut"
    for method, rmp in (("manual", [0.0, 0.0, 0.0]), ("manual-nocut", [4.0, 1.0, 1.0])):
        folder = rule / "eval" / "handwheel" / method
        folder.mkdir(parents=True)
        summary = {"object": "handwheel", "method": method, "stochastic": False}
        (folder / "results.json").write_text(json.dumps({"summary": summary, "per_case": [{"rmp": r} for r in rmp]}))
        (folder / "cases.json").write_text(json.dumps(CASES))
    rows = {row["method"]: row for row in paired_with_swrl(seeded_evaluations([*runs, rule]))}
    assert set(rows) == {"swrl", "manual-nocut"}  # Manual, the RMP's reference, is no row
    assert rows["manual-nocut"]["lead"] == {0: [6.0, -1.0, 4.0], 1: [-2.0, 3.0, 5.0]}
    line = next(li for li in seeds_section([*runs, rule]) if "no near-limit cut" in li)
    assert "| - | rule: +2.0 |" in line
