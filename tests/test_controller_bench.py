"""The controller benchmark runs and reports consistent figures (speed itself is never asserted)."""

import math

from swrl_rlpd.bench import controller


def test_bench_reports_all_rates_and_consistent_ratios():
    result = controller.run(quick=True)
    rates = ("physics_steps_per_s", "cpp_controller_steps_per_s", "numpy_controller_steps_per_s")
    for key in rates + ("cpp_overhead_ratio", "cpp_vs_numpy_speedup"):
        assert math.isfinite(result[key]) and result[key] > 0, key
