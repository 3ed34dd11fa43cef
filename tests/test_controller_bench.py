"""The controller benchmark runs and reports consistent figures (speed itself is never asserted)."""

from swrl_rlpd.bench import controller


def test_bench_reports_all_rates_and_consistent_ratios():
    result = controller.run(quick=True)
    rates = ("physics_steps_per_s", "cpp_controller_steps_per_s", "numpy_controller_steps_per_s")
    for key in rates + ("cpp_overhead_ratio", "cpp_vs_numpy_speedup"):
        assert result[key] > 0
    assert abs(result["cpp_overhead_ratio"] - result["physics_steps_per_s"] / result["cpp_controller_steps_per_s"]) < 1e-9
    assert abs(result["cpp_vs_numpy_speedup"] - result["cpp_controller_steps_per_s"] / result["numpy_controller_steps_per_s"]) < 1e-9
