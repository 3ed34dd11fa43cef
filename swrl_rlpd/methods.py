"""The methods of the paper's Table I, in its column order, then the planning baseline of its
"Comparison with Planning Method": one list, read by training, evaluation, the comparison and the
report.

Each method has one name everywhere (CLI, run folders, checkpoints' policy names); `title` is only
how the paper prints it (the vanilla baseline is the paper's "RL").
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Method:
    name: str
    title: str
    trained_by: str | None  # "swrl" (the SwRL trainer, TQC policies), "bc", or None (a rule or a planner)
    help: str
    # planned paths executed instead of a policy (swrl_rlpd/planning/): not a Table I column, the
    # report gives it its own section
    planned: bool = False
    # a column of the paper's Table I; a diagnostic rule is evaluated and reported, not a column
    in_table: bool = True


METHODS: tuple[Method, ...] = (
    Method("swrl", "SwRL", "swrl", "SwRL: S_K (discrete TQC, R_SK) and S_R (continuous TQC, R_SR) policies"),
    Method("manual", "Manual", None, "the Manual rule: force by the velocity band, S_R held"),
    Method("manual-nocut", "Manual, no near-limit cut", None, "a diagnostic: the Manual rule without its force cut "
           "near a joint limit, so it drives on into the limit", in_table=False),
    Method("swrl-sr", "SwRL-S_R", "swrl", "SwRL with the S_R policy only (Manual force rule)"),
    Method("swrl-sk", "SwRL-S_K", "swrl", "SwRL with the S_K policy only (S_R held at 0)"),
    Method("vanilla", "RL", "swrl", "vanilla RL baseline: one TQC over [force, redundant], R_SK + R_SR"),
    Method("bc", "BC", "bc", "behaviour cloning (LSTM + MLP) on LeRobot datasets"),
    Method("cbirrt", "CBiRRT", None, "the planning baseline: OMPL's constrained RRT-Connect on the held grasp, "
           "the path executed by the controller", planned=True),
)
BY_NAME = {m.name: m for m in METHODS}
NAMES = tuple(m.name for m in METHODS)
TITLES = {m.name: m.title for m in METHODS}
TABLE_I_NAMES = tuple(m.name for m in METHODS if not m.planned and m.in_table)
RULE_NAMES = tuple(m.name for m in METHODS if m.trained_by is None and not m.planned)
PLANNED_NAMES = tuple(m.name for m in METHODS if m.planned)
# trained by the SwRL trainer: TQC policies, whose actions can be sampled (`eval --stochastic`)
RL_NAMES = tuple(m.name for m in METHODS if m.trained_by == "swrl")
LEARNED_NAMES = tuple(m.name for m in METHODS if m.trained_by is not None)
