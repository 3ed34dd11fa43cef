"""A scene: the FR3 + Franka Hand, one articulated object, a floor, lights and a camera, compiled
once per case, with the index arrays the env needs every step."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from swrl_rlpd.envs.objects import CONAFFINITY, CONTYPE, ObjectDecl
from swrl_rlpd.envs.robot import FINGER_BODIES, load_robot_spec

OBJECT_JOINT = "object_joint"
CAMERA = "overview"
CAMERA_POS, CAMERA_TARGET = np.array([0.15, -1.6, 1.2]), np.array([0.55, 0.0, 0.45])


def _look_at(pos: np.ndarray, target: np.ndarray) -> list[float]:
    """MuJoCo camera xyaxes (right, up) for a camera at pos looking at target, z up."""
    forward = (target - pos) / np.linalg.norm(target - pos)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return [*right, *np.cross(right, forward)]


@dataclass(frozen=True)
class Scene:
    model: mujoco.MjModel
    frame_body: int  # body whose frame is {O}
    joint_qpos: int  # qpos address of the object joint
    joint_dof: int
    # per-geom masks, for contact classification
    robot_geom: np.ndarray
    finger_geom: np.ndarray
    object_geom: np.ndarray


def build_scene(decl: ObjectDecl, case: dict) -> Scene:
    spec = load_robot_spec()
    spec.option.impratio = decl.impratio
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC  # with impratio > 1, as MuJoCo advises
    # FR3_FACTS 4.3: the primitive link5 / link7 capsules overlap near q7 ~ 2.5, where the real
    # links do not touch; a grasp yaw often needs that range
    spec.add_exclude(bodyname1="fr3_link5", bodyname2="fr3_link7")
    world = spec.worldbody
    world.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.05], rgba=[0.82, 0.84, 0.86, 1],
        contype=CONTYPE, conaffinity=CONAFFINITY,
    )
    world.add_light(pos=[0.5, -0.5, 2.5], dir=[-0.2, 0.2, -1], diffuse=[0.7, 0.7, 0.7])
    world.add_light(pos=[-0.5, 0.8, 2.0], dir=[0.3, -0.4, -1], diffuse=[0.3, 0.3, 0.3])
    world.add_camera(name=CAMERA, pos=CAMERA_POS, xyaxes=_look_at(CAMERA_POS, CAMERA_TARGET))
    frame_name = decl.build(world, case)
    model = spec.compile()

    joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, OBJECT_JOINT)
    frame_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, frame_name)
    robot_root = model.body_rootid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "fr3_link0")]
    geom_root = model.body_rootid[model.geom_bodyid]
    fingers = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in FINGER_BODIES]
    robot_geom = geom_root == robot_root
    return Scene(
        model=model,
        frame_body=frame_body,
        joint_qpos=int(model.jnt_qposadr[joint]),
        joint_dof=int(model.jnt_dofadr[joint]),
        robot_geom=robot_geom,
        finger_geom=np.isin(model.geom_bodyid, fingers),
        object_geom=~robot_geom & (model.geom_bodyid != 0),
    )
