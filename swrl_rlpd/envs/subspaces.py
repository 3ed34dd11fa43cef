"""Task-space decomposition T = S_K + S_G + S_R, derived from an object's declaration by one rule.

Components are indexed in {O} order (x, y, z, gamma, beta, alpha) = translations along and rotations
about x, y, z. With n the approach direction, c the finger-closing direction and a = n x c the bar
axis of the handle (all along {O} axes):
- S_K (force): the joint's motion, {x, y} for a revolute joint, {z} for a prismatic one;
- S_G (motion, planned from geometry): of the rest, what the grasp fixes: translation along n and
  along c, rotation about n;
- S_R (motion, from the S_R-policy): of the rest, what the grasp leaves free: translation along a,
  rotations about a and about c.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swrl_rlpd.envs.objects import Handle

AXES = ("x", "y", "z", "gamma", "beta", "alpha")
ROTATION = 3  # AXES[3 + i] is the rotation about {O} axis i


@dataclass(frozen=True)
class Subspaces:
    kinematic: tuple[int, ...]
    geometric: tuple[int, ...]
    redundant: tuple[int, ...]
    # the handle's approach / closing / bar axes as {O} axis indices
    approach_axis: int
    closing_axis: int
    bar_axis: int

    @property
    def selection(self) -> np.ndarray:
        """Diagonal of S in {O} order: 1 = motion (S_G, S_R), 0 = force (S_K)."""
        s = np.ones(6)
        s[list(self.kinematic)] = 0.0
        return s

    @property
    def n_redundant(self) -> int:
        return len(self.redundant)

    def names(self, indices: tuple[int, ...]) -> tuple[str, ...]:
        return tuple(AXES[i] for i in indices)

    def describe(self) -> dict[str, tuple[str, ...]]:
        return {
            "S_K": self.names(self.kinematic),
            "S_G": self.names(self.geometric),
            "S_R": self.names(self.redundant),
        }


def _axis_index(name: str, vector) -> tuple[int, float]:
    v = np.asarray(vector, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) < 1e-9:
        raise ValueError(f"handle {name} must be a finite non-zero 3-vector in {{O}}, got {vector!r}")
    v = v / np.linalg.norm(v)
    i = int(np.argmax(np.abs(v)))
    if abs(v[i]) < 1.0 - 1e-6:
        raise ValueError(f"handle {name} {vector!r} must lie along an axis of {{O}} (declare the object so it does)")
    return i, float(np.sign(v[i]))


def decompose(joint_type: str, handle: Handle) -> Subspaces:
    """The S_K / S_G / S_R split of an object with this joint type ("hinge" or "slide") and handle."""
    if joint_type == "hinge":
        kinematic = {0, 1}
    elif joint_type == "slide":
        kinematic = {2}
    else:
        raise ValueError(f"joint_type must be 'hinge' or 'slide', got {joint_type!r}")
    n, _ = _axis_index("approach", handle.approach)
    c, _ = _axis_index("closing", handle.closing)
    if n == c:
        raise ValueError(f"handle approach {handle.approach} and closing {handle.closing} must be orthogonal")
    a = 3 - n - c
    fixed_by_grasp = {n, c, ROTATION + n}
    free_in_grasp = {a, ROTATION + a, ROTATION + c}
    return Subspaces(
        kinematic=tuple(sorted(kinematic)),
        geometric=tuple(sorted(fixed_by_grasp - kinematic)),
        redundant=tuple(sorted(free_in_grasp - kinematic)),
        approach_axis=n,
        closing_axis=c,
        bar_axis=a,
    )
