"""Rewards and terminations of the SwRL envs (paper section on rewards).

R_SK = 1 when the object's joint velocity (the true one, from the simulator) lies inside the
desired band, else 0.
R_SR = 1 - k1 ||delta xddot_R||_1 - k2 sum_c log(1 + c_F): the paper prints log(-c_F), which is
undefined for a force magnitude; we read it as a penalty that grows with every collision's
normal force c_F (N) and vanishes without collisions. Collisions are contacts that involve a robot
geom and are not the grasp: robot vs world/object/robot, except finger geoms touching the object.
A failure termination (joint-limit boundary, grasp lost, divergence) gives both policies the
terminal reward instead; the time limit is a truncation, not a failure.
"""

from __future__ import annotations

import mujoco
import numpy as np

TERMINATIONS = ("", "joint_limit", "grasp_lost", "diverged", "time_limit")


def velocity_reward(velocity: float, band: tuple[float, float]) -> float:
    return 1.0 if band[0] <= velocity <= band[1] else 0.0


def redundant_reward(action_change_l1: float, collision_penalty: float, k1: float, k2: float) -> float:
    return 1.0 - k1 * action_change_l1 - k2 * collision_penalty


class ContactMonitor:
    """Counts finger-object contacts and sums the collision penalty from `data.contact`.

    Reads the normal force straight from `efc_force`, which holds it for elliptic friction cones
    (the scene's setting)."""

    OTHER, GRASP, COLLISION = 0, 1, 2

    def __init__(self, robot_geom: np.ndarray, finger_geom: np.ndarray, object_geom: np.ndarray):
        # one lookup per contact instead of several mask operations: kind[g1, g2]
        grasp = np.outer(finger_geom, object_geom) | np.outer(object_geom, finger_geom)
        collision = (robot_geom[:, None] | robot_geom[None, :]) & ~grasp
        self.kind = np.where(grasp, self.GRASP, np.where(collision, self.COLLISION, self.OTHER)).astype(np.int8)

    def measure(self, model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, float]:
        """(finger-object contact count, sum of log(1 + normal force) over collisions)."""
        if data.ncon == 0:
            return 0, 0.0
        contact = data.contact
        geom = contact.geom
        kind = self.kind[geom[:, 0], geom[:, 1]]
        n_grasp = int(np.count_nonzero(kind == self.GRASP))
        collision = kind == self.COLLISION
        if not collision.any():
            return n_grasp, 0.0
        address = contact.efc_address[collision]
        forces = data.efc_force[address[address >= 0]]
        return n_grasp, float(np.log1p(np.abs(forces)).sum())


def joint_limit_reached(q_norm: np.ndarray, threshold: float) -> bool:
    return bool(np.abs(q_norm).max() > threshold)
