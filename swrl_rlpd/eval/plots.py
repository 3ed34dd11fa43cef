"""The report's PNG figures (matplotlib, Agg backend: no display needed).

- training returns: R_SK (left axis) and R_SR (right axis) per episode for SwRL and vanilla RL, as
  in the paper's "episode return during training" figure;
- manipulability against the object joint position for SwRL and Manual (binned mean over cases);
- a snapshot of the final pose of one case per object, where an OpenGL backend exists.
"""

from __future__ import annotations

import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SMOOTH_EPISODES = 10


def read_train_log(path: str | Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    return {key: np.array([float(r[key]) for r in rows]) for key in ("env_step", "return_sk", "return_sr")}


def _smooth(values: np.ndarray) -> np.ndarray:
    width = min(SMOOTH_EPISODES, len(values))
    return np.convolve(values, np.ones(width) / width, mode="valid") if width else values


def training_returns(logs: dict[str, dict[str, np.ndarray]], title: str, path: Path) -> None:
    """`logs`: label ("SwRL", "RL") -> train log columns. Moving average over SMOOTH_EPISODES."""
    fig, left = plt.subplots(figsize=(7, 4))
    right = left.twinx()
    for i, (label, log) in enumerate(logs.items()):
        steps = log["env_step"][len(log["env_step"]) - len(_smooth(log["return_sk"])):]
        left.plot(steps, _smooth(log["return_sk"]), color=f"C{2 * i}", label=f"{label} (S_K)")
        right.plot(steps, _smooth(log["return_sr"]), color=f"C{2 * i + 1}", ls="--", label=f"{label} (S_R)")
    left.set_xlabel("env steps")
    left.set_ylabel("episode return R_SK")
    right.set_ylabel("episode return R_SR")
    handles = left.get_legend_handles_labels()[0] + right.get_legend_handles_labels()[0]
    left.legend(handles, [h.get_label() for h in handles], loc="upper left", fontsize=8)
    left.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def binned_mean(traces: list[dict], n_bins: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Mean manipulability per bin of object joint position (relative to reset) over all cases."""
    pos = np.concatenate([np.asarray(t["joint_pos"]) - t["joint_pos"][0] for t in traces])
    manip = np.concatenate([np.asarray(t["manipulability"]) for t in traces])
    edges = np.linspace(pos.min(), pos.max() + 1e-12, n_bins + 1)
    which = np.clip(np.digitize(pos, edges) - 1, 0, n_bins - 1)
    centres, means = [], []
    for b in range(n_bins):
        if np.any(which == b):
            centres.append(0.5 * (edges[b] + edges[b + 1]))
            means.append(manip[which == b].mean())
    return np.array(centres), np.array(means)


def manipulability(traces_by_method: dict[str, list[dict]], prismatic: bool, title: str, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, traces in traces_by_method.items():
        x, y = binned_mean(traces)
        ax.plot(x if prismatic else np.degrees(x), y, marker=".", label=label)
    ax.set_xlabel("object joint position [m]" if prismatic else "object joint position [deg]")
    ax.set_ylabel("manipulability sqrt(det(J J^T))")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def snapshot(image: np.ndarray, title: str, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(5, 5 * image.shape[0] / image.shape[1]))
    ax.imshow(image)
    ax.set_axis_off()
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

