"""FR3 + Franka Hand: names, model indices, limits, normalisation and the Craig-DH reference kinematics.

The numbers mirror `assets/fr3_hand.xml`, both written from `shared/robot/FR3_FACTS.md`; the DH chain
is an independent statement of the same kinematics that the tests hold the MJCF against.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

ROBOT_XML = Path(__file__).parent / "assets" / "fr3_hand.xml"

ARM_JOINTS = tuple(f"fr3_joint{i}" for i in range(1, 8))
ARM_ACTUATORS = ARM_JOINTS
FINGER_JOINTS = ("finger_joint1", "finger_joint2")
GRIPPER_ACTUATOR = "gripper"
TCP_SITE = "tcp"
FLANGE_SITE = "flange"
HAND_BODY = "hand"
FINGER_BODIES = ("left_finger", "right_finger")
PAD_PREFIXES = ("left_pad", "right_pad")

# Current FCI limits (FR3_FACTS 2.1, since 2025-10-14).
Q_MIN = np.array([-2.9007, -1.8361, -2.9007, -3.0770, -2.8763, 0.4398, -3.0508])
Q_MAX = np.array([2.9007, 1.8361, 2.9007, -0.1169, 2.8763, 4.6216, 3.0508])
TAU_MAX = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
GRIPPER_MAX = 0.04  # opening per finger, m
HOME_Q = np.array([0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853])

# Craig (modified) DH rows (a, d, alpha), FR3_FACTS 1.3; theta_i = q_i.
DH_TABLE = np.array(
    [
        [0.0, 0.333, 0.0],
        [0.0, 0.0, -np.pi / 2],
        [0.0, 0.316, np.pi / 2],
        [0.0825, 0.0, np.pi / 2],
        [-0.0825, 0.384, -np.pi / 2],
        [0.0, 0.0, np.pi / 2],
        [0.088, 0.0, np.pi / 2],
    ]
)
FLANGE_D = 0.107
TCP_OFFSET = 0.1034
HAND_YAW = -np.pi / 4


def load_robot_spec() -> mujoco.MjSpec:
    """A fresh MjSpec of the robot alone (no floor), for scenes to attach objects to."""
    return mujoco.MjSpec.from_file(str(ROBOT_XML))


def physics_timestep() -> float:
    """The MJCF's `option timestep` (s): the controller's tick, one physics step."""
    return float(load_robot_spec().option.timestep)


def normalise_q(q) -> np.ndarray:
    """Arm joint positions mapped to [-1, 1] over the joint limits (0 = mid-range)."""
    q = np.asarray(q, dtype=float)
    if q.shape[-1] != 7:
        raise ValueError(f"q must have 7 arm joint positions in its last axis, got shape {q.shape}")
    return 2.0 * (q - 0.5 * (Q_MIN + Q_MAX)) / (Q_MAX - Q_MIN)


def _rot_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _trans(x: float, y: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def dh_forward_kinematics(q) -> tuple[np.ndarray, np.ndarray]:
    """(T_flange, T_tcp), 4x4 poses in the base frame from the Craig DH table and Franka's F_T_EE."""
    q = np.asarray(q, dtype=float)
    if q.shape != (7,) or not np.all(np.isfinite(q)):
        raise ValueError(f"q must be 7 finite joint positions, got {q!r}")
    t = np.eye(4)
    for (a, d, alpha), theta in zip(DH_TABLE, q):
        t = t @ _rot_x(alpha) @ _trans(a, 0, 0) @ _rot_z(theta) @ _trans(0, 0, d)
    t_flange = t @ _trans(0, 0, FLANGE_D)
    t_tcp = t_flange @ _rot_z(HAND_YAW) @ _trans(0, 0, TCP_OFFSET)
    return t_flange, t_tcp


@dataclass(frozen=True)
class RobotIndices:
    """Addresses of the robot inside a compiled model (which may hold objects too)."""

    arm_qpos: np.ndarray  # (7,) qpos addresses of the arm joints
    arm_dof: np.ndarray  # (7,) dof addresses of the arm joints
    arm_actuators: np.ndarray  # (7,) actuator ids of the torque motors
    finger_qpos: np.ndarray  # (2,)
    finger_dof: np.ndarray  # (2,)
    gripper_actuator: int
    tcp_site: int
    flange_site: int
    hand_body: int

    @classmethod
    def from_model(cls, model: mujoco.MjModel, prefix: str = "") -> "RobotIndices":
        """Look the robot up by name; `prefix` is the one given when the robot spec was attached."""

        def lookup(kind: mujoco.mjtObj, name: str) -> int:
            idx = mujoco.mj_name2id(model, kind, prefix + name)
            if idx < 0:
                raise ValueError(
                    f"the model has no {kind.name[6:].lower()} named {prefix + name!r}: build it from "
                    "swrl_rlpd.envs.robot.load_robot_spec() (and pass the attach prefix, if any)"
                )
            return idx

        arm = [lookup(mujoco.mjtObj.mjOBJ_JOINT, n) for n in ARM_JOINTS]
        fingers = [lookup(mujoco.mjtObj.mjOBJ_JOINT, n) for n in FINGER_JOINTS]
        return cls(
            arm_qpos=np.array([model.jnt_qposadr[j] for j in arm]),
            arm_dof=np.array([model.jnt_dofadr[j] for j in arm]),
            arm_actuators=np.array([lookup(mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in ARM_ACTUATORS]),
            finger_qpos=np.array([model.jnt_qposadr[j] for j in fingers]),
            finger_dof=np.array([model.jnt_dofadr[j] for j in fingers]),
            gripper_actuator=lookup(mujoco.mjtObj.mjOBJ_ACTUATOR, GRIPPER_ACTUATOR),
            tcp_site=lookup(mujoco.mjtObj.mjOBJ_SITE, TCP_SITE),
            flange_site=lookup(mujoco.mjtObj.mjOBJ_SITE, FLANGE_SITE),
            hand_body=lookup(mujoco.mjtObj.mjOBJ_BODY, HAND_BODY),
        )
