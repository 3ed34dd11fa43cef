"""Executing a planned path in the env: time-parameterise it, track it with the env's controller
while the grasp holds, and measure it with the evaluation's metrics.

The path is timed segment by segment: each takes as long as its slowest coordinate needs, the
object joint moving at the middle of the task's velocity band and the arm joints at a fraction of
the FR3's velocity limits. The controller runs in pure motion mode (every {O} axis selected, no
force) with the env's gains: the TCP reference is the forward kinematics of the planned joints,
with their twist as feed-forward, and the null-space posture pull follows the planned joints, so
the arm's self-motion is the plan's too. Each 100 Hz step gets the env's bookkeeping: the
terminations joint_limit, grasp_lost, diverged and object_limit, R_SK and R_SR from rewards.py.
The env's time limit does not apply: the path runs to its end ("path_end"), as the paper's CBiRRT
door execution took 15-30 s against SwRL's 8 s.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from swrl_rlpd.envs.controller.interface import SimulationDiverged
from swrl_rlpd.envs.rewards import (
    alive_gate,
    collision_penalty,
    joint_limit_reached,
    redundant_reward,
    velocity_reward,
)
from swrl_rlpd.envs.robot import normalise_q
from swrl_rlpd.eval import metrics
from swrl_rlpd.planning.cbirrt import direction_reversals
from swrl_rlpd.planning.constraint import N_ARM, HeldGrasp

# FR3 joint velocity limits, rad/s (FR3_FACTS 2.1)
QD_MAX = np.array([2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26])


@dataclass
class ExecutionConfig:
    arm_speed_fraction: float = 0.25  # of QD_MAX
    nullspace_kp: float = 40.0  # N m/rad toward the planned joints, in the task's null space
    nullspace_kd: float = 5.0  # N m s/rad


def time_parameterise(path: np.ndarray, object_speed: float, arm_speed: np.ndarray) -> np.ndarray:
    """Times (s) at the path's states, starting at 0."""
    steps = np.abs(np.diff(path, axis=0))
    durations = np.maximum(steps[:, N_ARM] / object_speed, (steps[:, :N_ARM] / arm_speed).max(axis=1))
    return np.concatenate([[0.0], np.cumsum(durations)])


def execute(env, held: HeldGrasp, path: np.ndarray, config: ExecutionConfig, reversal_threshold: float) -> tuple[dict, dict]:
    """Track `path` from the env's state after reset; (metrics, traces) as `eval.evaluate`
    reports them, plus the executed object joint's direction reversals."""
    base = env.unwrapped
    cfg, ctrl, data = base.config, base.controller, base.data
    band = base.velocity_band
    times = time_parameterise(path, 0.5 * (band[0] + band[1]), config.arm_speed_fraction * QD_MAX)
    n_steps = max(1, int(np.ceil(times[-1] / base.dt)))
    joint_qpos, joint_dof = base.scene.joint_qpos, base.scene.joint_dof
    stop = held.object_range[1] if held.object_range is not None else np.inf
    ctrl.set_selection(np.ones(6))
    rot_o = held.frame_rot.T
    quat = np.zeros(4)
    joint_pos, manipulability = [float(data.qpos[joint_qpos])], [ctrl.manipulability]
    return_sk = return_sr = 0.0
    no_grasp, termination = 0, ""
    for step in range(1, n_steps + 1):
        t = min(step * base.dt, times[-1])
        k = min(int(np.searchsorted(times, t, side="right")) - 1, len(times) - 2)
        span = times[k + 1] - times[k]
        x = path[k] + (path[k + 1] - path[k]) * ((t - times[k]) / span if span > 0 else 1.0)
        qdot = (path[k + 1, :N_ARM] - path[k, :N_ARM]) / span if span > 0 else np.zeros(N_ARM)
        twist = held.tcp_twist(x, qdot)
        pos_w, rot_w = held.tcp_world(x)
        mujoco.mju_mat2Quat(quat, (rot_o @ rot_w).reshape(9))
        ctrl.set_nullspace(config.nullspace_kp, config.nullspace_kd, x[:N_ARM])
        ctrl.set_target(rot_o @ (pos_w - held.frame_pos), quat, np.concatenate([rot_o @ twist[:3], rot_o @ twist[3:]]),
                        np.zeros(6), cfg.policy_ticks)
        try:
            ctrl.step(cfg.policy_ticks)
        except SimulationDiverged:
            termination = "diverged"
        reward_sk = reward_sr = cfg.terminal_reward
        if not termination:
            n_contacts, forces = ctrl.contact_report()
            no_grasp = 0 if n_contacts >= cfg.min_finger_contacts else no_grasp + 1
            q_norm = normalise_q(data.qpos[base.robot.arm_qpos]).astype(np.float32).tolist()
            if joint_limit_reached(q_norm, cfg.joint_limit_threshold):
                termination = "joint_limit"
            elif no_grasp >= cfg.grasp_lost_steps:
                termination = "grasp_lost"
            else:  # as the env: the failure steps above get the terminal reward, the rest the step's
                velocity = float(data.qvel[joint_dof])
                reward_sk = velocity_reward(velocity, band)
                reward_sr = redundant_reward(0.0, collision_penalty(forces), cfg.k1, cfg.k2,
                                             alive_gate(velocity, band, cfg.sr_alive))
                if data.qpos[joint_qpos] >= stop:
                    termination = "object_limit"
        return_sk += reward_sk
        return_sr += reward_sr
        joint_pos.append(float(data.qpos[joint_qpos]))
        manipulability.append(ctrl.manipulability)
        if termination:
            break
    result = metrics.episode_metrics(
        joint_pos, manipulability, termination=termination or "path_end", policy_dt=float(base.dt),
        prismatic=base.decl.joint_type == "slide", return_sk=return_sk, return_sr=return_sr,
    )
    result["executed_reversals"] = direction_reversals(joint_pos, reversal_threshold)
    traces = {"joint_pos": joint_pos, "manipulability": [float(v) for v in manipulability]}
    return result, traces
