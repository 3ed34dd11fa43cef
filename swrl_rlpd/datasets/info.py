"""`swrl-rlpd dataset info PATH`: what a dataset holds, in one screen."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.envs.objects import OBJECTS


def _prismatic(object_name: str) -> bool:
    """A dataset whose metadata names no known object is shown in radians' units (degrees)."""
    return object_name in OBJECTS and OBJECTS[object_name].prismatic


def articulation(object_name: str, joint_pos) -> np.ndarray | float:
    """How far an object was articulated, in display units: degrees for revolute joints, metres for
    prismatic ones; every object starts at joint position 0."""
    value = np.abs(np.asarray(joint_pos, dtype=np.float64))
    return value if _prismatic(object_name) else np.degrees(value)


def articulation_unit(object_name: str) -> str:
    return "m" if _prismatic(object_name) else "deg"


def dataset_summary(root: str | Path) -> dict:
    """Episodes, frames, features, tasks, success rate and mean articulation of a dataset.

    The articulation of an episode is `articulation` of object.joint_pos on its last frame."""
    root = Path(root)
    info = lerobot_io.read_info(root)
    collection = lerobot_io.read_collection_meta(root)
    object_name = collection.get("object_name", "")
    episodes = list(lerobot_io.iter_episodes(root))
    final_pos = np.array([float(ep[schema.OBJECT_JOINT_POS][-1, 0]) for ep in episodes])
    success = np.array([bool(ep[schema.SUCCESS][-1, 0]) for ep in episodes])
    terminated = np.array([bool(ep[schema.TERMINATED][-1, 0]) for ep in episodes])
    lengths = np.array([len(ep["index"]) for ep in episodes])
    return {
        "path": str(root),
        "env_id": collection.get("env_id", "unknown"),
        "object": object_name or "unknown",
        "episodes": int(info["total_episodes"]),
        "frames": int(info["total_frames"]),
        "fps": int(info["fps"]),
        "episode_length_mean": float(lengths.mean()),
        "tasks": lerobot_io.read_tasks(root),
        "features": {
            name: f"{ft['dtype']} {tuple(ft['shape'])}"
            for name, ft in lerobot_io.user_features(info["features"]).items()
        },
        "success_rate": float(success.mean()),
        "terminated_rate": float(terminated.mean()),
        "mean_articulation": float(np.mean(articulation(object_name, final_pos))),
        "articulation_unit": articulation_unit(object_name),
    }


def format_summary(summary: dict) -> str:
    lines = [
        f"dataset   {summary['path']}",
        f"env       {summary['env_id']} (object: {summary['object']})",
        f"episodes  {summary['episodes']}   frames {summary['frames']}   fps {summary['fps']}   "
        f"mean length {summary['episode_length_mean']:.1f} frames",
        f"tasks     {summary['tasks']}",
        f"success   {summary['success_rate']:.1%} of episodes   terminated early "
        f"{summary['terminated_rate']:.1%}",
        f"mean articulation  {summary['mean_articulation']:.4g} {summary['articulation_unit']}",
        "features:",
    ]
    lines += [f"  {name:28s} {desc}" for name, desc in summary["features"].items()]
    return "\n".join(lines)
