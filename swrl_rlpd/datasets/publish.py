"""`swrl-rlpd dataset publish PATH --repo-id USER/NAME`: push a dataset to the Hugging Face Hub.

The upload is lerobot's `push_to_hub` (files, a dataset card, the `v3.0` tag). The card says what
the task is, which env and version produced the data and how it was collected. `--dry-run` only
lists the files that would go up and prints the card, without touching the network.
"""

from __future__ import annotations

import fnmatch
from pathlib import Path

from swrl_rlpd.datasets import lerobot_io
from swrl_rlpd.datasets.info import dataset_summary

# What lerobot's push_to_hub leaves out of the upload (it ignores the images/ folder).
IGNORED = ("images/*",)
TAGS = ["swrl-rlpd", "fr3", "mujoco", "articulated-objects"]
MANUAL_RULE = (
    ", the paper's Manual baseline: S_R held at the initial grasp pose, the force stepped by the "
    "object's velocity band and cut near the joint limits"
)
TILTED_RULE = (
    ", exploratory demonstrations: the S_R rotations held at a tilt drawn per episode, the force "
    "stepped by the object's velocity band"
)


def controller_description(controller: str) -> str:
    if controller.endswith("ManualPolicy"):
        return MANUAL_RULE
    return TILTED_RULE if ".TiltedDemonstrator(" in controller else ""


def files_to_upload(root: str | Path) -> list[str]:
    root = Path(root)
    files = sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())
    return [f for f in files if not any(fnmatch.fnmatch(f, pattern) for pattern in IGNORED)]


def card_description(root: str | Path) -> str:
    summary = dataset_summary(root)
    collection = lerobot_io.read_collection_meta(root)
    controller = str(collection.get("controller", "unknown"))
    commands = collection.get("commands") or [
        c for source in collection.get("merged_from", []) for c in source.get("commands", [])
    ]
    lines = [
        f"Demonstrations for **{', '.join(summary['tasks'])}** with a simulated Franka Research 3 "
        "and Franka Hand in MuJoCo, from the swrl-rlpd project (Subspace-wise Hybrid RL).",
        "",
        f"- Environment: `{summary['env_id']}` (swrl-rlpd {collection.get('env_version', 'unknown')}), "
        f"object `{summary['object']}`",
        f"- Collected with: `{controller}`" + controller_description(controller),
        f"- {summary['episodes']} episodes, {summary['frames']} frames at {summary['fps']} Hz; "
        f"success rate {summary['success_rate']:.1%}; mean articulation "
        f"{summary['mean_articulation']:.4g} {summary['articulation_unit']}",
        f"- Case parameters per frame (`case.params`): {collection.get('case_keys', 'see meta/info.json')}",
        "- Commands:",
        *[f"  - `{c}`" for c in commands],
    ]
    return "\n".join(lines)


def dataset_card(root: str | Path, repo_id: str, license: str):
    from lerobot.datasets.utils import create_lerobot_dataset_card

    return create_lerobot_dataset_card(
        tags=TAGS,
        dataset_info=lerobot_io.read_info(root),
        license=license,
        repo_id=repo_id,
        dataset_description=card_description(root),
    )


def publish(
    root: str | Path, repo_id: str, private: bool = False, license: str = "apache-2.0", dry_run: bool = False
) -> dict:
    """Push the dataset at `root` to `repo_id`; with `dry_run`, only report what would be pushed."""
    root = Path(root)
    if repo_id.count("/") != 1 or not all(repo_id.split("/")):
        raise ValueError(f"--repo-id {repo_id!r} must look like USER/NAME")
    lerobot_io.read_info(root)  # a clear error when root is not a dataset
    card = dataset_card(root, repo_id, license)
    plan = {
        "repo_id": repo_id,
        "private": private,
        "license": license,
        "files": files_to_upload(root),
        "card": str(card),
    }
    if dry_run:
        return plan
    import os

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    if os.environ.get("HF_HUB_OFFLINE", "0") not in ("", "0"):
        raise ConnectionError("publish needs the network, but HF_HUB_OFFLINE is set: unset it (or use --dry-run)")
    dataset = LeRobotDataset(repo_id, root=root)
    try:
        dataset.push_to_hub(
            tags=TAGS, license=license, private=private, dataset_description=card_description(root)
        )
    except Exception as err:  # noqa: BLE001 - the Hub client fails in many ways; one line says which
        raise ConnectionError(
            f"pushing {root} to {repo_id} failed ({type(err).__name__}: {err}); check the network and "
            "`huggingface-cli login`"
        ) from err
    return plan
