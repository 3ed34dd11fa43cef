"""The SwRL Gymnasium env: the FR3 articulates one object under the hybrid force/motion controller.

reset(): draw (or take) a case, build the scene, place the arm at the pre-grasp pose (IK), move in
along the approach direction with the controller in pure motion mode, close the gripper (a contact
grasp, nothing welded), then switch to the hybrid selection of the object's decomposition.
step(action): one 100 Hz policy step = 10 controller ticks. The S_K action changes the force
magnitude F <- min(F_max, max(0, F + dF * force_scale)), applied along the joint's direction of
motion; the S_R action is an acceleration in S_R (scaled, integrated by the planner on top of the
geometric reference), or with `EnvConfig.sr_action = "target"` a pose target that the planner's PD
loop turns into that acceleration. Observation, reward and info as ARCHITECTURE.md "Env".
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np

from swrl_rlpd.envs import observation as obs_layout
from swrl_rlpd.envs.cases import default_case, make_case, sample_case
from swrl_rlpd.envs.controller.interface import (
    STATE_SIZE,
    ControllerConfig,
    SimulationDiverged,
)
from swrl_rlpd.envs.grasp import choose_grasp, solve_ik, usable_start
from swrl_rlpd.envs.objects import get_object
from swrl_rlpd.envs.planner import GeometricPlanner
from swrl_rlpd.envs.rewards import (
    SR_ALIVE_MODES,
    alive_gate,
    collision_penalty,
    contact_classes,
    joint_limit_reached,
    redundant_reward,
    velocity_reward,
)
from swrl_rlpd.envs.robot import (
    GRIPPER_MAX,
    Q_MAX,
    Q_MIN,
    TAU_MAX,
    RobotIndices,
    physics_timestep,
)
from swrl_rlpd.envs.scene import CAMERA, build_scene
from swrl_rlpd.envs.subspaces import decompose

MAX_DRAWS = 20
# The frame as (raw - offset) * scale, clipped, from the controller's read_state (+ the velocity
# estimate): normalise_q on q, / TAU_MAX on the torque, the TCP pose as it is. A zero offset and a
# unit scale change no bits, so every slot gets exactly the arithmetic it would get on its own.
_FRAME_OFFSET = np.concatenate([0.5 * (Q_MIN + Q_MAX), np.zeros(obs_layout.FRAME_SIZE - 7)])
_FRAME_SCALE = np.concatenate([2.0 / (Q_MAX - Q_MIN), 1.0 / TAU_MAX, np.ones(obs_layout.FRAME_SIZE - 14)])
_FRAME_LOW, _FRAME_HIGH = obs_layout.FRAME_LOW.astype(np.float64), obs_layout.FRAME_HIGH.astype(np.float64)
assert STATE_SIZE == obs_layout.JOINT_VEL_ESTIMATE.start  # read_state fills every frame slot but the last


# The S_K delta-F choices: the paper prints (0.1, 0, -0.1, 1); the authors' code uses -1, the large
# decrease near joint limits, and so does the env by default. The paper's set is a named setting
# (`collect --force-deltas paper`, preset `cpu-dagger-nocut-mid-target-sr4hz-paperforce`).
FORCE_DELTA_SETS = {"authors": (0.1, 0.0, -0.1, -1.0), "paper": (0.1, 0.0, -0.1, 1.0)}


@dataclass
class EnvConfig:
    force_deltas: tuple[float, ...] = FORCE_DELTA_SETS["authors"]  # S_K action: the delta-F choices
    force_scale: float = 5.0  # newtons per unit of delta F, applied once per policy step
    initial_force: float = 0.0  # N at the start of the articulation phase
    max_force: float = 150.0  # N; about what the 70 N-per-finger grasp can hold by friction
    # Append the applied force (F / max_force) and the last S_K action (one-hot) to every frame
    # (observation.py), a named task setting: the paper's frame has neither, and one force step
    # moves its scaled torques by at most 0.006 (docs/objects.md "Observation").
    observe_force: bool = False
    # S_R action: accelerations in [-1, 1] times these scales, integrated by the planner. The
    # authors use 10 rad/s^2; at that scale the exploration noise, integrated twice, loses the grasp
    # in most episodes (docs/design_notes.md), so 1 rad/s^2 (0.1 m/s^2, the same at 10 cm).
    rot_accel_scale: float = 1.0  # rad/s^2
    trans_accel_scale: float = 0.1  # m/s^2
    max_rot_offset: float = 0.6  # rad, clamp on the accumulated S_R rotation
    max_trans_offset: float = 0.1  # m, clamp on the accumulated S_R translation
    max_rot_rate: float = 1.5  # rad/s
    max_trans_rate: float = 0.25  # m/s
    # What the S_R action means: "acceleration" (the paper) or "target", the S_R pose as a fraction of
    # the offset clamp, reached by the planner's PD loop (a named task variant: a held action is a held
    # tilt, so exploring and valuing a posture need not pass through a double integration). Either way
    # R_SR's k1 term is on the change of the applied acceleration, and an action of 0 from the grasp
    # pose holds it, so the Manual demonstrations are the same episodes in both.
    sr_action: str = "acceleration"
    # motion gains on the Lambda-weighted error: the authors' Kp 400, Kd 40, which every shipped
    # result ran with (ControllerConfig's stiffer default is the stand-alone controller's)
    kp: float = 400.0
    kd: float = 40.0
    # Joint-space posture pull toward the middle of the joint ranges, applied only in the null space
    # of the task (so it never fights the S_K force or the S_G/S_R motion): it keeps the 7th DoF
    # from drifting toward a joint limit. Every method, Manual included, runs with it; the authors'
    # code has none (0, 0 turns it off).
    posture_kp: float = 5.0
    posture_kd: float = 1.0
    policy_ticks: int = 10  # 1 kHz ticks per policy step
    # rewards and terminations
    k1: float = 1.0
    k2: float = 0.1
    sr_alive: str = "always"  # when R_SR is paid: "always" (paper) or "progress" (rewards.py)
    terminal_reward: float = -100.0
    joint_limit_threshold: float = 0.98  # normalised |q| that ends the episode
    near_limit_threshold: float = 0.92  # normalised |q| where the Manual rule backs off
    min_finger_contacts: int = 3  # fewer finger-object contacts than this = not grasped
    grasp_lost_steps: int = 5  # policy steps without a grasp before "grasp_lost"
    # rad or m below the object joint's upper (opening) limit that counts as the task done
    object_limit_tolerance: float = 0.01
    time_limit: float | None = None  # seconds of articulation; None: the object's default
    # The object joint's viscous damping in every episode (N m s on a hinge, N s/m on a slide),
    # instead of the case's; None keeps the case's. A named task setting for the door: at the authors'
    # 1 N m s one 0.5 N force step moves the door's speed by more than its 0.1-0.15 rad/s band, and
    # the Manual rule holds the band in 13 % of its steps; with a door closer's 50 N m s, in 64 %
    # (docs/objects.md "Door damping").
    object_damping: float | None = None
    # R_SK's band (low, high) in rad/s or m/s, which the Manual rule also targets, instead of the
    # object's (the paper's); None keeps it. A named task setting for the drawer: at the paper's
    # 0.4-0.5 m/s its 0.46 m travel takes about a second, so the rule's ramp and overshoot are most of
    # the episode and it is in the band in 7 % of its steps; at 0.05-0.1 m/s (with 40 N s/m damping)
    # the band fills the 5.2 s episode and the rule is in it in 73 % (docs/objects.md "Drawer band").
    velocity_band: tuple[float, float] | None = None
    # reset
    randomise: bool = True  # draw a case per episode; False: the object's default case
    pregrasp_distance: float = 0.06  # m back from the grasp along the approach direction
    approach_ticks: int = 250
    settle_ticks: int = 50
    close_ticks: int = 200
    controller: str = "cpp"  # "cpp" (HybridController) or "numpy" (NumpyHybridController)
    render_width: int = 480
    render_height: int = 360


def env_config_from(value: "EnvConfig | dict | None") -> EnvConfig:
    """An EnvConfig from itself, None (the defaults) or a mapping of fields (as `changed_fields` and a
    dataset's metadata write them), so that `gym.make(env_id, **recorded_env_kwargs)` rebuilds the env."""
    if value is None:
        return EnvConfig()
    if isinstance(value, EnvConfig):
        return value
    known = {f.name for f in dataclasses.fields(EnvConfig)}
    unknown = sorted(set(value) - known)
    if unknown:
        raise ValueError(f"config: unknown EnvConfig fields {unknown}; valid fields: {sorted(known)}")
    return EnvConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in value.items()})


def changed_fields(config: EnvConfig) -> dict:
    """The fields of `config` that differ from the defaults, as JSON values (`env_config_from` reads them)."""
    default, out = EnvConfig(), {}
    for f in dataclasses.fields(EnvConfig):
        value = getattr(config, f.name)
        if value != getattr(default, f.name):
            out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def with_force_deltas(env_kwargs: dict, name: str) -> dict:
    """`env_kwargs` whose EnvConfig runs the named delta-F set (`--force-deltas` of collect and eval);
    the default set leaves them as given."""
    if name not in FORCE_DELTA_SETS:
        raise ValueError(f"--force-deltas must be one of {', '.join(FORCE_DELTA_SETS)}, got {name!r}")
    if name == "authors":
        return env_kwargs
    return {**env_kwargs, "config": dataclasses.replace(env_config_from(env_kwargs.get("config")),
                                                        force_deltas=FORCE_DELTA_SETS[name])}


# EnvConfig fields that change the task itself (the object's physics, the reward's band), not how a
# policy acts: offline data, a resumed collection and Manual, the reference of every RMP, must share
# them with the run (`--object-damping`, `--velocity-band` of collect, train swrl, eval and compare)
TASK_FIELDS = ("object_damping", "velocity_band")


def task_fields_of(config: EnvConfig) -> dict:
    return {name: getattr(config, name) for name in TASK_FIELDS}


def with_task_fields(env_kwargs: dict, **fields) -> dict:
    """`env_kwargs` whose EnvConfig runs the given task fields (TASK_FIELDS); None values, and no
    values at all, leave them as given."""
    unknown = sorted(set(fields) - set(TASK_FIELDS))
    if unknown:
        raise ValueError(f"not task fields: {unknown}; task fields: {', '.join(TASK_FIELDS)}")
    given = {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items() if v is not None}
    if not given:
        return env_kwargs
    return {**env_kwargs, "config": dataclasses.replace(env_config_from(env_kwargs.get("config")), **given)}


def check_velocity_band(band, flag: str = "EnvConfig.velocity_band") -> None:
    """Refuse a band that is not two finite speeds 0 <= low < high."""
    if band is None:
        return
    values = tuple(band)
    if len(values) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values) \
            or not 0 <= values[0] < values[1]:
        raise ValueError(f"{flag} must be two speeds LOW HIGH with 0 <= LOW < HIGH (rad/s or m/s; the drawer's "
                         f"task setting is 0.05 0.1), got {band!r}")


def _controller_class(name: str):
    if name == "cpp":
        from swrl_rlpd.envs.controller import HybridController

        return HybridController
    if name == "numpy":
        from swrl_rlpd.envs.controller.numpy_twin import NumpyHybridController

        return NumpyHybridController
    raise ValueError(f"EnvConfig.controller must be 'cpp' or 'numpy', got {name!r}")


SR_ACTIONS = ("acceleration", "target")


class ArticulatedEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, object_name: str, render_mode: str | None = None, config: EnvConfig | dict | None = None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.config = config = env_config_from(config)
        if len(config.force_deltas) < 1 or config.policy_ticks < 1:
            raise ValueError("EnvConfig needs at least one force delta and policy_ticks >= 1")
        if config.sr_alive not in SR_ALIVE_MODES:
            raise ValueError(f"EnvConfig.sr_alive must be one of {', '.join(SR_ALIVE_MODES)}, got {config.sr_alive!r}")
        if config.sr_action not in SR_ACTIONS:
            raise ValueError(f"EnvConfig.sr_action must be one of {', '.join(SR_ACTIONS)}, got {config.sr_action!r}")
        if config.object_damping is not None and not (math.isfinite(config.object_damping) and config.object_damping >= 0):
            raise ValueError(f"EnvConfig.object_damping must be None or a finite damping >= 0, got {config.object_damping!r}")
        check_velocity_band(config.velocity_band)
        self._sr_targets = config.sr_action == "target"
        self._controller_cls = _controller_class(config.controller)
        self.decl = get_object(object_name)
        self.object_name = self.decl.name
        self.render_mode = render_mode
        self.velocity_band = (self.decl.velocity_band if config.velocity_band is None
                              else tuple(float(v) for v in config.velocity_band))
        self.case_keys = self.decl.case_keys
        self.force_deltas = tuple(float(d) for d in config.force_deltas)
        self.near_limit_threshold = config.near_limit_threshold
        self.time_limit = self.decl.time_limit if config.time_limit is None else float(config.time_limit)
        # the split depends only on the joint type and the handle directions, not on the case
        self.subspaces = decompose(self.decl.joint_type, self.decl.handle(default_case(self.decl)))
        self.n_redundant = self.subspaces.n_redundant
        self.dt = config.policy_ticks * physics_timestep()
        self.max_steps = int(round(self.time_limit / self.dt))
        self._observe_force = bool(config.observe_force)
        frame_low, frame_high = obs_layout.frame_bounds(self._observe_force, len(self.force_deltas))
        self.observation_space = gym.spaces.Box(
            low=np.tile(frame_low, (obs_layout.HISTORY, 1)),
            high=np.tile(frame_high, (obs_layout.HISTORY, 1)),
            dtype=np.float32,
        )
        self.action_space = gym.spaces.Dict(
            {
                "force": gym.spaces.Discrete(len(self.force_deltas)),
                "redundant": gym.spaces.Box(-1.0, 1.0, (self.n_redundant,), dtype=np.float32),
            }
        )
        self._selection = self.subspaces.selection
        self._zero6 = np.zeros(6)
        self._raw = np.zeros(obs_layout.FRAME_SIZE)  # read_state's values, then the velocity estimate
        self._state = self._raw[:STATE_SIZE]
        self._tcp = self._raw[obs_layout.TCP_POS]  # the TCP position in {O} of the last read
        self._scaled = np.zeros(len(frame_low))
        self._scaled_base = self._scaled[: obs_layout.FRAME_SIZE]  # a view: the paper's 27 values
        self._renderer = None
        self._renderer_model = None
        self.model = self.data = self.controller = None
        self._done = True

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        unknown = sorted(set(options) - {"case"})
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; the only option is 'case' (a dict of {list(self.case_keys)})")
        if "case" in options:
            self._set_up(make_case(self.decl, options["case"]))
        elif self.config.randomise:
            # a drawn case whose start is unusable (the grasp missed, or the arm starts near a joint
            # limit) is drawn again; an explicit case is always used as given
            for _ in range(MAX_DRAWS):
                if self._set_up(sample_case(self.decl, self.np_random)):
                    break
        else:
            self._set_up(default_case(self.decl))
        return self._obs.copy(), self._info(0.0, 0.0, "", False)

    def _set_up(self, case: dict) -> bool:
        """Build, grasp and start the articulation phase; True if the start is usable."""
        if self.config.object_damping is not None:
            case = {**case, "damping": float(self.config.object_damping)}
        self.case = case
        self._build(case)
        self._grasp(case)
        self._start_articulation()
        return usable_start(
            self.n_finger_contacts, self._obs[-1, obs_layout.Q_NORM], self.config.min_finger_contacts,
            self.near_limit_threshold,
        )

    def _build(self, case: dict) -> None:
        scene = build_scene(self.decl, case)
        self.scene, self.model = scene, scene.model
        self.data = mujoco.MjData(self.model)
        self.robot = RobotIndices.from_model(self.model)
        self._qpos, self._qvel = self.data.qpos, self.data.qvel  # views, made once per scene
        mujoco.mj_forward(self.model, self.data)
        self.frame_pos = self.data.xpos[scene.frame_body].copy()
        self.frame_rot = self.data.xmat[scene.frame_body].reshape(3, 3).copy()
        # the object's own end stop in the opening direction (+); an unlimited joint has none
        joint = self.model.dof_jntid[scene.joint_dof]
        limited = bool(self.model.jnt_limited[joint])
        self._object_stop = float(self.model.jnt_range[joint, 1]) - self.config.object_limit_tolerance if limited else math.inf

    def _grasp(self, case: dict) -> None:
        m, d, cfg = self.model, self.data, self.config
        handle = self.decl.handle(case)
        rot, q_grasp = choose_grasp(
            m, d, self.robot, self.frame_pos, self.frame_rot, self.decl.joint_type, handle, self.decl.path_probe
        )
        grasp_pos = np.asarray(handle.position, dtype=float)
        pre_pos = grasp_pos - cfg.pregrasp_distance * np.asarray(handle.approach, dtype=float)
        q_pre, _ = solve_ik(m, d, self.robot, self.frame_pos + self.frame_rot @ pre_pos, self.frame_rot @ rot, q_grasp)
        d.qpos[:] = m.qpos0
        d.qpos[self.robot.arm_qpos] = q_pre
        d.qpos[self.robot.finger_qpos] = GRIPPER_MAX
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        grasp_quat = np.zeros(4)
        mujoco.mju_mat2Quat(grasp_quat, rot.reshape(9))
        self.controller = ctrl = self._controller_cls(
            m, d, ControllerConfig(kp=(cfg.kp,) * 6, kd=(cfg.kd,) * 6, nullspace_kp=cfg.posture_kp, nullspace_kd=cfg.posture_kd)
        )
        ctrl.set_contact_classes(contact_classes(self.scene.robot_geom, self.scene.finger_geom, self.scene.object_geom))
        ctrl.set_object_frame(self.frame_pos, self.frame_rot)
        ctrl.set_selection(np.ones(6))
        ctrl.set_gripper(GRIPPER_MAX)
        ctrl.reset_reference()
        ctrl.set_target(grasp_pos, grasp_quat, self._zero6, self._zero6, cfg.approach_ticks)
        ctrl.step(cfg.approach_ticks + cfg.settle_ticks)
        ctrl.set_gripper(self.decl.grip_close)
        ctrl.step(cfg.close_ticks)
        self.planner = GeometricPlanner(
            self.decl.joint_type, self.subspaces, grasp_pos, grasp_quat, self.dt,
            cfg.rot_accel_scale, cfg.trans_accel_scale, cfg.max_rot_offset, cfg.max_trans_offset,
            cfg.max_rot_rate, cfg.max_trans_rate,
        )

    def _start_articulation(self) -> None:
        self.controller.set_selection(self._selection)
        self.force = float(self.config.initial_force)
        self._last_force_index = -1  # no S_K action yet in this articulation phase
        self._prev_redundant = [0.0] * self.n_redundant
        self._steps = 0
        self._no_grasp_steps = 0
        self._done = False
        self.controller.read_state(self._state)
        self._prev_tcp_coord = self._tcp_coordinate()
        self._vel_estimate = 0.0
        self.n_finger_contacts, _ = self.controller.contact_report()
        self._obs = np.tile(self._frame().astype(np.float32), (obs_layout.HISTORY, 1))
        self._newest = self._obs[-1]

    # ------------------------------------------------------------------ step
    def step(self, action):
        if self._done:
            raise RuntimeError("the episode is over (or never started): call reset() before step()")
        force_index, redundant = self._check_action(action)
        cfg, planner, ctrl = self.config, self.planner, self.controller
        self.force = obs_layout.apply_force_delta(self.force, self.force_deltas[force_index], cfg.force_scale, cfg.max_force)
        self._last_force_index = force_index
        if self._sr_targets:
            redundant = planner.accel_toward(planner.targets_from_action(redundant))
        planner.integrate(redundant)
        q = self._qpos.item(self.scene.joint_qpos)
        qdot = self._qvel.item(self.scene.joint_dof)
        # aim at where the handle will be at the end of this step
        planner.reference(q + qdot * self.dt, qdot)
        # the state has not changed since the last read, so its TCP position is the current one
        planner.force(self._tcp, self.force)
        self._steps += 1
        termination = ""
        try:
            ctrl.step_to(planner.target, cfg.policy_ticks)  # = set_target(pos, quat, vel, wrench) + step
        except SimulationDiverged:
            termination = "diverged"
        if termination:
            reward_sk = reward_sr = cfg.terminal_reward
        else:
            ctrl.read_state(self._state)
            coord = self._tcp_coordinate()
            delta = coord - self._prev_tcp_coord
            if planner.revolute:
                delta = (delta + math.pi) % (2 * math.pi) - math.pi
            self._vel_estimate = delta / self.dt
            self._prev_tcp_coord = coord
            frame = self._frame()
            self._obs[:-1] = self._obs[1:]
            self._newest[:] = frame
            self.n_finger_contacts, forces = ctrl.contact_report()
            self._no_grasp_steps = 0 if self.n_finger_contacts >= cfg.min_finger_contacts else self._no_grasp_steps + 1
            vel_true = self._qvel.item(self.scene.joint_dof)
            change = 0.0
            for new, old in zip(redundant, self._prev_redundant):
                change += abs(new - old)
            reward_sk = velocity_reward(vel_true, self.velocity_band)
            gate = alive_gate(vel_true, self.velocity_band, cfg.sr_alive)
            reward_sr = redundant_reward(change, collision_penalty(forces), cfg.k1, cfg.k2, gate)
            if joint_limit_reached(self._newest[obs_layout.Q_NORM].tolist(), cfg.joint_limit_threshold):
                termination = "joint_limit"
            elif self._no_grasp_steps >= cfg.grasp_lost_steps:
                termination = "grasp_lost"
            if termination:
                reward_sk = reward_sr = cfg.terminal_reward
            elif self._qpos.item(self.scene.joint_qpos) >= self._object_stop:
                termination = "object_limit"  # opened all the way: a success, a true terminal state
        self._prev_redundant = redundant
        terminated = bool(termination)
        truncated = not terminated and self._steps >= self.max_steps
        if truncated:
            termination = "time_limit"
        self._done = terminated or truncated
        info = self._info(reward_sk, reward_sr, termination, truncated or termination == "object_limit")
        return self._obs.copy(), reward_sk + reward_sr, terminated, truncated, info

    def _check_action(self, action) -> tuple[int, list[float]]:
        if not isinstance(action, dict) or len(action) != 2 or "force" not in action or "redundant" not in action:
            got = sorted(action) if isinstance(action, dict) else type(action).__name__
            raise ValueError(f"action must be a dict with keys ['force', 'redundant'], got {got}")
        force = action["force"]
        if isinstance(force, (int, np.integer)) and not isinstance(force, bool):
            index = int(force)
        else:
            arr = np.asarray(force)
            if arr.size != 1 or not np.issubdtype(arr.dtype, np.integer):
                raise ValueError(f"action['force'] must be one integer index, got {force!r}")
            index = int(arr.reshape(()))
        if not 0 <= index < len(self.force_deltas):
            raise ValueError(f"action['force'] = {index} is out of range: choose 0..{len(self.force_deltas) - 1}")
        redundant = action["redundant"]
        if type(redundant) is not np.ndarray or redundant.dtype.kind != "f":
            redundant = np.asarray(redundant, dtype=np.float64)
        if redundant.shape != (self.n_redundant,):
            raise ValueError(f"action['redundant'] must have shape ({self.n_redundant},), got {redundant.shape}")
        values = redundant.tolist()  # n_R <= 3 Python floats (exact for float32 too) beat numpy
        for value in values:
            # NaN fails both comparisons, so one test covers "finite" and "in [-1, 1]"
            if not -1.0 - 1e-6 <= value <= 1.0 + 1e-6:
                problem = "finite" if not all(map(math.isfinite, values)) else "in [-1, 1]"
                raise ValueError(f"action['redundant'] must be {problem}, got {values}")
        return index, values

    def redundant_action_toward(self, pose) -> np.ndarray:
        """The S_R action that drives the offsets to `pose` (rad or m per S_R component) under this
        env's `sr_action`: the PD loop's acceleration now, or the pose itself as a target."""
        planner = self.planner
        if self._sr_targets:
            action = [p / c if c > 0 else 0.0 for p, c in zip(pose, planner.offset_limits)]
        else:
            action = planner.accel_toward(pose)
        return np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)

    # ------------------------------------------------------------------ observation / info
    def _tcp_coordinate(self) -> float:
        """The object joint coordinate read off the last TCP position: its angle about {O} z
        (revolute) or its position along {O} z (prismatic)."""
        tcp = self._tcp
        if self.planner.revolute:
            return math.atan2(tcp.item(1), tcp.item(0))
        return tcp.item(2)

    def _frame(self) -> np.ndarray:
        """The observation frame (observation.py layout) from the last read_state, in float64 (the
        window's float32 assignment rounds it, as the layout's clip bounds are float32 values)."""
        raw, scaled = self._raw, self._scaled_base
        raw[obs_layout.JOINT_VEL_ESTIMATE.start] = self._vel_estimate
        np.subtract(raw, _FRAME_OFFSET, out=scaled)
        np.multiply(scaled, _FRAME_SCALE, out=scaled)
        np.minimum(scaled, _FRAME_HIGH, out=scaled)
        np.maximum(scaled, _FRAME_LOW, out=scaled)
        if self._observe_force:
            slots = self._scaled[obs_layout.APPLIED_FORCE :]
            slots[:] = 0.0
            slots[0] = self.force / self.config.max_force
            if self._last_force_index >= 0:
                slots[1 + self._last_force_index] = 1.0
        return self._scaled

    def _info(self, reward_sk: float, reward_sr: float, termination: str, success: bool) -> dict:
        # numbers as numpy scalars: readers such as TorchRL's default_info_dict_reader need a dtype
        # (np.float64 is also a float, so arithmetic and json see the same values)
        return {
            "reward_sk": np.float64(reward_sk),
            "reward_sr": np.float64(reward_sr),
            "joint_pos": np.float64(self._qpos.item(self.scene.joint_qpos)),
            "joint_vel": np.float64(self._qvel.item(self.scene.joint_dof)),
            "joint_vel_estimate": np.float64(self._vel_estimate),
            "grasped": np.bool_(self.n_finger_contacts >= self.config.min_finger_contacts),
            "n_finger_contacts": np.int64(self.n_finger_contacts),
            "manipulability": np.float64(self.controller.manipulability),
            "force": np.float64(self.force),
            "termination": termination,
            "success": np.bool_(success),
            "case": dict(self.case),
        }

    # ------------------------------------------------------------------ render
    def render(self):
        if self.render_mode is None:
            return None
        if self.model is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None or self._renderer_model is not self.model:
            if self._renderer is not None:
                self._renderer.close()
            try:
                self._renderer = mujoco.Renderer(self.model, self.config.render_height, self.config.render_width)
            except Exception as err:
                raise RuntimeError(
                    f"rendering needs an OpenGL backend ({err}); set MUJOCO_GL=egl (GPU) or "
                    "MUJOCO_GL=osmesa (CPU, needs libOSMesa) before importing mujoco, or use render_mode=None"
                ) from err
            self._renderer_model = self.model
        self._renderer.update_scene(self.data, camera=CAMERA)
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
