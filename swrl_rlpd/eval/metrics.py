"""The paper's evaluation metrics, per episode and aggregated over a case set.

- Articulated joint position: how far the object joint moved during the episode (final joint
  position minus the position at reset), in degrees for revolute joints and metres for prismatic
  ones. The env's sign convention makes the opening direction positive.
- RMP (Relative Articulated Percentage): (theta - theta_manual) / theta_manual * 100 per case,
  against Manual on the same case, clipped to [-100, 100] (the paper clips to damp outliers), then
  averaged. Where Manual did not move at all (theta_manual == 0) a case counts +100 if the method
  moved forward, -100 if it moved backward, 0 if it did not move either.
- Yoshikawa manipulability sqrt(det(J J^T)) along the motion: mean and minimum per episode; the
  trace itself is kept for the plots.
- Termination reason and episode time (policy steps times the policy period).
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

RMP_CLIP = 100.0


def to_report_units(value: float, prismatic: bool) -> float:
    """Joint position in the report's unit: metres stay metres, radians become degrees."""
    return float(value) if prismatic else math.degrees(float(value))


def episode_metrics(
    joint_pos: np.ndarray,
    manipulability: np.ndarray,
    termination: str,
    policy_dt: float,
    prismatic: bool,
    return_sk: float,
    return_sr: float,
) -> dict:
    """Metrics of one episode from its per-step traces (index 0 = the state at reset)."""
    joint_pos = np.asarray(joint_pos, dtype=float)
    manipulability = np.asarray(manipulability, dtype=float)
    if joint_pos.ndim != 1 or joint_pos.size < 1:
        raise ValueError(f"joint_pos must be a non-empty 1-D trace, got shape {joint_pos.shape}")
    steps = joint_pos.size - 1
    return {
        "articulated": to_report_units(joint_pos[-1] - joint_pos[0], prismatic),
        "final_joint_pos": to_report_units(joint_pos[-1], prismatic),
        "manipulability_mean": float(manipulability.mean()) if manipulability.size else float("nan"),
        "manipulability_min": float(manipulability.min()) if manipulability.size else float("nan"),
        "termination": termination,
        "steps": int(steps),
        "episode_time_s": steps * float(policy_dt),
        "return_sk": float(return_sk),
        "return_sr": float(return_sr),
    }


def rmp(theta: np.ndarray, theta_manual: np.ndarray) -> np.ndarray:
    """Per-case RMP in %, clipped to [-100, 100]; see the module docstring for theta_manual == 0."""
    theta = np.asarray(theta, dtype=float)
    theta_manual = np.asarray(theta_manual, dtype=float)
    if theta.shape != theta_manual.shape:
        raise ValueError(
            f"RMP needs one Manual result per case: {theta.shape} method results vs "
            f"{theta_manual.shape} Manual results"
        )
    safe = np.where(theta_manual == 0.0, 1.0, theta_manual)
    relative = (theta - theta_manual) / np.abs(safe) * 100.0
    relative = np.where(theta_manual == 0.0, np.sign(theta) * RMP_CLIP, relative)
    return np.clip(relative, -RMP_CLIP, RMP_CLIP)


def aggregate(per_case: list[dict], manual_per_case: list[dict] | None = None) -> dict:
    """Means over the case set; RMP when Manual's results on the same cases are given."""
    if not per_case:
        raise ValueError("aggregate needs at least one evaluated case")
    theta = np.array([c["articulated"] for c in per_case])
    manipulability = np.array([c["manipulability_mean"] for c in per_case], dtype=float)
    summary = {
        "n_cases": len(per_case),
        "articulated_mean": float(theta.mean()),
        "articulated_std": float(theta.std()),
        # NaN where no case has one (every planning attempt failed), without numpy's empty-mean warning
        "manipulability_mean": float(np.nanmean(manipulability)) if np.isfinite(manipulability).any() else float("nan"),
        "episode_time_mean_s": float(np.mean([c["episode_time_s"] for c in per_case])),
        "return_sk_mean": float(np.mean([c["return_sk"] for c in per_case])),
        "return_sr_mean": float(np.mean([c["return_sr"] for c in per_case])),
        "terminations": dict(Counter(c["termination"] for c in per_case)),
    }
    if manual_per_case is not None:
        theta_manual = np.array([c["articulated"] for c in manual_per_case])
        summary["rmp_mean"] = float(rmp(theta, theta_manual).mean())
    return summary
