"""Rewards and terminations of the SwRL envs (paper section on rewards).

R_SK = 1 when the object's joint velocity (the true one, from the simulator) lies inside the
desired band, else 0.
R_SR = 1 - k1 ||delta xddot_R||_1 - k2 sum_c log(1 + c_F): the paper prints log(-c_F), which is
undefined for a force magnitude; we read it as a penalty that grows with every collision's
normal force c_F (N) and vanishes without collisions. Collisions are contacts that involve a robot
geom and are not the grasp: robot vs world/object/robot, except finger geoms touching the object.
A failure termination (joint-limit boundary, grasp lost, divergence) gives both policies the
terminal reward instead; the time limit is a truncation, not a failure. Reaching the object's own
end stop in the opening direction ("object_limit") ends the episode as a success: terminated (the
object cannot move further, so there is nothing to bootstrap) with the ordinary step rewards.

R_SR pays the S_R policy for keeping the task going ("maintaining the task for as long as
possible", the paper). `EnvConfig.sr_alive` says when it is paid:
- "always" (the paper's formula): every step, so a stalled object (the force cut near a joint
  limit, nothing turns) earns the S_R policy as much as a turning one, with no risk of a failure
  termination;
- "progress" (a named setting): R_SR is multiplied by a gate that is 1 on steps where the object
  moves in its opening direction at least PROGRESS_FRACTION of the velocity band's lower edge and
  0 otherwise, so a stall earns nothing. The gate multiplies the whole reward rather than only its
  constant: with exploration noise the penalties alone are about -0.4 per step, and a stall paid
  that makes a failure termination the better deal (docs/design_notes.md).
"""

from __future__ import annotations

import functools

import numpy as np

from swrl_rlpd.envs.controller.interface import (
    CONTACT_COUNTED,
    CONTACT_FORCES,
    CONTACT_IGNORED,
)

TERMINATIONS = ("", "joint_limit", "grasp_lost", "diverged", "object_limit", "time_limit")


def velocity_reward(velocity: float, band: tuple[float, float]) -> float:
    return 1.0 if band[0] <= velocity <= band[1] else 0.0


SR_ALIVE_MODES = ("always", "progress")
PROGRESS_FRACTION = 0.5


def alive_gate(velocity: float, band: tuple[float, float], mode: str) -> float:
    """R_SR's factor for a step that ended with the object at `velocity` (see the module doc)."""
    if mode == "always":
        return 1.0
    if mode == "progress":
        return 1.0 if velocity >= PROGRESS_FRACTION * band[0] else 0.0
    raise ValueError(f"sr_alive must be one of {', '.join(SR_ALIVE_MODES)}, got {mode!r}")


def redundant_reward(action_change_l1: float, collision_penalty: float, k1: float, k2: float, gate: float = 1.0) -> float:
    return gate * (1.0 - k1 * action_change_l1 - k2 * collision_penalty)


def relabel_alive(reward_sr, reward_sk, velocity, band: tuple[float, float], mode: str, terminal_reward: float):
    """R_SR of recorded steps (recorded with "always") under another `mode`, from the object
    velocity after each step; failure steps (R_SK == the terminal reward) keep it. Works on numpy
    arrays and torch tensors alike."""
    if mode == "always":
        return reward_sr
    if mode != "progress":
        alive_gate(0.0, band, mode)  # raises the named error
    moving = velocity >= PROGRESS_FRACTION * band[0]
    failed = reward_sk == terminal_reward
    return reward_sr * (moving | failed)


def contact_classes(robot_geom: np.ndarray, finger_geom: np.ndarray, object_geom: np.ndarray) -> np.ndarray:
    """The controller's per-geom-pair contact classes (see `set_contact_classes`): finger-object
    contacts are the grasp and are counted; the other contacts with a robot geom are collisions,
    whose normal forces are reported."""
    grasp = np.outer(finger_geom, object_geom) | np.outer(object_geom, finger_geom)
    collision = (robot_geom[:, None] | robot_geom[None, :]) & ~grasp
    return np.where(grasp, CONTACT_COUNTED, np.where(collision, CONTACT_FORCES, CONTACT_IGNORED)).astype(np.int8)


def collision_penalty(forces: list[float]) -> float:
    """sum over collisions of log(1 + |c_F|), from the normal forces the controller reports (read
    from efc_force, which holds the normal force for elliptic friction cones, the scene's setting)."""
    return float(np.log1p(np.abs(np.asarray(forces))).sum()) if forces else 0.0


def joint_limit_reached(q_norm: list[float], threshold: float) -> bool:
    """Any normalised joint position beyond the threshold. q_norm holds the observation's float32
    values, so the threshold is compared as float32 too (as numpy compares a float32 array)."""
    limit = _as_float32(threshold)
    return max(q_norm) > limit or min(q_norm) < -limit  # max |q| > limit, without a generator


@functools.lru_cache(maxsize=8)
def _as_float32(value: float) -> float:
    return float(np.float32(value))
