"""Demonstration collection: the episode loop, worker processes, and crash-safe LeRobot writing.

Episodes run on an executor (swrl_rlpd/executor.py: W local processes, one env each, or this
process when W is 1; or Ray tasks across a cluster); one writer (this process) is the only one that
touches the dataset, and appends every finished episode to it in seed order. The episodes are taken one
ahead (collect/look_ahead.py: in a child process when W is 1, else in a thread), so the next one
runs while the last one is written. A worker only ever
hands over a whole episode, so a worker that dies mid-episode (its task rerun by Ray) costs
nothing: the episode is run again from its seed and written once.

Crash safety: SIGINT and SIGTERM only set a flag while an episode is being written, and otherwise
stop collection at once; whatever stops it (signal or exception), the episode in flight is dropped
and the finished ones are finalized, so the dataset on disk always opens. Episode i of a dataset uses seed `seed + i`, so `--resume` continues
the seed sequence instead of repeating it.
"""

from __future__ import annotations

import contextlib
import functools
import shutil
import signal
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import swrl_rlpd
from swrl_rlpd.collect.look_ahead import OneAheadProcess, OneAheadThread
from swrl_rlpd.datasets import journal, lerobot_io, schema
from swrl_rlpd.datasets.info import articulation, articulation_unit
from swrl_rlpd.envs.articulated_env import EnvConfig, changed_fields, task_fields_of, with_force_deltas, with_task_fields
from swrl_rlpd.envs.observation import FRAME_SIZE
from swrl_rlpd.executor import BackendConfig, open_executor
from swrl_rlpd.interrupts import signals_deferred
from swrl_rlpd.policies.manual import ManualPolicy
from swrl_rlpd.policies.tilted import TiltedDemonstrator

DEMO_RULES = ("manual", "manual-nocut")


@dataclass
class CollectConfig:
    env: str = field(default="swrl_rlpd/HandwheelValve-v0", metadata={"help": "Gymnasium env id"})
    episodes: int = field(
        default=10,
        metadata={"help": "episodes the dataset should hold (with --resume: in total, so re-running an "
                  "interrupted command completes it)"},
    )
    out: str = field(default="datasets/handwheel_manual", metadata={"help": "dataset folder"})
    seed: int = field(default=0, metadata={"help": "episode i of the dataset is reset with seed+i"})
    workers: int = field(default=1, metadata={"help": "processes running episodes (one env each)"})
    resume: bool = field(default=False, metadata={"help": "append to an existing dataset"})
    repo_id: str = field(default="", metadata={"help": "dataset repo id (default local/<folder>)"})
    rule: str = field(
        default="manual",
        metadata={"help": "the demonstrator's force rule: manual (the paper's Manual baseline) or manual-nocut "
                  "(the band rule without its near-limit cut)"},
    )
    force_deltas: str = field(
        default="authors",
        metadata={"help": "the S_K delta-F choices the env runs with: authors (0.1 0 -0.1 -1, the env's default) "
                  "or paper (the paper's printed 0.1 0 -0.1 1); the dataset's metadata records them"},
    )
    object_damping: Optional[float] = field(
        default=None,
        metadata={"help": "the object joint's damping in every episode, N m s or N s/m (EnvConfig.object_damping; "
                  "the door's task setting, e.g. 50); the dataset's metadata records it, and a run mixes the "
                  "data in only at the same damping"},
    )
    velocity_band: Optional[tuple[float, ...]] = field(
        default=None,
        metadata={"help": "R_SK's band LOW HIGH in rad/s or m/s, which the Manual rule targets (EnvConfig."
                  "velocity_band; the drawer's task setting, 0.05 0.1 with --object-damping 40); recorded like "
                  "--object-damping"},
    )
    demo_tilt: float = field(
        default=0.0,
        metadata={"help": "rad; above 0, each episode holds the S_R rotations at a tilt drawn uniformly within "
                  "+-demo_tilt (policies/tilted.py), so the demonstrations show what a tilt does; 0: held at "
                  "the grasp pose, as Manual does"},
    )


def demonstrator_for(config: CollectConfig):
    """The picklable `policy(env)` factory the config names (the Manual controller by default)."""
    if config.rule not in DEMO_RULES:
        raise ValueError(f"--rule must be one of {', '.join(DEMO_RULES)}, got {config.rule!r}")
    if config.demo_tilt < 0:
        raise ValueError(f"--demo-tilt must be >= 0 rad (0 holds the grasp pose), got {config.demo_tilt}")
    cut = config.rule == "manual"
    if config.demo_tilt > 0:
        return functools.partial(TiltedDemonstrator, max_tilt=config.demo_tilt, near_limit_cut=cut)
    return ManualPolicy if cut else functools.partial(ManualPolicy, near_limit_cut=False)


def recordable_env_kwargs(env_kwargs: dict) -> dict:
    """`env_kwargs` as JSON, an EnvConfig as its fields that differ from the defaults: what
    `gym.make(env_id, **...)` takes back (the replay test, robomimic's env_args, Minari)."""
    config = env_kwargs.get("config")
    return {**env_kwargs, "config": changed_fields(config)} if isinstance(config, EnvConfig) else env_kwargs


def controller_name(policy_factory) -> str:
    """`module.Class` of a factory, with a partial's arguments, as the dataset's metadata records it."""
    func = getattr(policy_factory, "func", policy_factory)
    name = f"{func.__module__}.{func.__qualname__}"
    keywords = getattr(policy_factory, "keywords", {})
    return name + (f"({', '.join(f'{k}={v!r}' for k, v in sorted(keywords.items()))})" if keywords else "")


@dataclass
class CollectResult:
    root: Path
    object_name: str
    episodes_written: int
    total_episodes: int
    frames_written: int
    mean_articulation: float  # mean final articulation of the episodes written here (info.articulation)
    stopped_by: str | None  # None, "SIGINT" or "SIGTERM"


class CollectionInterrupted(Exception):
    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signal_name = signal.Signals(signum).name


class CollectionFailed(RuntimeError):
    """An exception stopped collection; `result` says what was kept (finalized on disk)."""

    def __init__(self, result: CollectResult, cause: BaseException):
        super().__init__(
            f"collection stopped by {type(cause).__name__}: {cause}; {result.episodes_written} finished "
            f"episodes were saved ({result.total_episodes} in {result.root}), the partial episode was "
            "dropped" + ("; the dataset is finalized and loadable" if result.total_episodes else "")
        )
        self.result = result


class _SignalGuard:
    """SIGINT/SIGTERM raise `CollectionInterrupted`, except inside `deferred()`, where they wait."""

    def __init__(self):
        self.pending: int | None = None
        self.deferring = False

    def _handle(self, signum, _frame):
        if self.deferring:
            self.pending = signum
        else:
            raise CollectionInterrupted(signum)

    def __enter__(self):
        self.previous = {s: signal.signal(s, self._handle) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def __exit__(self, *exc):
        for signum, handler in self.previous.items():
            signal.signal(signum, handler)

    @contextlib.contextmanager
    def deferred(self):
        self.deferring = True
        try:
            yield
        finally:
            self.deferring = False
        if self.pending is not None:
            raise CollectionInterrupted(self.pending)


def run_episode(env, policy, seed: int) -> dict[str, np.ndarray]:
    """One episode with `policy`, as arrays (T, *shape) keyed by the schema's feature names.

    `object.joint_pos` / `object.joint_vel` are the object's state after the action, like the
    `next.*` columns, so the last frame holds the final articulation."""
    base = env.unwrapped
    case_keys = tuple(base.case_keys)
    obs, info = env.reset(seed=seed)
    policy.reset()
    features = schema.lerobot_features(base.n_redundant, case_keys)
    rows: dict[str, list] = {name: [] for name in features if name != schema.ACTION}
    done = False
    while not done:
        action = policy.act(obs)
        next_obs, reward, terminated, truncated, info = env.step(action)
        done = bool(terminated or truncated)
        # the paper's 27 values: an env's force slots are rebuilt from the force actions on loading
        rows[schema.OBS_STATE].append(obs[-1, :FRAME_SIZE])
        rows[schema.NEXT_OBS_STATE].append(next_obs[-1, :FRAME_SIZE])
        rows[schema.ACTION_FORCE].append([action["force"]])
        rows[schema.ACTION_REDUNDANT].append(action["redundant"])
        rows[schema.REWARD].append([reward])
        rows[schema.REWARD_SK].append([info["reward_sk"]])
        rows[schema.REWARD_SR].append([info["reward_sr"]])
        rows[schema.DONE].append([done])
        rows[schema.TERMINATED].append([terminated])
        rows[schema.TRUNCATED].append([truncated])
        rows[schema.SUCCESS].append([info["success"]])
        rows[schema.OBJECT_JOINT_POS].append([info["joint_pos"]])
        rows[schema.OBJECT_JOINT_VEL].append([info["joint_vel"]])
        rows[schema.CASE_PARAMS].append([info["case"][k] for k in case_keys])
        obs = next_obs
    episode = {name: np.asarray(values, dtype=features[name]["dtype"]) for name, values in rows.items()}
    episode[schema.ACTION] = schema.flat_action_column(episode, int(base.action_space["force"].n))
    return episode


# --- workers: one env and one policy each, built once per worker process ----------------------
def _make_worker(env_id: str, env_kwargs: dict, policy_factory) -> tuple:
    env = gym.make(env_id, **env_kwargs)
    return env, policy_factory(env)


def _worker_episode(worker: tuple, seed: int) -> dict[str, np.ndarray]:
    env, policy = worker
    return run_episode(env, policy, seed)


def _one_ahead(executor, workers: int):
    """The look-ahead for where the episodes run: a child process when they would run in this one
    (the local executor with one worker), else a thread that waits for the workers' results."""
    return OneAheadProcess if executor.backend == "local" and workers == 1 else OneAheadThread


def _check_resume_features(root: Path, existing: dict, expected: dict) -> None:
    def norm(fts):
        return {k: (v["dtype"], tuple(v["shape"]), list(v.get("names") or [])) for k, v in fts.items()}

    have, want = norm(existing), norm(expected)
    differing = sorted(k for k in set(have) | set(want) if have.get(k) != want.get(k))
    if differing:
        raise ValueError(
            f"--resume: {root} was written with other features than this env produces "
            f"({differing} differ); resume it with the env it was collected with"
        )


def collect_episodes(
    config: CollectConfig,
    env_kwargs: dict | None = None,
    progress: bool = True,
    policy_factory=None,
    backend: BackendConfig | None = None,
) -> CollectResult:
    """Collect `config.episodes` episodes of `policy_factory(env)` (by default the demonstrator
    `config.rule` and `config.demo_tilt` name; a picklable callable when workers > 1 or on Ray) into
    the LeRobot dataset `config.out`, the episodes run on `backend` (default: local processes).

    Returns normally also when SIGINT/SIGTERM stopped it (`stopped_by`); any other exception is
    raised again as `CollectionFailed` once the episodes already written are finalized."""
    env_kwargs = with_force_deltas(dict(env_kwargs or {}), config.force_deltas)
    env_kwargs = with_task_fields(env_kwargs, object_damping=config.object_damping, velocity_band=config.velocity_band)
    policy_factory = policy_factory or demonstrator_for(config)
    if config.episodes < 1 or config.workers < 1:
        raise ValueError(f"--episodes ({config.episodes}) and --workers ({config.workers}) must be >= 1")
    root = Path(config.out)
    if config.resume and not lerobot_io.is_nonempty_dir(root):
        raise FileNotFoundError(f"--resume: {root} holds no dataset to resume; drop --resume to start a new one")
    resuming = config.resume
    if lerobot_io.is_nonempty_dir(root) and not config.resume:
        raise FileExistsError(
            f"{root} already holds files; pass --resume to append episodes to it, or choose a new --out"
        )

    try:
        env = gym.make(config.env, **env_kwargs)
    except gym.error.Error as err:
        raise ValueError(f"--env {config.env}: {err}") from err
    base = env.unwrapped
    object_name = str(base.object_name)
    task = lerobot_io.task_for(object_name)
    features = schema.lerobot_features(base.n_redundant, tuple(base.case_keys))
    if resuming:
        if journal.has_journal(root):
            env.close()
            raise ValueError(
                f"--resume: the last collection into {root} did not finish (its journal is still there); "
                f"run `swrl-rlpd dataset repair {root}` first, then resume"
            )
        try:
            dataset = lerobot_io.open_dataset(root, config.repo_id or None)
        except Exception as err:  # noqa: BLE001 - lerobot fails in many ways on a damaged dataset
            env.close()
            raise ValueError(
                f"--resume: {root} cannot be opened as a LeRobot dataset ({type(err).__name__}: {err}); "
                f"`swrl-rlpd dataset repair {root}` rebuilds it from what survived, "
                f"`swrl-rlpd dataset validate {root}` lists what is wrong"
            ) from err
        recorded = lerobot_io.read_collection_meta(root).get("object_name")
        if recorded and recorded != object_name:
            env.close()
            raise ValueError(
                f"--resume: {root} holds {recorded} episodes, but --env {config.env} is the {object_name}; "
                "resume it with the env it was collected with"
            )
        _check_resume_features(root, lerobot_io.user_features(dataset.features), features)
        recorded = lerobot_io.read_collection_meta(root).get("controller")
        if recorded and recorded != controller_name(policy_factory):
            env.close()
            raise ValueError(
                f"--resume: {root} was collected by {recorded}, not {controller_name(policy_factory)}; "
                "resume it with the --rule and --demo-tilt it was collected with"
            )
        recorded = schema.recorded_force_rule(lerobot_io.read_collection_meta(root))
        if isinstance(getattr(base, "config", None), EnvConfig) and recorded != schema.force_rule(base.config):
            env.close()
            raise ValueError(
                f"--resume: {root} was recorded with the force rule {recorded}, this env runs "
                f"{schema.force_rule(base.config)}; resume it with the --force-deltas it was collected with"
            )
        if isinstance(getattr(base, "config", None), EnvConfig):
            differ = schema.task_fields_differ(schema.recorded_task_fields(lerobot_io.read_collection_meta(root)),
                                               task_fields_of(base.config))
            if differ:
                env.close()
                raise ValueError(f"--resume: {root} was recorded in another task: {differ}; resume it with the "
                                 "--object-damping / --velocity-band it was collected with")
    else:
        dataset = lerobot_io.create_dataset(root, features, config.repo_id or None)
    journal.write_header(root, features, task)  # before any episode: a repair needs it if info.json tears
    first = dataset.meta.total_episodes
    wanted = max(config.episodes - first, 0)  # with --resume, --episodes is the total
    seeds = [config.seed + first + i for i in range(wanted)]

    written, frames, angles, stopped_by, failure = 0, 0, [], None, None
    bar = tqdm(total=wanted, unit="ep", desc=f"collect {object_name}", disable=not progress)

    def write(episode: dict) -> None:  # called with signals deferred
        nonlocal written, frames
        journal.write_episode(root, first + written, episode, seeds[written])  # survives a kill
        try:
            lerobot_io.write_episode(dataset, episode, task)
        except BaseException:
            lerobot_io.discard_partial_episode(dataset)
            raise
        written += 1
        frames += len(episode[schema.DONE])
        angles.append(float(articulation(object_name, episode[schema.OBJECT_JOINT_POS][-1, 0])))

    episodes = None
    try:
        with (
            open_executor(backend, config.workers) as executor,
            _SignalGuard() as guard,
            # stopped on any exit: the episodes still in flight are dropped
            _one_ahead(executor, config.workers)(
                executor.map(_worker_episode, seeds, setup=_make_worker,
                             setup_args=(config.env, env_kwargs, policy_factory))
            ) as episodes,
        ):
            for episode in episodes:
                with guard.deferred():  # a signal now waits until the episode is on disk
                    write(episode)
                bar.update(1)
                bar.set_postfix({f"mean_{articulation_unit(object_name)}": f"{np.mean(angles):.3g}"})
    except CollectionInterrupted as stop:
        stopped_by = stop.signal_name
        # a signal between the hand-over and the deferred write (the producer already runs the next
        # episode, which a loaded machine lets reach its end first) must not drop a finished episode
        if episodes is not None and episodes.taken > written:
            try:
                with signals_deferred(reraise=False):
                    write(episodes.last_taken)
            except Exception as err:
                failure = err
    except Exception as err:
        failure = err
    finally:
        bar.close()
        with signals_deferred(reraise=False):  # a repeated signal must not cut finalize short
            dataset.finalize()
            env.close()
            total = dataset.meta.total_episodes
            if total == 0:
                shutil.rmtree(root)  # lerobot cannot open a dataset without episodes: leave nothing
            else:
                _record_collection(root, config, base, policy_factory, seeds[:written], env_kwargs, resuming)
                journal.clear(root)  # finalized: every journaled episode is in the dataset now

    result = CollectResult(
        root=root,
        object_name=object_name,
        episodes_written=written,
        total_episodes=total,
        frames_written=frames,
        mean_articulation=float(np.mean(angles)) if angles else float("nan"),
        stopped_by=stopped_by,
    )
    if failure is not None:
        raise CollectionFailed(result, failure) from failure
    return result


def command_line(config: CollectConfig) -> str:
    """The `swrl-rlpd collect` command that reproduces one collection run."""
    return (
        f"swrl-rlpd collect --env {config.env} --episodes {config.episodes} --out {lerobot_io.portable_path(config.out)} "
        f"--seed {config.seed} --workers {config.workers}"
        + (f" --rule {config.rule}" if config.rule != "manual" else "")
        + (f" --force-deltas {config.force_deltas}" if config.force_deltas != "authors" else "")
        + (f" --object-damping {config.object_damping:g}" if config.object_damping is not None else "")
        + (" --velocity-band " + " ".join(f"{v:g}" for v in config.velocity_band) if config.velocity_band else "")
        + (f" --demo-tilt {config.demo_tilt:g}" if config.demo_tilt else "")
        + (" --resume" if config.resume else "")
    )


def _record_collection(root: Path, config: CollectConfig, base, policy_factory, seeds, env_kwargs, resuming) -> None:
    meta = lerobot_io.read_collection_meta(root) if resuming else {}
    meta.update(
        env_id=config.env,
        env_kwargs=recordable_env_kwargs(env_kwargs),
        env_version=swrl_rlpd.__version__,
        object_name=str(base.object_name),
        task=lerobot_io.task_for(str(base.object_name)),
        n_redundant=int(base.n_redundant),
        n_force=int(base.action_space["force"].n),
        case_keys=list(base.case_keys),
        controller=controller_name(policy_factory),
    )
    if isinstance(getattr(base, "config", None), EnvConfig):  # what its force choices did (not for other envs)
        meta["force_rule"] = schema.force_rule(base.config)
    # the command, and what it actually wrote (a stopped run writes fewer episodes than it asked for)
    meta["commands"] = list(meta.get("commands", [])) + [f"{command_line(config)}  # wrote {len(seeds)} episodes"]
    meta["seeds"] = list(meta.get("seeds", [])) + [int(s) for s in seeds]
    lerobot_io.write_collection_meta(root, meta)
