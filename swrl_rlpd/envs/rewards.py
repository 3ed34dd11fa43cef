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

import math

import mujoco
import numpy as np

TERMINATIONS = ("", "joint_limit", "grasp_lost", "diverged", "time_limit")


def velocity_reward(velocity: float, band: tuple[float, float]) -> float:
    return 1.0 if band[0] <= velocity <= band[1] else 0.0


def redundant_reward(action_change_l1: float, collision_penalty: float, k1: float, k2: float) -> float:
    return 1.0 - k1 * action_change_l1 - k2 * collision_penalty


class ContactMonitor:
    """Counts finger-object contacts and sums the collision penalty from `data.contact`."""

    def __init__(self, robot_geom: np.ndarray, finger_geom: np.ndarray, object_geom: np.ndarray):
        self.robot_geom, self.finger_geom, self.object_geom = robot_geom, finger_geom, object_geom
        self._wrench = np.zeros(6)

    def measure(self, model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, float]:
        """(finger-object contact count, sum of log(1 + normal force) over collisions)."""
        ncon = data.ncon
        if ncon == 0:
            return 0, 0.0
        geom = data.contact.geom[:ncon]
        g1, g2 = geom[:, 0], geom[:, 1]
        grasp = (self.finger_geom[g1] & self.object_geom[g2]) | (self.finger_geom[g2] & self.object_geom[g1])
        collision = (self.robot_geom[g1] | self.robot_geom[g2]) & ~grasp
        penalty = 0.0
        for i in np.flatnonzero(collision):
            mujoco.mj_contactForce(model, data, int(i), self._wrench)
            penalty += math.log1p(abs(self._wrench[0]))
        return int(grasp.sum()), penalty


def joint_limit_reached(q_norm: np.ndarray, threshold: float) -> bool:
    return bool(np.abs(q_norm).max() > threshold)
