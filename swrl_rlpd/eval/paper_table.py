"""The paper's Table I (simulation): average articulated joint position and RMP against Manual.

Values are printed beside ours in the report. Units: degrees for the revolute objects, metres for
the drawer. The paper prints no RMP for Manual (it is 0 % by definition) and none for the lever
valve's Manual entry either; `None` marks a missing RMP.
"""

from __future__ import annotations

# The report's row order, as in the paper (the column order is swrl_rlpd.methods.TABLE_I_NAMES).
OBJECTS = ("handwheel", "lever", "door", "drawer")
OBJECT_TITLES = {
    "handwheel": "handwheel valve",
    "lever": "lever handle valve",
    "door": "door",
    "drawer": "drawer",
}

# The paper's CBiRRT comparison (section "Comparison with Planning Method"), 10 planning attempts
# each: the valve-turning task (the paper does not say which valve; we compare the handwheel) and the
# door. Its SwRL figures there (valve 272.2 deg, RMP 168.1 %) differ from Table I's.
PAPER_PLANNING: dict[str, dict[str, float]] = {
    "handwheel": {"articulated": 297.9, "rmp": 193.8, "planning_time_s": 380.56},
    "door": {"articulated": 32.0, "rmp": -12.8, "planning_time_s": 0.42},
}

# object -> method -> (average articulated joint position, RMP in %)
PAPER_TABLE_I: dict[str, dict[str, tuple[float, float | None]]] = {
    "handwheel": {
        "swrl": (258.6, 31.5),
        "manual": (202.6, 0.0),
        "swrl-sr": (217.7, 15.4),
        "swrl-sk": (232.2, 21.3),
        "vanilla": (31.78, -79.3),
        "bc": (214.6, 13.3),
    },
    "lever": {
        "swrl": (173.3, 17.6),
        "manual": (159.8, 0.0),
        "swrl-sr": (170.4, 11.8),
        "swrl-sk": (155.8, 2.7),
        "vanilla": (99.0, -30.0),
        "bc": (129.3, -2.8),
    },
    "door": {
        "swrl": (41.3, 26.3),
        "manual": (36.7, 0.0),
        "swrl-sr": (44.7, 36.8),
        "swrl-sk": (32.1, -1.7),
        "vanilla": (9.16, -71.9),
        "bc": (33.2, 1.7),
    },
    "drawer": {
        "swrl": (0.503, 67.5),
        "manual": (0.30, 0.0),
        "swrl-sr": (0.098, -67.3),
        "swrl-sk": (0.314, 4.67),
        "vanilla": (0.227, -24.3),
        "bc": (0.169, -43.67),
    },
}
