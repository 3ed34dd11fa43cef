"""The four articulated objects: what each declares (joint, handle, parameter ranges) and the MjSpec
builder that adds it to a scene.

Every builder puts a body named `<prefix>frame` whose frame is the object frame {O} at q = 0: origin
on the joint, z along the joint axis, x from the joint toward the handle. The moving body hangs below
it with its joint about (or along) that z, so {O} in the world is that body's pose after
`mj_forward`. Handle directions (approach n, finger closing c) are declared in {O}; the task-space
split is derived from them in `subspaces.py`, never written here.

Object geoms use contype 2 / conaffinity 1: they touch the robot (contype 1) but not each other, so a
drawer does not rub its cabinet (the joint range does that job) and a valve stem does not fight its
wheel. They also carry margin = gap = 2 mm (see CONTACT_MARGIN).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import mujoco
import numpy as np

CONTYPE, CONAFFINITY = 2, 1
# margin = gap: contacts closer than this are reported in data.contact but exert no force, so the
# grasp count does not flicker when the stiff gripper PD bounces a pad off the handle for a tick
CONTACT_MARGIN = 0.002
RIM_SEGMENTS = 32
METAL = (0.55, 0.57, 0.6, 1.0)
RED = (0.75, 0.12, 0.1, 1.0)
WOOD = (0.6, 0.45, 0.3, 1.0)
HANDLE = (0.2, 0.2, 0.22, 1.0)


@dataclass(frozen=True)
class Handle:
    """Grasp point and grasp directions in {O} at q = 0."""

    position: tuple[float, float, float]
    approach: tuple[float, float, float]  # n: the TCP z axis points along it when grasping
    closing: tuple[float, float, float]  # c: the fingers close along it


@dataclass(frozen=True)
class ObjectDecl:
    name: str
    joint_type: str  # "hinge" or "slide"
    # case key -> (low, high); the order is the case-key order used by datasets
    ranges: dict[str, tuple[float, float]]
    defaults: dict[str, float]
    velocity_band: tuple[float, float]  # rad/s or m/s, from the paper
    task: str  # the natural-language task of its datasets (LeRobot's `task`)
    paper_cases: int  # evaluation cases in the paper's protocol (Table I)
    # the paper mixes Manual demonstrations into training on the valves only
    offline_data_by_default: bool
    time_limit: float  # seconds of articulation phase
    impratio: float
    grip_close: float  # gripper target opening per finger when closed, metres
    handle: Callable[[dict], Handle]
    build: Callable[[mujoco.MjsBody, dict], str]  # adds the object; returns the {O} body name
    # joint positions along the task where reset scores the two symmetric grasps (hand turned by
    # pi about n): it keeps the one whose IK stays furthest from the arm's joint limits
    path_probe: tuple[float, ...] = ()
    # integer-valued case keys (drawn uniformly among the integers of their range)
    integer_keys: tuple[str, ...] = ()

    @property
    def case_keys(self) -> tuple[str, ...]:
        return tuple(self.ranges)

    @property
    def prismatic(self) -> bool:
        """Prismatic joints move in metres (and are reported so), revolute ones in radians (degrees)."""
        return self.joint_type == "slide"


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _quat(rot: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot).reshape(9))
    return quat


def _geom(body, kind, rgba, **kwargs):
    return body.add_geom(
        type=kind, rgba=rgba, contype=CONTYPE, conaffinity=CONAFFINITY, margin=CONTACT_MARGIN,
        gap=CONTACT_MARGIN, **kwargs
    )


def _capsule(body, a, b, radius, rgba, **kwargs):
    return _geom(body, mujoco.mjtGeom.mjGEOM_CAPSULE, rgba, fromto=[*a, *b], size=[radius, 0, 0], **kwargs)


def _box(body, pos, half, rgba, **kwargs):
    return _geom(body, mujoco.mjtGeom.mjGEOM_BOX, rgba, pos=list(pos), size=list(half), **kwargs)


def _valve_rotation(case: dict) -> np.ndarray:
    """Valve axis from elevation (pi/2: facing up, 0: facing the robot sideways) and azimuth,
    then the spin about that axis, which sets where on the wheel the handle is."""
    return _rot_z(case["azimuth"]) @ _rot_y(case["elevation"] - math.pi / 2) @ _rot_z(case["spin"])


def _valve_base(parent, case: dict, prefix: str):
    rot = _valve_rotation(case)
    frame = parent.add_body(name=prefix + "frame", pos=[case["x"], case["y"], case["z"]], quat=_quat(rot))
    # the pipe the valve sits on, behind the wheel plane
    _capsule(frame, (0, 0, -0.3), (0, 0, -0.05), 0.025, METAL, name=prefix + "stem")
    return frame


def _revolute_joint(body, name, case, joint_range=None):
    kwargs = dict(range=list(joint_range)) if joint_range is not None else dict(limited=mujoco.mjtLimited.mjLIMITED_FALSE)
    return body.add_joint(
        name=name,
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0, 0, 1],
        frictionloss=case["frictionloss"],
        damping=case["damping"],
        stiffness=case["stiffness"],
        springref=0.0,
        armature=0.001,
        **kwargs,
    )


# ---------------------------------------------------------------- handwheel
RIM_TUBE = 0.012


def _build_handwheel(parent, case: dict) -> str:
    prefix = "handwheel_"
    frame = _valve_base(parent, case, prefix)
    wheel = frame.add_body(name=prefix + "wheel")
    _revolute_joint(wheel, "object_joint", case)
    radius = case["radius"]
    _geom(wheel, mujoco.mjtGeom.mjGEOM_CYLINDER, METAL, name=prefix + "hub", size=[0.025, 0.02, 0], density=2000)
    for k in range(4):  # spokes between the handle angles, so the inner finger never meets one
        angle = math.pi / 4 + k * math.pi / 2
        tip = (radius * math.cos(angle), radius * math.sin(angle), 0.0)
        _capsule(wheel, (0, 0, 0), tip, 0.007, RED, name=f"{prefix}spoke{k}", density=2000)
    # rim: a ring of capsules; segment 0 is centred on +x, where the handle is
    for k in range(RIM_SEGMENTS):
        a0 = (k - 0.5) * 2 * math.pi / RIM_SEGMENTS
        a1 = (k + 0.5) * 2 * math.pi / RIM_SEGMENTS
        p0 = (radius * math.cos(a0), radius * math.sin(a0), 0.0)
        p1 = (radius * math.cos(a1), radius * math.sin(a1), 0.0)
        _capsule(wheel, p0, p1, RIM_TUBE, RED, name=f"{prefix}rim{k}", density=2000)
    return prefix + "frame"


def _handwheel_handle(case: dict) -> Handle:
    # approach along -z onto the rim, fingers pinch the rim tube radially
    return Handle(position=(case["radius"], 0.0, 0.0), approach=(0.0, 0.0, -1.0), closing=(1.0, 0.0, 0.0))


# ---------------------------------------------------------------- lever valve
LEVER_RANGE = (-3.1, 3.1)
LEVER_BAR = 0.011


def _build_lever(parent, case: dict) -> str:
    prefix = "lever_"
    frame = _valve_base(parent, case, prefix)
    lever = frame.add_body(name=prefix + "lever")
    _revolute_joint(lever, "object_joint", case, LEVER_RANGE)
    _geom(lever, mujoco.mjtGeom.mjGEOM_CYLINDER, METAL, name=prefix + "hub", size=[0.025, 0.015, 0], density=2000)
    _capsule(lever, (0, 0, 0), (case["radius"] + 0.04, 0, 0), LEVER_BAR, RED, name=prefix + "bar", density=2000)
    return prefix + "frame"


def _lever_handle(case: dict) -> Handle:
    # approach along -z onto the bar, fingers close across it (tangentially)
    return Handle(position=(case["radius"], 0.0, 0.0), approach=(0.0, 0.0, -1.0), closing=(0.0, 1.0, 0.0))


# ---------------------------------------------------------------- door
DOOR_WIDTH, DOOR_THICK, DOOR_HEIGHT = 0.8, 0.04, 1.5
DOOR_HANDLE_X, DOOR_HANDLE_STANDOFF = 0.72, 0.06
DOOR_RANGE = (0.0, 2.0)


def _build_door(parent, case: dict) -> str:
    prefix = "door_"
    # {O}: z up the hinge, y out of the panel face toward the robot (world -x), x along the panel
    rot = _rot_z(case["yaw"]) @ _rot_z(math.pi / 2)
    handle_world = np.array([case["x"], case["y"], case["z"]])
    hinge = handle_world - rot @ np.array([DOOR_HANDLE_X, DOOR_THICK / 2 + DOOR_HANDLE_STANDOFF, 0.0])
    frame = parent.add_body(name=prefix + "frame", pos=hinge, quat=_quat(rot))
    # the panel spans 0.3 m below to 1.2 m above the handle (the handle sits at reach height)
    centre_z = DOOR_HEIGHT / 2 - 0.3
    _box(frame, (-0.03, -0.03, centre_z), (0.02, 0.02, DOOR_HEIGHT / 2), WOOD, name=prefix + "post")
    panel = frame.add_body(name=prefix + "panel")
    _revolute_joint(panel, "object_joint", case, DOOR_RANGE)
    _box(panel, (0.01 + DOOR_WIDTH / 2, 0, centre_z), (DOOR_WIDTH / 2, DOOR_THICK / 2, DOOR_HEIGHT / 2), WOOD,
         name=prefix + "panel", density=500)
    face, bar_y = DOOR_THICK / 2, DOOR_THICK / 2 + DOOR_HANDLE_STANDOFF
    _capsule(panel, (DOOR_HANDLE_X, bar_y, -0.11), (DOOR_HANDLE_X, bar_y, 0.11), 0.012, HANDLE, name=prefix + "handle")
    for k, z in enumerate((-0.1, 0.1)):
        _capsule(panel, (DOOR_HANDLE_X, face, z), (DOOR_HANDLE_X, bar_y, z), 0.008, HANDLE, name=f"{prefix}standoff{k}")
    return prefix + "frame"


def _door_handle(case: dict) -> Handle:
    # approach the panel face, fingers close across the vertical bar along the panel width
    return Handle(
        position=(DOOR_HANDLE_X, DOOR_THICK / 2 + DOOR_HANDLE_STANDOFF, 0.0),
        approach=(0.0, -1.0, 0.0),
        closing=(1.0, 0.0, 0.0),
    )


# ---------------------------------------------------------------- cabinet with drawers
N_DRAWERS = 4
DRAWER_PITCH, DRAWER_FRONT = 0.13, (0.11, 0.54)  # front height, width
CABINET_DEPTH, CABINET_BOTTOM = 0.5, 0.4
DRAWER_TRAVEL = 0.5
DRAWER_JOINT_BELOW_HANDLE = 0.06  # the slide's origin sits below the handle so {O} x is defined
DRAWER_HANDLE_STANDOFF = 0.045


def drawer_centre_height(index: int) -> float:
    """Height of drawer `index` (1 = top, 4 = bottom) in the cabinet frame."""
    return CABINET_BOTTOM + (N_DRAWERS - index + 0.5) * DRAWER_PITCH


def _build_drawer(parent, case: dict) -> str:
    prefix = "cabinet_"
    # cabinet frame: origin on the floor under the front face centre, front facing -x (the robot)
    cabinet = parent.add_body(name=prefix + "body", pos=[case["x"], case["y"], 0.0], quat=_quat(_rot_z(case["yaw"])))
    width = DRAWER_FRONT[1] + 0.04
    top = CABINET_BOTTOM + N_DRAWERS * DRAWER_PITCH
    half_d = CABINET_DEPTH / 2
    for side in (-1, 1):
        _box(cabinet, (half_d, side * (width / 2 - 0.01), top / 2), (half_d, 0.01, top / 2), WOOD, name=f"{prefix}side{side}")
    _box(cabinet, (half_d, 0, top + 0.01), (half_d, width / 2, 0.01), WOOD, name=prefix + "top")
    _box(cabinet, (CABINET_DEPTH - 0.01, 0, top / 2), (0.01, width / 2, top / 2), WOOD, name=prefix + "back")
    _box(cabinet, (half_d, 0, CABINET_BOTTOM / 2), (half_d, width / 2, CABINET_BOTTOM / 2), WOOD, name=prefix + "plinth")
    # {O} of each drawer: z = pull direction (-x of the cabinet), x = up, y = z cross x
    slot_rot = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    selected = int(case["drawer"])
    fh, fw = DRAWER_FRONT
    for index in range(1, N_DRAWERS + 1):
        tag = f"drawer{index}_"
        slot = cabinet.add_body(
            name=prefix + tag + "frame",
            pos=[0.0, 0.0, drawer_centre_height(index) - DRAWER_JOINT_BELOW_HANDLE],
            quat=_quat(slot_rot),
        )
        drawer = slot.add_body(name=prefix + tag + "drawer")
        # only the selected drawer carries the case's dynamics; the others stay shut
        chosen = index == selected
        drawer.add_joint(
            name="object_joint" if chosen else prefix + tag + "joint",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[0, 0, 1],
            range=[0.0, DRAWER_TRAVEL],
            frictionloss=case["frictionloss"] if chosen else 50.0,
            damping=case["damping"] if chosen else 100.0,
            armature=0.01,
        )
        c = DRAWER_JOINT_BELOW_HANDLE  # drawer centre in slot x
        _box(drawer, (c, 0, 0.01), (fh / 2, fw / 2, 0.01), WOOD, name=prefix + tag + "front", density=400)
        _box(drawer, (c - fh / 2 + 0.01, 0, -0.22), (0.01, fw / 2 - 0.02, 0.22), WOOD, name=prefix + tag + "tray", density=400)
        for side in (-1, 1):
            _box(drawer, (c - 0.02, side * (fw / 2 - 0.03), -0.22), (fh / 2 - 0.03, 0.01, 0.22), WOOD,
                 name=f"{prefix}{tag}wall{side}", density=400)
        bar_z = 0.02 + DRAWER_HANDLE_STANDOFF
        _capsule(drawer, (c, -0.1, bar_z), (c, 0.1, bar_z), 0.01, HANDLE, name=prefix + tag + "handle")
        for k, y in enumerate((-0.09, 0.09)):
            _capsule(drawer, (c, y, 0.02), (c, y, bar_z), 0.007, HANDLE, name=f"{prefix}{tag}standoff{k}")
    return prefix + f"drawer{selected}_frame"


def _drawer_handle(case: dict) -> Handle:
    # approach into the cabinet (-z), fingers close vertically (x) across the horizontal bar
    return Handle(
        position=(DRAWER_JOINT_BELOW_HANDLE, 0.0, 0.02 + DRAWER_HANDLE_STANDOFF),
        approach=(0.0, 0.0, -1.0),
        closing=(1.0, 0.0, 0.0),
    )


_VALVE_PLACEMENT = {
    "x": (0.45, 0.6),
    "y": (-0.12, 0.12),
    "z": (0.3, 0.45),
    "elevation": (0.0, math.pi / 2),
    "azimuth": (-0.3, 0.3),
    "spin": (-math.pi, math.pi),
}
_VALVE_DEFAULTS = {"x": 0.52, "y": 0.0, "z": 0.3, "elevation": math.pi / 2, "azimuth": 0.0, "spin": 0.0}

OBJECTS: dict[str, ObjectDecl] = {
    "handwheel": ObjectDecl(
        name="handwheel",
        task="turn the handwheel valve",
        paper_cases=120,
        offline_data_by_default=True,
        joint_type="hinge",
        ranges={**_VALVE_PLACEMENT, "radius": (0.08, 0.14), "frictionloss": (1.0, 5.0),
                "damping": (0.5, 1.5), "stiffness": (0.0, 0.0)},
        defaults={**_VALVE_DEFAULTS, "radius": 0.11, "frictionloss": 2.0, "damping": 1.0, "stiffness": 0.0},
        velocity_band=(0.7, 0.8),
        time_limit=8.0,
        impratio=1.0,
        grip_close=0.005,
        handle=_handwheel_handle,
        build=_build_handwheel,
        path_probe=(0.0, 0.8, 1.6, 2.4, 3.2),
    ),
    "lever": ObjectDecl(
        name="lever",
        task="turn the lever handle valve",
        paper_cases=120,
        offline_data_by_default=True,
        joint_type="hinge",
        ranges={**_VALVE_PLACEMENT, "radius": (0.07, 0.12), "frictionloss": (0.5, 3.0),
                "damping": (0.5, 1.5), "stiffness": (0.0, 0.0)},
        defaults={**_VALVE_DEFAULTS, "radius": 0.1, "frictionloss": 1.5, "damping": 1.0, "stiffness": 0.0},
        velocity_band=(0.7, 0.8),
        time_limit=8.0,
        impratio=1.0,
        grip_close=0.005,
        handle=_lever_handle,
        build=_build_lever,
        path_probe=(0.0, 0.8, 1.6, 2.4, 3.0),
    ),
    "door": ObjectDecl(
        name="door",
        task="open the door",
        paper_cases=10,
        offline_data_by_default=False,
        joint_type="hinge",
        ranges={"x": (0.7, 0.8), "y": (0.12, 0.25), "z": (0.45, 0.55), "yaw": (-0.15, 0.15),
                "frictionloss": (0.5, 3.0), "damping": (1.0, 1.0), "stiffness": (1.0, 1.0)},
        defaults={"x": 0.75, "y": 0.2, "z": 0.5, "yaw": 0.0, "frictionloss": 1.0, "damping": 1.0, "stiffness": 1.0},
        velocity_band=(0.1, 0.15),
        time_limit=8.0,
        impratio=10.0,
        grip_close=0.005,
        handle=_door_handle,
        build=_build_door,
        path_probe=(0.0, 0.25, 0.5, 0.75),
    ),
    "drawer": ObjectDecl(
        name="drawer",
        task="open the drawer",
        paper_cases=10,
        offline_data_by_default=False,
        joint_type="slide",
        ranges={"x": (0.76, 0.84), "y": (-0.1, 0.1), "yaw": (-0.15, 0.15),
                "drawer": (1, N_DRAWERS), "frictionloss": (0.5, 3.0), "damping": (10.0, 30.0)},
        defaults={"x": 0.8, "y": 0.0, "yaw": 0.0, "drawer": 2, "frictionloss": 1.0, "damping": 20.0},
        velocity_band=(0.4, 0.5),
        time_limit=5.2,
        impratio=20.0,
        grip_close=0.004,
        handle=_drawer_handle,
        build=_build_drawer,
        path_probe=(0.0, 0.1, 0.2, 0.3),
        integer_keys=("drawer",),
    ),
}


def get_object(name: str) -> ObjectDecl:
    if name not in OBJECTS:
        raise ValueError(f"unknown object {name!r}; choose one of {sorted(OBJECTS)}")
    return OBJECTS[name]
