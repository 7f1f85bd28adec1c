"""`mcaframe bench kernel`: the plan and the hand loop compute the same; JSON shape.

No timing assertions: the machines are shared.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from mcaframe.bench import kernel
from mcaframe.bench.kernel_workloads import build_tree, hand_loop
from mcaframe.cli import main


def test_json_has_both_shapes_and_positive_times(capsys):
    assert main(["bench", "kernel", "--n", "10", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {row["shape"] for row in rows} == {"chain", "tree"}
    for row in rows:
        assert row["plan_us"] > 0 and row["hand_us"] > 0
        assert row["ratio"] == pytest.approx(row["plan_us"] / row["hand_us"], rel=1e-2)


def test_hand_loop_reproduces_the_plan_from_zeroed_memory():
    group, order = build_tree(9)
    plan = group.compile()
    plan.cycle()
    expected = [module.so.copy() for module, _ in order]
    top = order[-1][0]
    assert top.so.tolist() == [5.0] * 7  # the sum of the five sources of ones
    plan.buffer[:] = 0.0
    hand_loop(order, plan.buffer)()
    for want, (module, _) in zip(expected, order, strict=True):
        np.testing.assert_array_equal(module.so, want)


def test_a_hand_loop_that_skips_work_is_refused(monkeypatch):
    monkeypatch.setattr(kernel, "hand_loop", lambda order, buffer: lambda: None)
    with pytest.raises(AssertionError, match="disagree"):
        kernel.measure("chain", 5, rounds=1, budget_s=0.001)
