"""Task-space decomposition, planner, cases and rewards: the pieces the env is built from."""

import json
import math

import numpy as np
import pytest

from swrl_rlpd.envs.cases import load_cases, make_case, sample_case, save_cases
from swrl_rlpd.envs.objects import OBJECTS, Handle, get_object
from swrl_rlpd.envs.planner import GeometricPlanner
from swrl_rlpd.envs.rewards import redundant_reward, velocity_reward
from swrl_rlpd.envs.subspaces import decompose
from swrl_rlpd.eval.cases import evaluation_cases


def split(name):
    decl = get_object(name)
    return decompose(decl.joint_type, decl.handle(decl.defaults)).describe()


def test_handwheel_split_is_the_papers():
    assert split("handwheel") == {"S_K": ("x", "y"), "S_G": ("z", "alpha"), "S_R": ("gamma", "beta")}


def test_other_objects_follow_the_same_rule():
    assert split("lever") == {"S_K": ("x", "y"), "S_G": ("z", "alpha"), "S_R": ("gamma", "beta")}
    assert split("door") == {"S_K": ("x", "y"), "S_G": ("beta",), "S_R": ("z", "gamma", "alpha")}
    assert split("drawer") == {"S_K": ("z",), "S_G": ("x", "alpha"), "S_R": ("y", "gamma", "beta")}


def test_split_partitions_the_task_space_and_sets_the_selection():
    for name in OBJECTS:
        decl = get_object(name)
        sub = decompose(decl.joint_type, decl.handle(decl.defaults))
        parts = sub.kinematic + sub.geometric + sub.redundant
        assert sorted(parts) == list(range(6))
        assert np.array_equal(np.flatnonzero(sub.selection == 0.0), sub.kinematic)


def test_bad_declarations_are_rejected():
    with pytest.raises(ValueError, match="along an axis"):
        decompose("hinge", Handle((0.1, 0, 0), (0, 0.6, -0.8), (1, 0, 0)))
    with pytest.raises(ValueError, match="orthogonal"):
        decompose("hinge", Handle((0.1, 0, 0), (0, 0, -1), (0, 0, 1)))
    with pytest.raises(ValueError, match="joint_type"):
        decompose("ball", Handle((0.1, 0, 0), (0, 0, -1), (1, 0, 0)))


def _planner(name, **kw):
    decl = get_object(name)
    handle = decl.handle(decl.defaults)
    sub = decompose(decl.joint_type, handle)
    args = dict(dt=0.01, rot_accel_scale=10.0, trans_accel_scale=1.0, max_rot_offset=0.3,
                max_trans_offset=0.05, max_rot_rate=1.0, max_trans_rate=0.2)
    args.update(kw)
    return GeometricPlanner(decl.joint_type, sub, handle.position, [0, 1, 0, 0], **args), handle


def test_revolute_reference_follows_the_circle():
    planner, handle = _planner("handwheel")
    radius = handle.position[0]
    pos, quat, vel = planner.reference(1.0, 0.5)
    assert np.allclose(pos, [radius * math.cos(1.0), radius * math.sin(1.0), 0.0])
    assert np.allclose(vel[:2], 0.5 * np.array([-pos[1], pos[0]]))  # qdot z x p
    assert vel[5] == pytest.approx(0.5)
    assert np.linalg.norm(quat) == pytest.approx(1.0)
    wrench = planner.force(pos, 10.0)
    assert np.linalg.norm(wrench[:3]) == pytest.approx(10.0)
    assert abs(np.dot(wrench[:3], pos)) < 1e-9  # tangential


def test_prismatic_reference_follows_the_line_and_pulls_along_z():
    planner, handle = _planner("drawer")
    pos, _, vel = planner.reference(0.2, 0.4)
    assert np.allclose(pos, np.array(handle.position) + [0, 0, 0.2])
    assert vel[2] == pytest.approx(0.4)
    assert np.allclose(planner.force(pos, 7.0), [0, 0, 7.0, 0, 0, 0])


def test_redundant_offsets_integrate_and_clamp():
    planner, _ = _planner("handwheel")
    for _ in range(5):
        planner.integrate(np.array([1.0, 0.0]))
    assert planner.rate[0] == pytest.approx(0.5)  # 10 rad/s^2 * 0.05 s
    assert planner.offset[1] == 0.0
    for _ in range(200):
        planner.integrate(np.array([1.0, -1.0]))
    assert planner.offset == pytest.approx([0.3, -0.3])
    _, quat, _ = planner.reference(0.0, 0.0)
    assert not np.allclose(quat, [0, 1, 0, 0])  # the offsets tilt the grasp


def test_cases_sample_within_ranges_and_reproduce():
    for name, decl in OBJECTS.items():
        a = sample_case(decl, np.random.default_rng(3))
        b = sample_case(decl, np.random.default_rng(3))
        assert a == b and tuple(a) == decl.case_keys
        for key, (lo, hi) in decl.ranges.items():
            assert lo <= a[key] <= hi


def test_bad_case_keys_list_the_valid_ones():
    decl = get_object("handwheel")
    with pytest.raises(ValueError, match="valid keys: \\['x', 'y', 'z', 'elevation'"):
        make_case(decl, {"diameter": 0.2})
    with pytest.raises(ValueError, match="outside"):
        make_case(decl, {"radius": 0.5})
    assert make_case(decl, {"radius": 0.09})["radius"] == 0.09


def test_paper_evaluation_sets(tmp_path):
    counts = {name: len(evaluation_cases(name)) for name in OBJECTS}
    assert counts == {"handwheel": 120, "lever": 120, "door": 10, "drawer": 10}
    assert {c["drawer"] for c in evaluation_cases("drawer")} == {1, 2, 3, 4}
    door = [c["frictionloss"] for c in evaluation_cases("door")]
    assert len(set(door)) == 10 and door == sorted(door)
    valves = evaluation_cases("handwheel", 5, seed=1)
    assert valves == evaluation_cases("handwheel", 5, seed=1) != evaluation_cases("handwheel", 5, seed=2)
    assert len(evaluation_cases("lever", spec=7)) == 7
    path = tmp_path / "cases.json"
    save_cases(path, "handwheel", valves)
    assert load_cases(path, "handwheel") == valves
    assert json.loads(path.read_text())["object"] == "handwheel"
    with pytest.raises(ValueError, match="not lever"):
        load_cases(path, "lever")
    with pytest.raises(ValueError, match="spec"):
        evaluation_cases("door", spec="all")


def test_rewards():
    assert velocity_reward(0.75, (0.7, 0.8)) == 1.0
    assert velocity_reward(0.81, (0.7, 0.8)) == 0.0
    assert redundant_reward(0.0, 0.0, 1.0, 0.1) == 1.0
    assert redundant_reward(0.5, math.log1p(9.0), 1.0, 0.1) == pytest.approx(1.0 - 0.5 - 0.1 * math.log(10.0))
