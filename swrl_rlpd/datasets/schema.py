"""The one feature schema: env spaces <-> LeRobot features <-> TensorDict keys.

Every other module takes names from here, so renaming a key is one edit.

LeRobot frame (one per policy step, 100 fps):
- `observation.state`        float32 (27,)  the current observation frame (envs/observation.py);
- `next.observation.state`   float32 (27,)  the frame after the action (so the last transition of
                                            an episode is complete); the 10-frame windows are
                                            rebuilt from consecutive frames of one episode,
                                            left-padded with frame 0 as the env does at reset;
- `action.force`             int64   (1,)   index into the env's delta-F choices;
- `action.redundant`         float32 (n_R,) S_R accelerations in [-1, 1];
- `action`                   float32 (1 + n_R,) the same action flat, for third-party code that
                                            looks for exactly `action` (LeRobot's policies and RL
                                            buffer): [bin centre of action.force in [-1, 1],
                                            action.redundant...], the mapping of
                                            envs/flat_action.py over the env's K force choices
                                            (`n_force` in meta/swrl_rlpd.json); always derived
                                            from the two split columns (`flat_action_column`);
- `next.reward`, `next.reward_sk`, `next.reward_sr`   float32 (1,);
- `next.done`, `next.terminated`, `next.truncated`, `next.success`   bool (1,);
- `object.joint_pos`, `object.joint_vel`              float32 (1,) true object joint state;
- `case.params`              float32 (K,)   the episode's case parameters, names = the object's
                                            case keys.

TensorDict transition (what replay buffers store and learners read), batch dims first:
`observation` [10, 27], `action_force` int64 [], `action_redundant` [n_R], and under `next`:
`observation` [10, 27], `reward`, `reward_sk`, `reward_sr` [1], `terminated`, `truncated`,
`done` bool [1] (offline transitions also carry `object_joint_vel` [1] there). Generic single-policy learners use `action` instead of the two action keys.
"""

from __future__ import annotations

import numpy as np

from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.envs.flat_action import flatten_action
from swrl_rlpd.envs.observation import FRAME_SIZE

# LeRobot feature names
OBS_STATE = "observation.state"
NEXT_OBS_STATE = "next.observation.state"
ACTION_FORCE = "action.force"
ACTION_REDUNDANT = "action.redundant"
ACTION = "action"
REWARD = "next.reward"
REWARD_SK = "next.reward_sk"
REWARD_SR = "next.reward_sr"
DONE = "next.done"
TERMINATED = "next.terminated"
TRUNCATED = "next.truncated"
SUCCESS = "next.success"
OBJECT_JOINT_POS = "object.joint_pos"
OBJECT_JOINT_VEL = "object.joint_vel"
CASE_PARAMS = "case.params"

# TensorDict keys
TD_OBS = "observation"
TD_ACTION = "action"
TD_ACTION_FORCE = "action_force"
TD_ACTION_REDUNDANT = "action_redundant"
TD_REWARD = "reward"
TD_REWARD_SK = "reward_sk"
TD_REWARD_SR = "reward_sr"
TD_TERMINATED = "terminated"
TD_TRUNCATED = "truncated"
TD_DONE = "done"
# the object's joint velocity after the step (under `next`), read from the offline data for reward relabelling
TD_OBJECT_JOINT_VEL = "object_joint_vel"
# set by the mixed sampler: True on the rows that came from the offline (demonstration) buffer
TD_OFFLINE = "is_offline"
# the action the Manual rule takes in the row's observation (S_K: its force index), stored by the
# trainer when a policy clones toward it on every row (TQCConfig.bc_rows = "all", DAgger-style)
TD_EXPERT_ACTION = "expert_action"
# under `next` of an n-step transition: gamma^k, the bootstrap's discount over its k steps (datasets/nstep.py)
TD_DISCOUNT = "discount"
# the discounted return from the row's step to the end of its episode along the stored actions, the
# lower bound of a `TQCConfig.mc_bound` policy's targets (datasets/mc_returns.py)
TD_MC_RETURN = "mc_return"

FRAME_NAMES = (
    [f"q{i}_norm" for i in range(1, 8)]
    + [f"tau{i}_scaled" for i in range(1, 8)]
    + ["tcp_x", "tcp_y", "tcp_z"]
    + [f"tcp_r{r}{c}" for r in range(3) for c in range(3)]
    + ["joint_vel_estimate"]
)
assert len(FRAME_NAMES) == FRAME_SIZE


def _scalar(dtype: str, name: str) -> dict:
    return {"dtype": dtype, "shape": (1,), "names": [name]}


def lerobot_features(n_redundant: int, case_keys: list[str] | tuple[str, ...]) -> dict[str, dict]:
    """The LeRobot `features` dict for an env with `n_redundant` S_R actions and these case keys."""
    return {
        OBS_STATE: {"dtype": "float32", "shape": (FRAME_SIZE,), "names": list(FRAME_NAMES)},
        NEXT_OBS_STATE: {"dtype": "float32", "shape": (FRAME_SIZE,), "names": list(FRAME_NAMES)},
        ACTION_FORCE: _scalar("int64", "delta_force_index"),
        ACTION_REDUNDANT: {
            "dtype": "float32",
            "shape": (n_redundant,),
            "names": [f"xddot_R{i}" for i in range(n_redundant)],
        },
        ACTION: {
            "dtype": "float32",
            "shape": (1 + n_redundant,),
            "names": ["force_bin_centre"] + [f"xddot_R{i}" for i in range(n_redundant)],
        },
        REWARD: _scalar("float32", "reward"),
        REWARD_SK: _scalar("float32", "reward_sk"),
        REWARD_SR: _scalar("float32", "reward_sr"),
        DONE: _scalar("bool", "done"),
        TERMINATED: _scalar("bool", "terminated"),
        TRUNCATED: _scalar("bool", "truncated"),
        SUCCESS: _scalar("bool", "success"),
        OBJECT_JOINT_POS: _scalar("float32", "joint_pos"),
        OBJECT_JOINT_VEL: _scalar("float32", "joint_vel"),
        CASE_PARAMS: {"dtype": "float32", "shape": (len(case_keys),), "names": list(case_keys)},
    }


def flat_action_column(episode: dict[str, np.ndarray], n_force: int) -> np.ndarray:
    """The `action` column (T, 1 + n_R) of an episode's split action columns, K = `n_force` choices."""
    return flatten_action(episode[ACTION_FORCE][:, 0], episode[ACTION_REDUNDANT], n_force)


def n_force(collection_meta: dict) -> int:
    """K, the force choices a dataset's `action` encodes: as its meta/swrl_rlpd.json records it, else
    the env's default."""
    return int(collection_meta.get("n_force", len(EnvConfig().force_deltas)))


def force_rule(config: EnvConfig) -> dict:
    """What an `action.force` index did to the applied force when the dataset was recorded, as its
    meta/swrl_rlpd.json records it (`recorded_force_rule` reads it back)."""
    return {
        "force_deltas": [float(d) for d in config.force_deltas],
        "force_scale": float(config.force_scale),
        "initial_force": float(config.initial_force),
        "max_force": float(config.max_force),
    }


def recorded_task_fields(collection_meta: dict) -> dict:
    """The task fields (`EnvConfig.object_damping`, `velocity_band`: articulated_env.TASK_FIELDS) a
    dataset was recorded with, as `task_fields_of` gives them (None: the object's own)."""
    from swrl_rlpd.envs.articulated_env import TASK_FIELDS

    config = (collection_meta.get("env_kwargs") or {}).get("config") or {}
    return {k: tuple(config[k]) if isinstance(config.get(k), list) else config.get(k) for k in TASK_FIELDS}


def task_fields_differ(recorded: dict, wanted: dict) -> str:
    """'' when the two task-field mappings agree, else which differ, for an error message."""
    return ", ".join(f"{k} {recorded[k]} (here: {wanted[k]})" for k in wanted if recorded.get(k) != wanted[k])


def recorded_force_rule(collection_meta: dict) -> dict:
    """The force rule a dataset was recorded with: its metadata's, else the env's default (the
    datasets recorded before the field existed, the shipped ones among them, ran with it)."""
    return collection_meta.get("force_rule") or force_rule(EnvConfig())
