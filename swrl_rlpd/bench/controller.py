"""Physics alone vs physics + C++ controller vs physics + numpy twin, side by side on one scene.

Scene: the FR3 + hand on a floor at the home pose. The controllers hold the TCP there, with the
reference re-sent every 10 ticks as the env does at 100 Hz (so the Python-side input checks are
counted) and the null-space posture at home; physics alone holds the arm with the same
gravity-compensation torques, constant. Both therefore do the same solver work: a moving arm
costs the constraint solver more (joint friction), which would blur what the controller costs.
All three run in 10-tick chunks from one Python loop, in alternating rounds; each reports its best
round in CPU time of the measuring thread, which keeps the ratios fair on a busy machine (time
spent waiting for a core is not counted).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from swrl_rlpd.envs.controller import (
    ControllerConfig,
    HybridController,
    NumpyHybridController,
)
from swrl_rlpd.envs.robot import HOME_Q, RobotIndices, load_robot_spec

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
    start = time.thread_time()
    for _ in range(ticks // TICKS_PER_POLICY_STEP):  # the same 10-tick chunks as the controllers
        mujoco.mj_step(model, data, nstep=TICKS_PER_POLICY_STEP)
    return ticks / (time.thread_time() - start)


def _controller_round(model, cls, ticks: int) -> float:
    data = _home(model)
    ctrl = cls(model, data, ControllerConfig(posture=tuple(HOME_Q)))
    pos, rot = ctrl.tcp_pose()
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(9))
    zero = np.zeros(6)
    steps = ticks // TICKS_PER_POLICY_STEP
    start = time.thread_time()
    for _ in range(steps):
        ctrl.set_target(pos, quat, zero, zero, TICKS_PER_POLICY_STEP)
        ctrl.step(TICKS_PER_POLICY_STEP)
    return steps * TICKS_PER_POLICY_STEP / (time.thread_time() - start)


def run(quick: bool = False) -> dict:
    model = _scene()
    # Many short rounds: the best of them is what the code costs when nothing else competes.
    ticks = 1000 if quick else 2000
    rounds = 5 if quick else 30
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
