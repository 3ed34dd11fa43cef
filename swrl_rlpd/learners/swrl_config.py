"""The SwRL trainers' run configuration (`swrl-rlpd train swrl|vanilla|swrl-sr|swrl-sk`): the
`SwRLConfig` dataclass, the fields a resumed run may change, and the CLI that builds it with the
preset's TQC settings (learners/presets.py) and any TQC field given on the command line."""

from __future__ import annotations

import argparse
import dataclasses
from typing import Optional

from swrl_rlpd.config import add_dataclass_args, dataclass_from_args
from swrl_rlpd.learners.offpolicy import RESUMABLE_RUN_FIELDS
from swrl_rlpd.learners.presets import PRESETS, agent_config_for
from swrl_rlpd.learners.swrl_policy import POLICIES
from swrl_rlpd.learners.tqc import TQCConfig

TRAINERS = tuple(POLICIES)
LEARNER_BACKENDS = ("process", "thread")

@dataclasses.dataclass
class SwRLConfig:
    env: str = dataclasses.field(default="swrl_rlpd/HandwheelValve-v0", metadata={"help": "SwRL env id"})
    steps: int = dataclasses.field(default=100_000, metadata={"help": "total env steps"})
    out: str = dataclasses.field(default="runs/swrl", metadata={"help": "run folder"})
    dataset: tuple[str, ...] = dataclasses.field(
        default=(), metadata={"help": "Manual-controller LeRobot datasets for the offline buffers"}
    )
    offline_ratio_sk: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "offline share of S_K batches (default 0.5 on valves with a dataset, else 0)"}
    )
    offline_ratio_sr: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "offline share of S_R batches (default as for S_K)"}
    )
    preset: str = dataclasses.field(
        default="cpu", metadata={"help": f"a preset of learners/presets.py, one of {', '.join(PRESETS)}: 'cpu' is "
                                         "the paper's recipe at CPU size, 'paper' the paper's sizes and cadence, for a GPU"}
    )
    update_every: Optional[int] = dataclasses.field(
        default=None, metadata={"help": "env steps between update rounds (default from the preset)"}
    )
    updates_per_round: Optional[int] = dataclasses.field(
        default=None, metadata={"help": "gradient updates per policy per round (default from the preset)"}
    )
    episode_time_limit: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "seconds of articulation per training episode (default: the object's)"}
    )
    sk_init_alpha: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "initial temperature of the S_K policy (default from the preset)"}
    )
    sr_init_alpha: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "initial temperature of the S_R policy (default from the preset)"}
    )
    sr_actor_init_std: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "S_R actor starts at mean 0 with this std (default from the preset)"}
    )
    sk_bc_weight: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "behaviour-cloning weight of the S_K actor on offline rows (default from the preset)"}
    )
    sr_bc_weight: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "behaviour-cloning weight of the S_R actor on offline rows (default from the preset)"}
    )
    sr_bc_q_filter: Optional[bool] = dataclasses.field(
        default=None, metadata={"help": "clone the S_R actor only on the offline rows where its critic values the "
                                         "demonstrated action at least as high as its own (Q-filter; default from the preset)"}
    )
    sr_gamma: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "discount of the S_R policy's critic (default from the preset, else 0.99)"}
    )
    sr_mc_bound: Optional[bool] = dataclasses.field(
        default=None, metadata={"help": "lift the S_R critic's targets to at least each row's Monte-Carlo return "
                                         "(MCAC; datasets/mc_returns.py; default from the preset)"}
    )
    sr_action_repeat: Optional[int] = dataclasses.field(
        default=None, metadata={"help": "the S_R policy decides every k env steps and holds its action in between "
                                         "(k-step transitions; TQCConfig.action_repeat; default from the preset, else 1)"}
    )
    sr_noise_beta: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "temporal colour of the S_R policy's acting noise, power ~ 1/f^beta "
                                         "(0 white, TQC's; 1 pink; default from the preset, else 0)"}
    )
    sk_bc_rows: Optional[str] = dataclasses.field(
        default=None,
        metadata={"help": "rows of the S_K behaviour cloning: 'offline' (the demonstrations) or 'all' (every row, "
                  "toward the Manual rule's choice in its observation, DAgger-style; default from the preset)"},
    )
    vanilla_bc_rows: Optional[str] = dataclasses.field(
        default=None,
        metadata={"help": "rows of the vanilla baseline's behaviour cloning: 'offline' (the demonstrations) or 'all' "
                  "(its force coordinate also on every row, toward the Manual rule's choice, as --sk-bc-rows all "
                  "labels S_K; its S_R accelerations stay cloned on the demonstrations only; default 'offline')"},
    )
    sr_alive: Optional[str] = dataclasses.field(
        default=None,
        metadata={"help": "when R_SR is paid: 'always' (the paper) or 'progress' (only while the object "
                  "moves; envs/rewards.py); the offline rows are relabelled to match (default from the preset)"},
    )
    sr_max_rot_offset: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "rad, clamp on the accumulated S_R rotation (EnvConfig.max_rot_offset; default "
                                         "from the preset, else 0.6); its checkpoints are evaluated with it"}
    )
    sr_max_trans_offset: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "m, clamp on the accumulated S_R translation (EnvConfig.max_trans_offset; "
                                         "default from the preset, else 0.1); its checkpoints are evaluated with it"}
    )
    sr_action: Optional[str] = dataclasses.field(
        default=None, metadata={"help": "what the S_R action means: 'acceleration' (the paper) or 'target' (the S_R pose "
                                         "as a fraction of the offset clamp, reached by the planner's PD loop; "
                                         "EnvConfig.sr_action); default from the preset, else 'acceleration'"}
    )
    observe_force: Optional[bool] = dataclasses.field(
        default=None, metadata={"help": "append the applied force and the last S_K action to every observation frame "
                                         "(EnvConfig.observe_force; the offline rows' slots are rebuilt from their force "
                                         "choices); default from the preset, else off (the paper's frame)"}
    )
    object_damping: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "the object joint's damping in every episode, N m s or N s/m (EnvConfig."
                                         "object_damping; the door's task setting, e.g. 50: a door closer); default: "
                                         "the case's; its checkpoints are evaluated with it"}
    )
    velocity_band: Optional[tuple[float, ...]] = dataclasses.field(
        default=None, metadata={"help": "R_SK's band LOW HIGH in rad/s or m/s, the Manual labels' too (EnvConfig."
                                         "velocity_band; the drawer's task setting, 0.05 0.1 with --object-damping 40); "
                                         "default: the object's (the paper's); its checkpoints are evaluated with it"}
    )
    learning_starts: int = dataclasses.field(default=1_000, metadata={"help": "online steps before updates"})
    buffer_size: Optional[int] = dataclasses.field(
        default=None, metadata={"help": "online rows per policy (default: --steps, so every online step stays, as in "
                                         "RLPD and the paper: 1e6 rows for 1e6 steps); a resumed run may raise it"},
    )
    checkpoint_every: int = 10_000
    seed: int = 0
    device: str = dataclasses.field(default="auto", metadata={"help": "auto (CUDA if present), cpu, cuda"})
    torch_threads: int = dataclasses.field(
        default=1,
        metadata={"help": "torch intra-op threads (1: these small networks gain little from 2 threads, "
                  "and lose 5-10x when the cores are shared)"},
    )
    parallel_learners: bool = dataclasses.field(
        default=True,
        metadata={"help": "update the policies at the same time, one core each; the same results as "
                  "one after the other (--no-parallel-learners)"},
    )
    learner_backend: str = dataclasses.field(
        default="process",
        metadata={"help": "parallel learners in 'process'es (one per policy; threads instead on a GPU or inside an "
                  "executor's worker: a local pool's or Ray's) or 'thread's (the GIL serialises their Python halves)"},
    )
    act_while_learning: bool = dataclasses.field(
        default=False,
        metadata={"help": "step the env through the next update_every steps while the learners run a round, "
                  "acting with the actors as they were before it (one round stale; bench train measures the "
                  "gain); not the weights of the default loop, but the same ones with every backend"},
    )
    resume: bool = dataclasses.field(default=False, metadata={"help": "continue the run in --out"})
    quiet: bool = dataclasses.field(default=False, metadata={"help": "no progress bar"})


# fields a resumed run may change; everything else must match the checkpoint
RESUMABLE = tuple(f"run.{k}" for k in RESUMABLE_RUN_FIELDS + ("torch_threads", "parallel_learners", "learner_backend"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_dataclass_args(parser, SwRLConfig)
    group = parser.add_argument_group("TQC overrides (default: the preset's values)")
    for field in ("features", "lstm_hidden", "actor_hidden", "critic_hidden", "n_critics", "n_quantiles",
                  "drop_per_critic", "batch_size", "utd", "lr", "gamma", "n_step", "tau", "layer_norm", "obs_norm",
                  "obs_norm_min_std", "discrete_entropy_scale"):
        typ = {f.name: f for f in dataclasses.fields(TQCConfig)}[field]
        flag = "--" + field.replace("_", "-")
        if field in ("actor_hidden", "critic_hidden"):
            group.add_argument(flag, type=int, nargs="+", default=None)
        elif field in ("layer_norm", "obs_norm"):
            group.add_argument(flag, action=argparse.BooleanOptionalAction, default=None)
        else:
            group.add_argument(flag, type=type(typ.default), default=None)


def config_from_args(args: argparse.Namespace) -> tuple[SwRLConfig, TQCConfig]:
    run = dataclass_from_args(SwRLConfig, args)
    agent_fields = {f.name for f in dataclasses.fields(TQCConfig)}
    overrides = {
        k: tuple(v) if isinstance(v, list) else v
        for k, v in vars(args).items()
        if k in agent_fields and v is not None
    }
    return run, agent_config_for(run.preset, **overrides)
