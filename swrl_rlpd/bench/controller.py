"""Physics alone vs physics + C++ controller vs physics + numpy twin, side by side on one scene.

Scene: the FR3 + hand on a floor, holding a slowly circling TCP target (references set every 10
ticks as the env does at 100 Hz). Physics alone holds the arm with constant gravity-compensation
torques so that it does the same contact-free work. The three loops run in alternating rounds and
each reports its best round, which keeps the ratios fair on a busy machine.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from swrl_rlpd.envs.controller import HybridController, NumpyHybridController
from swrl_rlpd.envs.robot import RobotIndices, load_robot_spec

TICKS_PER_POLICY_STEP = 10


def _scene() -> mujoco.MjModel:
    spec = load_robot_spec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2, 2, 0.1], pos=[0, 0, 0])
    return spec.compile()


def _home(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return data


def _physics_round(model, ticks: int) -> float:
    data = _home(model)
    ix = RobotIndices.from_model(model)
    data.ctrl[ix.arm_actuators] = data.qfrc_bias[ix.arm_dof]
    start = time.perf_counter()
    mujoco.mj_step(model, data, nstep=ticks)
    return ticks / (time.perf_counter() - start)


def _controller_round(model, cls, ticks: int) -> float:
    data = _home(model)
    ctrl = cls(model, data)
    centre, rot = ctrl.tcp_pose()
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(9))
    zero = np.zeros(6)
    steps = ticks // TICKS_PER_POLICY_STEP
    start = time.perf_counter()
    for k in range(steps):
        angle = 0.5 * (k + 1) * TICKS_PER_POLICY_STEP * model.opt.timestep
        offset = 0.02 * np.array([np.cos(angle) - 1.0, np.sin(angle), 0.0])
        ctrl.set_target(centre + offset, quat, zero, zero, TICKS_PER_POLICY_STEP)
        ctrl.step(TICKS_PER_POLICY_STEP)
    return steps * TICKS_PER_POLICY_STEP / (time.perf_counter() - start)


def run(quick: bool = False) -> dict:
    model = _scene()
    ticks = 2000 if quick else 10000
    rounds = 3 if quick else 5
    best = {"physics": 0.0, "cpp": 0.0, "numpy": 0.0}
    for _ in range(rounds):
        best["physics"] = max(best["physics"], _physics_round(model, ticks))
        best["cpp"] = max(best["cpp"], _controller_round(model, HybridController, ticks))
        best["numpy"] = max(best["numpy"], _controller_round(model, NumpyHybridController, ticks // 5))
    return {
        "physics_steps_per_s": best["physics"],
        "cpp_controller_steps_per_s": best["cpp"],
        "numpy_controller_steps_per_s": best["numpy"],
        "cpp_overhead_ratio": best["physics"] / best["cpp"],
        "cpp_vs_numpy_speedup": best["cpp"] / best["numpy"],
        "ticks_per_round": ticks,
        "rounds": rounds,
    }
