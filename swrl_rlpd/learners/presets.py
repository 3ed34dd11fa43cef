"""SwRL presets: network sizes, update cadence and per-policy TQC settings, by name.

- `paper`: the paper's sizes (LSTM 256, actor [256, 256], critics 5 x [512, 512, 512] x 25
  quantiles, batch 256, one update per env step), meant for a GPU (~740 ms per update of both
  policies on one CPU thread).
- `cpu` (the default): the paper's RLPD + TQC recipe at CPU size (LSTM 64, [128, 128] actor,
  3 x [128, 128] critics, batch 128, 2 updates every 3 env steps) with the learning settings that
  let it learn within ~1e4 updates (why: the comment at PRESETS).
- `cpu-bc`: the named variant that makes the Manual data count: `cpu` plus behaviour cloning on
  the S_K actor's offline rows.
- `cpu-bc-progress`: both policies cloned toward the demonstrations (S_K weight 10, S_R weight 1)
  and R_SR paid only while the object moves (a task variant, `sr_alive="progress"`).
- `cpu-td3bc`: `cpu-bc-progress` with the S_R actor's behaviour cloning weighed as TD3+BC weighs
  it, against a unit-scale Q (`bc_normalise_q`).
- `cpu-td3bc-tight`: `cpu-td3bc` with the S_R rotation offsets clamped at 0.1 rad instead of
  0.6 (a task variant, `EnvConfig.max_rot_offset`), in training and in every evaluation of its
  checkpoints.
- `cpu-dagger`: `cpu-td3bc-tight` with the S_K policy cloned toward the Manual rule's choice on
  every row of its batches (online ones too, DAgger-style), not only on the demonstrations.
- `cpu-dagger-rot`: `cpu-dagger` with the S_R translation offset clamped at 0 (a task variant,
  `EnvConfig.max_trans_offset`): the S_R policy moves only the two free rotations. The valves' S_R
  has no translation, so there it is `cpu-dagger`; on the door and the drawer it drops the
  translation along the handle's bar axis.
- `cpu-dagger-nocut`: `cpu-dagger` with the labels from the Manual rule without its near-limit
  force cut (`manual-nocut`): the band rule alone. A learner variant for the articulated-position
  metric, which counts how far the object turned even where the episode then ends at a joint limit.
- `cpu-dagger-nocut-wide`: `cpu-dagger-nocut` without the 0.1 rad clamp on the S_R rotations (the
  env's 0.6 rad): the S_R policy may tilt the hand away from the wrist's joint limit;
  `cpu-dagger-nocut-mid` the same with the clamp at 0.3 rad.
- `cpu-dagger-nocut-mid-long`: `cpu-dagger-nocut-mid` with the S_R critic's discount at 0.998
  instead of 0.99, so that it sees the joint limit at the end of an episode;
  `cpu-dagger-nocut-mid-long-mc` the same with the S_R targets lower-bounded by each row's
  Monte-Carlo return (`mc_bound`), so that what an episode earned reaches its first steps at once.
- `cpu-dagger-nocut-mid-utd2`: `cpu-dagger-nocut-mid` with two critic steps per update (`utd` 2).
- `cpu-dagger-nocut-mid-free`: `cpu-dagger-nocut-mid` without the S_R actor's behaviour cloning
  (the plain TQC actor for S_R), so that only its critic decides whether to tilt.
- `cpu-dagger-nocut-mid-pink`: `cpu-dagger-nocut-mid` with pink acting noise for the S_R policy
  (`noise_beta` 1), so that its exploration holds a tilt long enough to see what it pays.
- `cpu-dagger-nocut-mid-n3`: `cpu-dagger-nocut-mid` with 3-step returns for both policies
  (`n_step` 3, datasets/nstep.py).
- `cpu-dagger-nocut-mid-qfilter`: `cpu-dagger-nocut-mid` with the S_R cloning Q-filtered
  (`bc_q_filter`): a demonstrated row is cloned only where the critic values it at least as high
  as the actor's own action.
- `cpu-dagger-nocut-mid-tilted`: `cpu-dagger-nocut-mid` mixing in the exploratory demonstrations
  `datasets/<object>_tilted` (the no-cut rule, each episode at its own S_R tilt) instead of Manual's.
  `cpu-dagger-nocut-mid-tilted-qfilter` the same with the S_R cloning Q-filtered.
- `cpu-dagger-nocut-mid-target`: `cpu-dagger-nocut-mid` with the S_R action a pose target, a
  fraction of the offset clamp reached by the planner's PD loop (a task variant,
  `EnvConfig.sr_action = "target"`), instead of an acceleration; `cpu-dagger-nocut-mid-target-pink`
  the same with pink acting noise for the S_R policy.
- `cpu-dagger-nocut-mid-sr10hz`: `cpu-dagger-nocut-mid` with the S_R policy deciding every 10 env
  steps (10 Hz) and holding its acceleration in between (`action_repeat` 10; 10-step transitions).
- `cpu-dagger-nocut-mid-target-sr4hz`, `-target-sr2hz`: `-target` with the S_R pose target decided
  every 25 or 50 env steps and the S_R discount 0.998 per env step (`action_repeat`, `gamma`).
- `cpu-dagger-nocut-mid-target-sr4hz-critics5`: `-sr4hz` with 5 critics per policy (TQC's ensemble)
  instead of 3.
- `cpu-dagger-nocut-mid-target-sr4hz-forceobs`: `-sr4hz` with the applied force and the last S_K
  action in every observation frame (a task variant, `EnvConfig.observe_force`).
- `cpu-dagger-nocut-mid-target-sr4hz-paperforce`: `-sr4hz` with the paper's printed delta-F set
  (0.1, 0, -0.1, 1) and the demonstrations recorded under it (`datasets/<object>_paperforce`).

`agent_config_for(preset, **overrides)` is the shared TQC config; `policy_overrides(run)` the
per-policy fields (the preset's `policies`, then the `--sk-*` / `--sr-*` flags of the run config);
`env_settings_for(run)` the `EnvConfig` fields a run trains with (the preset's `env`, then the
flags), which its checkpoint records so that evaluation acts through the same S_R interface.
"""

from __future__ import annotations

from swrl_rlpd.envs.articulated_env import FORCE_DELTA_SETS, check_velocity_band
from swrl_rlpd.learners.tqc import TQCConfig

PRESETS: dict[str, dict] = {
    "paper": dict(
        agent=dict(
            features="lstm", lstm_hidden=256, actor_hidden=(256, 256), critic_hidden=(512, 512, 512),
            n_critics=5, n_quantiles=25, drop_per_critic=2, batch_size=256, layer_norm=True, utd=1,
        ),
        update_every=1,
        updates_per_round=1,
    ),
    # The cpu preset gets ~10k updates per policy in the demo's 15k steps, so it is tuned to learn
    # within that (measured on the handwheel demo cases): tau 0.05, because at 0.005
    # the target critic's lag (1/tau = 200 updates) times the value horizon (1/(1 - gamma) = 100
    # steps) is longer than the whole run and Q is still ~1/5 of its level after 2.7k updates;
    # temperatures starting at 0.05 (S_K) / 0.01 (S_R) instead of 1, because the S_K actions differ
    # by much less than 1 in Q, so alpha = 1 keeps the policy uniform, and a uniform policy picks the
    # -1 large decrease a quarter of the time: the force never builds up; the S_R policy starts at
    # actions ~N(0, 0.2) before tanh (hold the grasp pose, as Manual does) instead of spread over [-1, 1],
    # which tilts the hand into grasp loss within ~60 steps.
    "cpu": dict(
        agent=dict(
            features="lstm", lstm_hidden=64, actor_hidden=(128, 128), critic_hidden=(128, 128),
            n_critics=3, n_quantiles=25, drop_per_critic=2, batch_size=128, layer_norm=True, utd=1,
            tau=0.05, init_alpha=0.05,
        ),
        policies=dict(sr=dict(init_alpha=0.01, actor_init_std=0.2)),
        update_every=3,
        updates_per_round=2,
    ),
}
# The named learner variant that makes the offline data count (issue: the force policy): the cpu
# preset plus a behaviour-cloning term on the S_K actor's offline rows (TQCConfig.bc_weight). Q
# alone carries the Manual force choices to the actor only through value differences that are
# small against critic noise at this budget; the S_R policy keeps the plain TQC actor.
PRESETS["cpu-bc"] = {**PRESETS["cpu"], "policies": {**PRESETS["cpu"]["policies"], "sk": dict(bc_weight=1.0)}}
# The named variant that keeps both policies near the demonstrations while they learn, and pays the
# S_R policy for progress (issue: the force policy; results/table1_cpu_bc_progress_100k_valves/):
# - S_K behaviour cloning at weight 10 instead of 1: at 1 the S_K policy of a 100k-step run kept
#   the Manual choice in only 30-70 % of the steps of an evaluation and never took the large
#   decrease near a joint limit (results/table1_cpubc_100k_valves/);
# - S_R behaviour cloning at weight 1 toward the demonstrations' held pose (a_R = 0), so that the
#   S_R policy leaves it only where its critic finds a gain;
# - R_SR gated by progress (`sr_alive="progress"`, envs/rewards.py): with the paper's R_SR a stalled
#   valve pays the S_R policy as well as a turning one and risks no failure termination, so an S_R
#   policy can earn most by steering a joint past the near-limit threshold, where the force is cut.
PRESETS["cpu-bc-progress"] = {
    **PRESETS["cpu"],
    "policies": {**PRESETS["cpu"]["policies"], "sk": dict(bc_weight=10.0),
                 "sr": {**PRESETS["cpu"]["policies"]["sr"], "bc_weight": 1.0}},
    "sr_alive": "progress",
}
# The named variant that holds the S_R policy near the demonstrations' pose unless its critic finds
# a gain (issue: the force policy): `cpu-bc-progress`'s S_R behaviour cloning at weight 1 was
# measured against an R_SR critic whose Q is ~100 (gamma 0.99, R_SR <= 1 per step), so it barely
# counted, and the 100k-step S_R policy drove the arm into joint limits in 71 of 120 handwheel cases
# (results/table1_cpu_bc_progress_100k_valves/). TD3+BC divides the actor's Q term by mean |Q|;
# with the squared error summed over the 2-3 S_R axes, weight 1 is 5-7x as strong as TD3+BC's
# alpha = 2.5 (whose error is a mean over the axes).
# The S_K policy keeps `cpu-bc-progress`'s settings, whose S_K half beat Manual on the handwheel.
PRESETS["cpu-td3bc"] = {
    **PRESETS["cpu-bc-progress"],
    "policies": {**PRESETS["cpu-bc-progress"]["policies"],
                 "sr": {**PRESETS["cpu-bc-progress"]["policies"]["sr"], "bc_weight": 1.0, "bc_normalise_q": True}},
}
# The named task variant that keeps the S_R pose within 0.1 rad of the held grasp (issue: the force
# policy; results/table1_cpu_td3bc_100k_valves/): `cpu-td3bc`'s S_R policy carried the offsets to
# 0.3-0.6 rad, where the arm nears a joint limit and the force policy (cloned from Manual, which
# cuts the force there) takes the large decrease and stalls the wheel. Clamping its checkpoints at
# 0.1 rad at evaluation only raised SwRL from -20.0 % to -10.3 % (handwheel) and from -0.6 % to
# +4.7 % (lever); this variant trains with the clamp, so that the force policy learns in the poses
# the S_R policy can reach.
PRESETS["cpu-td3bc-tight"] = {**PRESETS["cpu-td3bc"], "env": {"max_rot_offset": 0.1}}
# The named learner variant that clones the S_K policy toward the Manual rule in the states it meets
# (issue: the force policy; DAgger's relabelling): `cpu-td3bc-tight`'s S_K policy is cloned only on
# the demonstrations, whose S_R accelerations are all 0; in the states its own S_R policy leads to
# it took the large decrease at 0 N on a still wheel and held it for the whole episode (23 of the
# 120 paper handwheel cases stalled, results/table1_cpu_td3bc_tight_100k_valves/), where Manual
# raises the force. Here every row of the S_K batch, online ones included, carries the rule's
# choice for its observation (schema.TD_EXPERT_ACTION) and the weight-10 cloning covers them all.
PRESETS["cpu-dagger"] = {
    **PRESETS["cpu-td3bc-tight"],
    "policies": {**PRESETS["cpu-td3bc-tight"]["policies"],
                 "sk": {**PRESETS["cpu-td3bc-tight"]["policies"]["sk"], "bc_rows": "all"}},
}
# The named task variant for the door (issue: the force policy): `cpu-dagger`'s door S_R policy slid
# the grasp along the hinge axis (its translation, up to 0.1 m) and stalled the door in 4 of the 10
# paper cases, 0.2-18.8 deg against Manual's 43-45 (results/table1_cpu_dagger_100k_door_drawer/).
PRESETS["cpu-dagger-rot"] = {**PRESETS["cpu-dagger"], "env": {**PRESETS["cpu-dagger"]["env"], "max_trans_offset": 0.0}}
# The named learner variant for the metric (issue: the force policy): on the paper's 120 handwheel
# cases the Manual rule without its near-limit cut reaches +12.5 % against the rule (85 of 120
# episodes end at a joint limit, Manual: 4), level with the vanilla baseline's +12.3 % at seed 1,
# whose force is cloned toward the rule only on the demonstrations
# (results/manual_nocut_valves/). `cpu-dagger`'s labels carry the cut into SwRL's S_K policy on
# every row; here they are the band rule's choice.
PRESETS["cpu-dagger-nocut"] = {**PRESETS["cpu-dagger"], "dagger_rule": "manual-nocut"}
# The named task variant that gives the S_R policy its room back (issue: the force policy): the
# 0.1 rad clamp of `cpu-td3bc-tight` was set because the S_R poses past it led the cut-cloned force
# policy into the large decrease; with the no-cut labels that cause is gone, and a fixed S_R tilt of
# 0.3 rad about the handle's bar axis lifts the no-cut rule on the handwheel from +12.5 % to +16.4 %
# against Manual (the best of seven fixed tilts per case: +30.8 %;
# results/handwheel_cpu_dagger_nocut_wide_100k/sr_posture_probe.py). The clamp is the env's default
# 0.6 rad. Measured there, 100k steps, seed 0: SwRL +5.1 % (its S_R policy tilts far both ways).
PRESETS["cpu-dagger-nocut-wide"] = {
    **PRESETS["cpu-dagger-nocut"],
    "env": {k: v for k, v in PRESETS["cpu-dagger-nocut"]["env"].items() if k != "max_rot_offset"},
}
# The same with the clamp at 0.3 rad, the probe's best fixed tilt: the 0.6 rad clamp also lets the
# S_R exploration reach the tilts that drop the grasp (held at -0.3 rad about the closing axis the
# probe lost it in 25 of 120 cases). Measured there: SwRL +14.6 %, +2.0 +- 2.1 % above its S_K half.
PRESETS["cpu-dagger-nocut-mid"] = {**PRESETS["cpu-dagger-nocut"], "env": {**PRESETS["cpu-dagger-nocut"]["env"], "max_rot_offset": 0.3}}
# The named learner variant that lets the S_R critic see the end of the episode (issue: the force
# policy): R_SR pays for keeping the task going, and the handwheel episodes of `cpu-dagger-nocut-mid`
# end at a joint limit after a median 622 policy steps (of 800). At gamma 0.99 the -100 there is
# worth 100 * 0.99^622 = 0.2 from the start, and ending 58 steps later 0.1 more: a tilt chosen early
# cannot pay in the S_R critic's eyes. At 0.998 (a 500-step horizon) they are worth 29 and 16. The
# S_K policy keeps 0.99 (its band reward is immediate). Measured (100k env steps,
# results/handwheel_cpu_dagger_nocut_wide_100k/long_seed*, results/lever_cpu_dagger_nocut_100k/long_seed0):
# worse than 0.99 on both valves, handwheel +11.7 % and +6.5 % (seeds 0, 1; `-mid` +14.6, +13.0),
# lever +2.5 % (`-mid` +6.8 %); kept as a measured setting, not a recommendation.
PRESETS["cpu-dagger-nocut-mid-long"] = {
    **PRESETS["cpu-dagger-nocut-mid"],
    "policies": {**PRESETS["cpu-dagger-nocut-mid"]["policies"],
                 "sr": {**PRESETS["cpu-dagger-nocut-mid"]["policies"]["sr"], "gamma": 0.998}},
}
# The named learner variant that frees the S_R actor of its behaviour cloning (issue: the force
# policy): `cpu-td3bc`'s S_R cloning toward the demonstrations' a_R = 0 is weighed against a
# unit-scale Q, while the tilt that pays (+0.3 rad about the bar axis: +16.4 % for the no-cut rule,
# sr_posture_probe.py) differs from holding the grasp by ~0.2 in Q (the joint-limit -100, 600 steps
# away): on the offline rows, whose states look like the first steps of every episode, the cloning
# says "do not start tilting". Here the S_R actor is the plain TQC actor; the 0.3 rad clamp stays.
# Measured (100k env steps, results/handwheel_cpu_dagger_nocut_wide_100k/free_seed*): worse, handwheel
# +4.9 % and +4.0 % (seeds 0, 1; `-mid` +14.6, +13.0), its S_R policy tilting in 87-89 % of the
# steps and both ways; kept as a measured setting, not a recommendation.
PRESETS["cpu-dagger-nocut-mid-free"] = {
    **PRESETS["cpu-dagger-nocut-mid"],
    "policies": {**PRESETS["cpu-dagger-nocut-mid"]["policies"],
                 "sr": {**PRESETS["cpu-dagger-nocut-mid"]["policies"]["sr"], "bc_weight": 0.0}},
}
# The named learner variant that explores the S_R postures (issue: the force policy): the S_R action
# is an acceleration of the offsets, so TQC's white acting noise partly averages out and the tilts
# that pay (sr_posture_probe.py: +0.3 rad about the bar axis, +16.4 % for the no-cut rule) may be
# visited too seldom for the critic to value them; pink noise (Eberhard et al. 2023, learners/colored_noise.py) holds a direction
# for a large part of an episode. Only the S_R acting noise changes (the vanilla baseline's actor
# gets it too); the cloning and the 0.3 rad clamp stay. Measured (100k env steps,
# results/handwheel_cpu_dagger_nocut_wide_100k/pink_seed*): level, handwheel +12.6 % and +12.9 %
# (seeds 0, 1; `-mid` +14.6, +13.0), level with its S_K half at both; kept as a measured setting.
PRESETS["cpu-dagger-nocut-mid-pink"] = {
    **PRESETS["cpu-dagger-nocut-mid"],
    "policies": {**PRESETS["cpu-dagger-nocut-mid"]["policies"],
                 "sr": {**PRESETS["cpu-dagger-nocut-mid"]["policies"]["sr"], "noise_beta": 1.0}},
}
# The named learner variant with n-step returns (issue: the force policy, "n-step returns chosen by
# measurement"): every stored transition, online and offline, sums 3 rewards and bootstraps
# gamma^3 ahead (datasets/nstep.py), for both policies. At this budget (~6.7e4 updates per policy)
# a reward travels one step back per round of target updates with 1-step targets; with 3 steps the
# S_R critic sees a joint-limit ending three times as soon, at the cost of the bias of summing
# along the exploring policy's own actions (no off-policy correction, as DrQ-v2 and Rainbow).
# Measured (100k env steps, results/handwheel_cpu_dagger_nocut_wide_100k/n3_seed0): worse, handwheel
# seed 0 +6.6 % (`-mid` +14.6 %), -6.0 +- 3.3 % below its S_K half; kept as a measured setting.
PRESETS["cpu-dagger-nocut-mid-n3"] = {
    **PRESETS["cpu-dagger-nocut-mid"],
    "agent": {**PRESETS["cpu-dagger-nocut-mid"]["agent"], "n_step": 3},
}
# The named learner variant that lets the S_R critic overrule the S_R cloning where it knows better
# (issue: the force policy): `-mid`'s S_R actor is cloned toward the demonstrations' held pose on
# every offline row, the near-limit states of the Manual episodes included, where a tilt would pay
# (the no-cut rule tilting only there: +15.0 %, sr_late_tilt_probe.py); without the cloning
# (`-free`) it tilts everywhere and loses. The Q-filter (Nair et al. 2018) clones a row only where
# the critic rates the held pose at least as high as the actor's own action.
# Measured (100k env steps, results/handwheel_cpu_dagger_nocut_wide_100k/qf_seed0): worse,
# handwheel seed 0 +9.7 % (`-mid` +14.6 %), -2.8 +- 2.0 % below its S_K half; kept as a measured setting.
PRESETS["cpu-dagger-nocut-mid-qfilter"] = {
    **PRESETS["cpu-dagger-nocut-mid"],
    "policies": {**PRESETS["cpu-dagger-nocut-mid"]["policies"],
                 "sr": {**PRESETS["cpu-dagger-nocut-mid"]["policies"]["sr"], "bc_q_filter": True}},
}

# The named data variant that shows the S_R critic what a tilt does (issue: the force policy): the
# Manual demonstrations hold S_R at the grasp pose, one action in every state, so the offline half of
# each S_R batch has no counterfactual, and the S_R policy learns the tilts only from its own
# exploration. `datasets/<object>_tilted` (policies/tilted.py) has the same seeds and cases, the
# force of the no-cut rule `-mid` clones S_K toward, and each episode's S_R rotations held at a tilt
# drawn within the 0.3 rad clamp, so every episode shows how far its tilt lets that force turn.
# Measured (100k env steps, results/handwheel_cpu_dagger_nocut_wide_100k/tilted_seed0): worse,
# handwheel seed 0 +9.4 % (`-mid` +14.6 %), -3.2 +- 2.7 % below its S_K half: the S_R actor clones
# the random tilts and tilts in 87 % of the steps; kept as a measured setting.
PRESETS["cpu-dagger-nocut-mid-tilted"] = {**PRESETS["cpu-dagger-nocut-mid"], "demonstrations": "tilted"}
# The same data with the S_R cloning Q-filtered (Nair et al. 2018 pair demonstrations with the
# filter): the tilted rows' S_R actions drive toward tilts drawn at random, some of which cost, so the
# S_R actor clones a row only where its critic rates that action at least as high as its own.
# Measured (100k env steps, results/handwheel_cpu_dagger_nocut_wide_100k/tq_seed0): worse, handwheel
# seed 0 +6.9 %, -5.7 +- 3.0 % below its S_K half, 12 grasps lost; kept as a measured setting.
PRESETS["cpu-dagger-nocut-mid-tilted-qfilter"] = {
    **PRESETS["cpu-dagger-nocut-mid-qfilter"], "demonstrations": "tilted",
}
# The named learner variant that hands the S_R critic what each episode earned (issue: the force
# policy): `-long`'s 0.998 discount makes a tilt that delays the joint-limit ending worth ~16 from an
# episode's start (0.2 at 0.99), but a 1-step target carries that back one step per backup, and
# `-long` was measured below `-mid`. Here every S_R target atom is lifted to at least the row's
# discounted return to the end of its episode (`mc_bound`, datasets/mc_returns.py; MCAC, Wilcox et
# al. NeurIPS 2022), offline rows and online ones alike, so an episode that a tilt kept going pays
# all of its steps at once. The S_K policy keeps `-mid`'s.
# Measured (100k env steps, results/handwheel_cpu_dagger_nocut_wide_100k/lmc_seed0): worse, handwheel
# seed 0 +9.4 % (`-mid` +14.6 %, `-long` +11.7 %), -3.2 +- 2.9 % below its S_K half, no grasp lost;
# kept as a measured setting.
PRESETS["cpu-dagger-nocut-mid-long-mc"] = {
    **PRESETS["cpu-dagger-nocut-mid-long"],
    "policies": {**PRESETS["cpu-dagger-nocut-mid-long"]["policies"],
                 "sr": {**PRESETS["cpu-dagger-nocut-mid-long"]["policies"]["sr"], "mc_bound": True}},
}
# The named learner variant with more critic updates per env step (issue: the force policy, "UTD
# chosen by measurement"; RLPD's own recipe raises it to 10-20 with LayerNorm and an ensemble, which
# these critics have): each update takes two critic steps on two batches, then one actor step, for
# both policies (UTD 1.33 against 0.67), so the critics fit the same env steps twice as often.
# Measured (100k env steps, results/handwheel_cpu_dagger_nocut_wide_100k/utd2_seed*): level, handwheel
# seeds 0, 1 +14.5 %, +12.1 % (`-mid` +14.6, +13.0), +0.7 +- 1.2 % above its S_K half; kept as a setting.
PRESETS["cpu-dagger-nocut-mid-utd2"] = {
    **PRESETS["cpu-dagger-nocut-mid"],
    "agent": {**PRESETS["cpu-dagger-nocut-mid"]["agent"], "utd": 2},
}
# The named task variant in which the S_R action is a pose target (issue: the force policy): the
# paper's S_R action is an acceleration, integrated twice into the tilt, so a tilt is a sequence of
# actions, its exploration noise averages out and the critic must credit one step of a long push.
# The probes of results/handwheel_cpu_dagger_nocut_wide_100k/ held each posture with a PD loop, and
# held postures are what paid (+16.4 % for one fixed tilt, +15.0 % taken only near a limit). Here the
# action is that held posture: a fraction of the 0.3 rad clamp, reached by the planner's PD loop
# (`EnvConfig.sr_action = "target"`), so one action is one tilt and the cloning toward 0 is the
# cloning toward the grasp pose, as before. The Manual demonstrations are the same episodes.
# Measured (100k env steps, results/handwheel_cpu_dagger_nocut_mid_target_100k/): level, handwheel
# seed 0 +12.5 %, its S_K half to within 0.1 %; no grasp lost in training; kept as a setting.
PRESETS["cpu-dagger-nocut-mid-target"] = {
    **PRESETS["cpu-dagger-nocut-mid"], "env": {**PRESETS["cpu-dagger-nocut-mid"]["env"], "sr_action": "target"},
}
# The same with pink acting noise for the S_R policy: on a pose target, white noise is filtered out by
# the PD loop (the pose follows the mean), whereas pink noise holds a tilt for a while, which is the
# probes' experiment done on-policy. Measured there: +11.4 %, -1.1 +- 1.7 % below its S_K half.
PRESETS["cpu-dagger-nocut-mid-target-pink"] = {
    **PRESETS["cpu-dagger-nocut-mid-target"],
    "policies": {**PRESETS["cpu-dagger-nocut-mid-target"]["policies"],
                 "sr": {**PRESETS["cpu-dagger-nocut-mid-target"]["policies"]["sr"], "noise_beta": 1.0}},
}
# The named learner variant in which the S_R policy decides at 10 Hz (issue: the force policy): both
# policies act at 100 Hz in the paper, which the force needs (its band is held step by step), but an
# S_R decision then lasts 10 ms (a rate change of at most 0.01 rad/s, which the next decisions may
# undo), so the S_R critic must tell tilts apart by what one such step changes, with one-step backups
# that carry a joint-limit ending hundreds of steps ahead back one step at a time. Here the S_R
# policy decides every 10 env steps and holds its acceleration in between (TQCConfig.action_repeat):
# one decision lasts 0.1 s, each stored S_R transition sums its 10 rewards and
# bootstraps 0.99^10 ahead (the same discount per second; along a held action a k-step target needs
# no off-policy correction, unlike `-n3`'s), and the Manual demonstrations, whose S_R action is 0
# throughout, are held actions at every row. The S_K policy still decides every step.
# Measured (100k env steps, results/handwheel_cpu_dagger_nocut_mid_sr10hz_100k/): worse, handwheel
# seed 0 +4.3 %, -8.4 +- 3.3 % below its S_K half, 10 grasps lost; kept as a measured setting.
PRESETS["cpu-dagger-nocut-mid-sr10hz"] = {
    **PRESETS["cpu-dagger-nocut-mid"],
    "policies": {**PRESETS["cpu-dagger-nocut-mid"]["policies"],
                 "sr": {**PRESETS["cpu-dagger-nocut-mid"]["policies"]["sr"], "action_repeat": 10}},
}

# The named variants in which the S_R policy picks a held pose target every 25 or 50 env steps (issue:
# the force policy): on a pose target one 100 Hz decision moves the pose by a thousandth of its step
# (the PD loop settles in ~2.4 s), and at 10 Hz by 2 %, so the S_R critic cannot tell one decision
# from another and the actor follows its cloning toward the grasp pose (`-target`'s result). A
# decision held 0.25 s (4 Hz) moves 9 % of the way, held 0.5 s (2 Hz) 26 %. The S_R discount is 0.998
# per env step (5 s, as `-long`), which at these rates is 20 or 10 decisions, not `-long`'s 500
# backups, so that a joint-limit ending a few seconds ahead reaches the decision that could delay it.
# Measured (100k env steps, results/handwheel_cpu_dagger_nocut_mid_target_100k/): `-sr4hz` handwheel
# seeds 0, 1 +14.7 %, +14.3 %, above their S_K half by +1.9 +- 0.8 % (paired; `-mid` -0.3 +- 1.6);
# `-sr2hz` seed 0 +15.3 %, +2.8 +- 1.5 % above it; lever `-sr4hz` seeds 0, 1, 2 +7.9 %, +6.4 %, +8.1 %,
# level with it (+0.7 +- 0.5 %; results/lever_cpu_dagger_nocut_100k/); vanilla and SwRL-S_R with this preset below
# SwRL on both valves (results/table1_cpu_dagger_nocut_mid_target_sr4hz_100k_valves/). Hold and discount apart: `-sr4hz-gamma99` below.
PRESETS["cpu-dagger-nocut-mid-target-sr4hz"] = {
    **PRESETS["cpu-dagger-nocut-mid-target"],
    "policies": {**PRESETS["cpu-dagger-nocut-mid-target"]["policies"],
                 "sr": {**PRESETS["cpu-dagger-nocut-mid-target"]["policies"]["sr"], "action_repeat": 25, "gamma": 0.998}},
}
# The ablation of `-sr4hz`'s two changes: its held decision with the S_R discount left at 0.99 per env
# step (0.78 per held decision, a horizon of about 1 s), so that the hold is measured apart from the
# longer discount (`-target` is the discount's 0.99 without the hold). Measured (handwheel seed 0, 100k
# env steps, results/handwheel_cpu_dagger_nocut_mid_target_100k/): +12.6 %, level with its S_K half
# (-0.0 +- 1.3 %) and with `-target` (+12.5 %), 2.2 +- 1.2 % below `-sr4hz` seed 0: the hold pays only
# with the longer discount.
PRESETS["cpu-dagger-nocut-mid-target-sr4hz-gamma99"] = {
    **PRESETS["cpu-dagger-nocut-mid-target-sr4hz"],
    "policies": {**PRESETS["cpu-dagger-nocut-mid-target-sr4hz"]["policies"],
                 "sr": {**PRESETS["cpu-dagger-nocut-mid-target-sr4hz"]["policies"]["sr"], "gamma": 0.99}},
}
# The named learner variant with TQC's own ensemble size (issue: the force policy, "ensemble settings
# chosen by measurement"): `-sr4hz` with 5 critics per policy instead of 3, as TQC's paper and the
# `paper` preset have them, dropping 2 of each critic's 25 quantiles as before (10 of 125, the same
# share as 6 of 75), so that only the ensemble's size changes. Measured (handwheel seed 0, 100k env
# steps, results/handwheel_cpu_dagger_nocut_mid_target_100k/): level, +13.3 % (-0.3 +- 1.1 % against
# `-sr4hz`'s three seeds, paired), +0.8 +- 1.8 % above its S_K half, 28 env steps/s alone against 33
# with 3 critics; kept as a setting, the CPU presets keep 3.
PRESETS["cpu-dagger-nocut-mid-target-sr4hz-critics5"] = {
    **PRESETS["cpu-dagger-nocut-mid-target-sr4hz"],
    "agent": {**PRESETS["cpu-dagger-nocut-mid-target-sr4hz"]["agent"], "n_critics": 5},
}
PRESETS["cpu-dagger-nocut-mid-target-sr2hz"] = {
    **PRESETS["cpu-dagger-nocut-mid-target-sr4hz"],
    "policies": {**PRESETS["cpu-dagger-nocut-mid-target-sr4hz"]["policies"],
                 "sr": {**PRESETS["cpu-dagger-nocut-mid-target-sr4hz"]["policies"]["sr"], "action_repeat": 50}},
}

# The named task variant in which the policies see the force they apply (issue: the force policy, its
# cause 4): `-sr4hz` with every frame carrying F / F_max and the last S_K action one-hot
# (`EnvConfig.observe_force`, envs/observation.py), so that the force policy's state is in its window
# and not only in the torques, where one 0.5 N step moves a scaled torque by at most 0.006. The
# Manual rows get the same slots, rebuilt from their recorded force choices.
PRESETS["cpu-dagger-nocut-mid-target-sr4hz-forceobs"] = {
    **PRESETS["cpu-dagger-nocut-mid-target-sr4hz"],
    "env": {**PRESETS["cpu-dagger-nocut-mid-target-sr4hz"]["env"], "observe_force": True},
}

# The named task variant with the paper's printed delta-F set (0.1, 0, -0.1, 1) instead of the
# authors' (0.1, 0, -0.1, -1) (issue: the force policy, its cause 2): a large increase in place of the
# large decrease. The Manual rule has no large decrease then (its near-limit cut is the -0.1 step) and
# never picks the +1, and the demonstrations mixed in are recorded under the same set
# (datasets/<object>_paperforce: the offline data comes from the env it is mixed into).
PRESETS["cpu-dagger-nocut-mid-target-sr4hz-paperforce"] = {
    **PRESETS["cpu-dagger-nocut-mid-target-sr4hz"],
    "env": {**PRESETS["cpu-dagger-nocut-mid-target-sr4hz"]["env"], "force_deltas": FORCE_DELTA_SETS["paper"]},
    "demonstrations": "paperforce",
}

DAGGER_RULES = ("manual", "manual-nocut")
# per-policy TQC fields a preset (`policies`) or the --sk-* / --sr-* flags may set
POLICY_FIELDS = ("init_alpha", "actor_init_std", "bc_weight", "bc_rows", "gamma", "noise_beta", "bc_q_filter", "mc_bound",
                 "action_repeat")


def policy_overrides(run) -> dict[str, dict]:
    """Per-policy TQC fields of a run config (`SwRLConfig`): the preset's, then the --sk-* / --sr-*
    flags given. The vanilla
    baseline's one continuous policy ("vanilla") gets the S_R policy's, so that it explores the S_R
    accelerations as SwRL's S_R policy does, and the S_K policy's behaviour-cloning weight (equal
    baselines); --vanilla-bc-rows sets its cloning rows."""
    out = {n: dict(v) for n, v in PRESETS[run.preset].get("policies", {}).items()}
    for name in ("sk", "sr"):
        for field in POLICY_FIELDS:
            value = getattr(run, f"{name}_{field}", None)
            if value is not None:
                out.setdefault(name, {})[field] = value
    # not action_repeat: the vanilla action carries the force too, which acts every step
    vanilla_fields = {k: v for k, v in out.get("sr", {}).items() if k != "action_repeat"}
    vanilla_fields.update({"bc_weight": out["sk"]["bc_weight"]} if "bc_weight" in out.get("sk", {}) else {})
    if getattr(run, "vanilla_bc_rows", None) is not None:
        vanilla_fields["bc_rows"] = run.vanilla_bc_rows
    if vanilla_fields:
        out.setdefault("vanilla", vanilla_fields)
    return out


def dagger_rule_for(run) -> str:
    """The rule whose force choice labels every row of a `bc_rows="all"` policy: the preset's
    `dagger_rule`, else the Manual rule."""
    rule = PRESETS[run.preset].get("dagger_rule", "manual")
    if rule not in DAGGER_RULES:
        raise ValueError(f"preset {run.preset!r}: dagger_rule must be one of {', '.join(DAGGER_RULES)}, got {rule!r}")
    return rule


def demonstrations_for(run) -> str:
    """Which shipped datasets a run mixes in when --dataset names none: the preset's
    `demonstrations` ("tilted": datasets/<object>_tilted), else the Manual ones."""
    return PRESETS[run.preset].get("demonstrations", "manual")


def sr_alive_for(run) -> str:
    """The run's R_SR alive mode: --sr-alive, else the preset's, else the paper's "always"."""
    return run.sr_alive or PRESETS[run.preset].get("sr_alive", "always")


def env_settings_for(run) -> dict:
    """The `EnvConfig` fields a run trains with: the preset's `env`, then the run's
    flags (`sr_alive`, `sr_max_rot_offset`, `sr_max_trans_offset`, `sr_action`, `observe_force`,
    `object_damping`, `velocity_band`); the rest stay the defaults."""
    out = {"sr_alive": sr_alive_for(run), **PRESETS[run.preset].get("env", {})}
    for field in ("sr_action", "observe_force", "object_damping", "velocity_band"):
        if getattr(run, field, None) is not None:
            out[field] = getattr(run, field)
    check_velocity_band(out.get("velocity_band"), "--velocity-band")
    for field in ("max_rot_offset", "max_trans_offset"):
        value = getattr(run, f"sr_{field}", None)
        if value is not None:
            if value < 0:
                raise ValueError(f"--sr-{field.replace('_', '-')} must be >= 0, got {value}")
            out[field] = float(value)
    return out


def agent_config_for(preset: str, **overrides) -> TQCConfig:
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; choose one of {', '.join(PRESETS)}")
    return TQCConfig(**{**PRESETS[preset]["agent"], **overrides})
