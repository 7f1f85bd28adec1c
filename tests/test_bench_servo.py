"""`mcaframe bench servo`: both plans agree, small arms are not batched; no timing asserts."""

from __future__ import annotations

import json

from mcaframe.cli import main
from mcaframe.groups import example_bench


def test_small_arms_run_alone_and_larger_ones_batch_three_levels():
    small, large = example_bench.measure(2, rounds=1, calls=5), example_bench.measure(6, 1, 5)
    assert small["batches"] == 0
    assert large["batches"] == 3  # filter and PD sensing, PD control
    assert large["batched_us"] > 0 and large["alone_us"] > 0


def test_cli_json(capsys):
    assert main(["bench", "servo", "--joints", "5", "--json"]) == 0
    (case,) = json.loads(capsys.readouterr().out)
    assert case["joints"] == 5 and case["batches"] == 3
    assert abs(case["ratio"] - case["batched_us"] / case["alone_us"]) < 1e-2
