"""`mcaframe bench can` measures both board timings on a healthy bus (its numbers are the
benchmark's business; here: it runs, and the boards' CPU is kept apart from the driver's)."""

from mcaframe.modules.can.bench import measure


def test_step_mode_runs_and_times_the_boards_apart():
    result = measure(joints=3, cycles=30, board_timing="step")
    assert result["missing_replies"] == 0
    assert result["board_cpu_us"] > 0.0
    assert result["cpu_us_per_joint"] > 0.0
