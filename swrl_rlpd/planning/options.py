"""What a CBiRRT evaluation is asked for, shared by `swrl-rlpd plan`, `eval --method cbirrt` and
`compare --methods ...,cbirrt`. This module does not import OMPL (the `planning` extra), so those
commands build their flags and check their input without it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Optional


@dataclasses.dataclass
class PlanOptions:
    attempts: int = dataclasses.field(default=10, metadata={"help": "planning attempts per case"})
    time_limit: float = dataclasses.field(default=60.0, metadata={"help": "seconds of planning per attempt"})
    target: Optional[float] = dataclasses.field(
        default=None,
        metadata={"help": "goal: the object joint this far past its start (deg, or m for the drawer); "
                  "default: as far as an IK continuation along the joint reaches"},
    )
    simplify_time: float = dataclasses.field(
        default=1.0, metadata={"help": "seconds of path simplification after a solution (0: none)"}
    )

    def __post_init__(self):
        if self.attempts < 1:
            raise ValueError(f"--attempts must be >= 1, got {self.attempts}")
        if not (self.time_limit > 0 and math.isfinite(self.time_limit)):
            raise ValueError(f"--time-limit must be a finite number of seconds > 0, got {self.time_limit}")
        if self.target is not None and not (self.target > 0 and math.isfinite(self.target)):
            raise ValueError(f"--target must be > 0 (deg, or m for the drawer), got {self.target}")
        if not (self.simplify_time >= 0 and math.isfinite(self.simplify_time)):
            raise ValueError(f"--simplify-time must be >= 0 s, got {self.simplify_time}")

