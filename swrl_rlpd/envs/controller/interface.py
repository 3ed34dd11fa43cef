"""What the C++ controller and its numpy twin share: the config, the divergence error, and the
public API with its input checks, written once over a `core` object that does the work.

A core (the pybind11 `HybridCore` or `numpy_twin.NumpyCore`) has the methods set_object_frame,
set_selection, set_gains, set_nullspace, set_singularity, set_gripper, set_target, reset_reference,
step -> (status, ticks), compute_torque, torque, manipulability, joint_limit_margins, tcp_pose, read_state,
set_contact_classes, contact_report (and the C++ one step_to); it trusts its inputs, so every check happens
here before anything changes (set_target, step_to and read_state, which run every policy step, check in C++
instead).
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from swrl_rlpd.envs.robot import GRIPPER_MAX, Q_MAX, Q_MIN, RobotIndices

STATUS_OK, STATUS_BAD_STATE, STATUS_WARNING, STATUS_BAD_TORQUE = 0, 1, 2, 3
TARGET_SIZE = 19  # step_to's packed target: pos (3), quat (4, w x y z), vel (6), force (6) in {O}
STATE_SIZE = 26  # read_state: arm q (7), last torque (7), TCP position (3), row-major TCP rotation (9) in {O}
CONTACT_IGNORED, CONTACT_COUNTED, CONTACT_FORCES = 0, 1, 2  # set_contact_classes: what each geom pair reports
_STATUS_TEXT = {
    STATUS_BAD_STATE: "the state became non-finite (NaN/inf in qpos, qvel or qacc)",
    STATUS_WARNING: "MuJoCo reported an instability (bad qpos/qvel/qacc warning) and reset the data",
    STATUS_BAD_TORQUE: "the control law produced a non-finite torque",
}


class SimulationDiverged(RuntimeError):
    """The physics went unstable during `step`; the arm torques were zeroed."""


@dataclass
class ControllerConfig:
    # Motion gains act on the Lambda-weighted error, i.e. they are accelerations per unit error.
    # This default (40 rad/s, critically damped) is the stand-alone controller's, which its tracking
    # tests and benchmark use: it keeps the lag behind a moving target near 1 mm on this model,
    # whose identified joint friction (frictionloss up to 1.1 N m) the authors' model lacked. The
    # SwRL env passes its own gains (`EnvConfig.kp` / `kd`, the authors' 400 / 40: ~5 mm lag,
    # which the grasp absorbs).
    kp: tuple[float, ...] = (1600.0,) * 6
    kd: tuple[float, ...] = (80.0,) * 6
    selection: tuple[float, ...] = (1.0,) * 6
    # Weak joint-space posture pull, applied only in the null space of the task.
    nullspace_kp: float = 5.0
    nullspace_kd: float = 1.0
    posture: tuple[float, ...] | None = None  # None: the middle of the joint ranges
    # Lambda = (J M^-1 J^T + delta I)^-1 with delta = max_damping (1 - w / w_threshold)^2 for w < w_threshold.
    manipulability_threshold: float = 0.01
    max_damping: float = 0.05
    gripper_width: float = GRIPPER_MAX


def _vector(name: str, value, size: int) -> np.ndarray:
    # Hot path (set_target runs at 100 Hz per env): a float64 array passes without a copy, and one
    # dot product tests finiteness (it overflows only for absurd magnitudes beyond 1e150).
    arr = value if type(value) is np.ndarray and value.dtype == np.float64 else np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got shape {arr.shape}")
    if not math.isfinite(arr.dot(arr)):
        raise ValueError(f"{name} must be finite (and below 1e150 in magnitude), got {arr.tolist()}")
    return arr


def _rotation(name: str, value) -> np.ndarray:
    rot = np.asarray(value, dtype=float)
    if rot.shape != (3, 3):
        raise ValueError(f"{name} must be a 3x3 rotation matrix, got shape {rot.shape}")
    if not np.all(np.isfinite(rot)):
        raise ValueError(f"{name} must be finite, got {rot.tolist()}")
    if np.abs(rot @ rot.T - np.eye(3)).max() > 1e-6 or np.linalg.det(rot) < 0:
        raise ValueError(f"{name} must be orthonormal with det +1 (a proper rotation), got {rot.tolist()}")
    return rot


def _unit_quat(name: str, value) -> np.ndarray:
    quat = _vector(name, value, 4)
    norm = math.sqrt(quat.dot(quat))
    if abs(norm - 1.0) > 1e-6:
        raise ValueError(f"{name} must be a unit quaternion (w, x, y, z), got norm {norm:.6g}")
    return quat / norm


def check_ticks(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer number of 1 ms ticks, got {value!r}")
    return int(value)


def _width(value) -> float:
    width = float(value)
    if not np.isfinite(width) or not 0.0 <= width <= GRIPPER_MAX:
        raise ValueError(f"width must be an opening per finger in [0, {GRIPPER_MAX}] m, got {value!r}")
    return width


def _gains(kp, kd) -> tuple[np.ndarray, np.ndarray]:
    kp, kd = _vector("kp", kp, 6), _vector("kd", kd, 6)
    for name, gain in (("kp", kp), ("kd", kd)):
        if np.any(gain < 0):
            raise ValueError(f"{name} must be non-negative, got {gain.tolist()}")
    return kp, kd


def check_state_buffer(out) -> np.ndarray:
    if not (
        type(out) is np.ndarray and out.dtype == np.float64 and out.shape == (STATE_SIZE,)
        and out.flags.c_contiguous and out.flags.writeable
    ):
        raise ValueError(f"out must be a writeable, contiguous float64 array of shape ({STATE_SIZE},)")
    return out


def _contact_classes(value, ngeom: int) -> np.ndarray:
    classes = np.asarray(value)
    if classes.shape != (ngeom, ngeom) or not np.issubdtype(classes.dtype, np.integer):
        raise ValueError(f"classes must be an integer array of shape (ngeom, ngeom) = ({ngeom}, {ngeom}), "
                         f"got {classes.dtype} of shape {classes.shape}")
    if not np.isin(classes, (CONTACT_IGNORED, CONTACT_COUNTED, CONTACT_FORCES)).all():
        raise ValueError("classes must hold 0 (ignore the pair), 1 (count its contacts) or 2 (report their normal "
                         f"forces), got values {np.unique(classes).tolist()}")
    return np.ascontiguousarray(classes, dtype=np.int8)


def _selection(value) -> np.ndarray:
    s = _vector("s", value, 6)
    if not np.all((s == 0.0) | (s == 1.0)):
        raise ValueError(f"s must hold 1 (motion) or 0 (force) per axis (x, y, z, gamma, beta, alpha), got {s.tolist()}")
    return s


class ControllerBase(abc.ABC):
    """The controller API (ARCHITECTURE.md "Controller"); subclasses only choose the core."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, config: ControllerConfig | None = None):
        if not isinstance(model, mujoco.MjModel) or not isinstance(data, mujoco.MjData):
            raise ValueError("model and data must be a mujoco.MjModel and its mujoco.MjData")
        config = ControllerConfig() if config is None else config
        self.model, self.data, self.config = model, data, config  # the core points into these
        self.indices = RobotIndices.from_model(model)
        ranges = model.actuator_ctrlrange[self.indices.arm_actuators]
        posture = 0.5 * (Q_MIN + Q_MAX) if config.posture is None else _vector("config.posture", config.posture, 7)
        kp, kd = _gains(config.kp, config.kd)
        selection = _selection(config.selection)
        for name in ("nullspace_kp", "nullspace_kd", "manipulability_threshold", "max_damping"):
            value = getattr(config, name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"config.{name} must be finite and >= 0, got {value!r}")
        if config.max_damping <= 0:
            raise ValueError(f"config.max_damping must be > 0 (the singular fallback), got {config.max_damping!r}")
        ix = self.indices
        self._core = self._make_core(
            model, data, ix.arm_qpos.tolist(), ix.arm_dof.tolist(), ix.arm_actuators.tolist(),
            int(ix.gripper_actuator), int(ix.tcp_site), ranges[:, 0].tolist(), ranges[:, 1].tolist(),
            Q_MIN.tolist(), Q_MAX.tolist(),
        )
        self._core.set_gains(kp.tolist(), kd.tolist())
        self._core.set_selection(selection.tolist())
        self._core.set_nullspace(float(config.nullspace_kp), float(config.nullspace_kd), posture.tolist())
        self._core.set_singularity(float(config.manipulability_threshold), float(config.max_damping))
        self._core.set_gripper(_width(config.gripper_width))
        self._core.reset_reference()

    @abc.abstractmethod
    def _make_core(self, model, data, *args):
        """The per-tick core (C++ extension or numpy twin) that the checked calls drive."""

    def set_object_frame(self, pos, rot) -> None:
        """{O} in world coordinates; references given afterwards are in the new frame."""
        pos, rot = _vector("pos", pos, 3), _rotation("rot", rot)
        self._core.set_object_frame(pos.tolist(), rot.reshape(9).tolist())

    def set_selection(self, s) -> None:
        self._core.set_selection(_selection(s).tolist())

    def set_gains(self, kp, kd) -> None:
        kp, kd = _gains(kp, kd)
        self._core.set_gains(kp.tolist(), kd.tolist())

    def set_nullspace(self, kp: float, kd: float, posture) -> None:
        """The joint-space pull toward `posture` (7 joint positions, rad) with gains kp (N m/rad) and
        kd (N m s/rad), applied in the null space of the task (a planned path's self-motion)."""
        posture = _vector("posture", posture, 7)
        for name, gain in (("kp", kp), ("kd", kd)):
            if not math.isfinite(gain) or gain < 0:
                raise ValueError(f"{name} must be finite and >= 0, got {gain!r}")
        self._core.set_nullspace(float(kp), float(kd), posture.tolist())

    def set_target(self, pos, quat, vel, force, n_ticks: int) -> None:
        """Pose (quat w, x, y, z), twist (v, w) and wrench (f, m) in {O}, reached after n_ticks."""
        args = (
            _vector("pos", pos, 3),
            _unit_quat("quat", quat),
            _vector("vel", vel, 6),
            _vector("force", force, 6),
            check_ticks("n_ticks", n_ticks),
        )
        self._core.set_target(*args)

    def reset_reference(self) -> None:
        self._core.reset_reference()

    def set_gripper(self, width: float) -> None:
        self._core.set_gripper(_width(width))

    def step(self, n_ticks: int = 10) -> None:
        status, done = self._core.step(check_ticks("n_ticks", n_ticks))
        if status != STATUS_OK:
            self._diverged(status, done, n_ticks)

    def step_to(self, target, n_ticks: int) -> None:
        """set_target(pos, quat, vel, force, n_ticks) from one packed array `target` (TARGET_SIZE:
        pos 3, quat 4, vel 6, force 6), then step(n_ticks): the per-step call of the env."""
        target = _vector("target", target, TARGET_SIZE)
        self.set_target(target[0:3], target[3:7], target[7:13], target[13:19], n_ticks)
        self.step(n_ticks)

    def _diverged(self, status: int, done: int, n_ticks: int):
        raise SimulationDiverged(
            f"simulation diverged at tick {done + 1} of {n_ticks} (t = {self.data.time:.3f} s): "
            f"{_STATUS_TEXT[status]}; arm torques set to zero, reset the episode"
        )

    def compute_torque(self) -> np.ndarray:
        return np.asarray(self._core.compute_torque())

    @property
    def torque(self) -> np.ndarray:
        return np.asarray(self._core.torque())

    @property
    def manipulability(self) -> float:
        return float(self._core.manipulability())

    @property
    def joint_limit_margins(self) -> np.ndarray:
        return np.asarray(self._core.joint_limit_margins())

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        pos, rot = self._core.tcp_pose()
        return np.asarray(pos), np.asarray(rot)

    def read_state(self, out: np.ndarray) -> None:
        """Per-step readout into `out` (STATE_SIZE float64): arm q, last torque, TCP position and
        row-major rotation in {O} (the same pose as tcp_pose()), without allocating."""
        self._core.read_state(check_state_buffer(out))

    def set_contact_classes(self, classes) -> None:
        """What contact_report counts: classes[g1, g2] for each geom pair, CONTACT_IGNORED (0),
        CONTACT_COUNTED (1) or CONTACT_FORCES (2); give both orders of a pair."""
        self._core.set_contact_classes(_contact_classes(classes, self.model.ngeom))

    def contact_report(self) -> tuple[int, list[float]]:
        """(number of CONTACT_COUNTED contacts, normal forces in N of the CONTACT_FORCES contacts that have
        constraint rows, in data.contact order) over the contacts of the last tick."""
        return self._core.contact_report()
