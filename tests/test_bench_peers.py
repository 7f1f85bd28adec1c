"""`mcaframe bench peers`: every framework computes mcaframe's numbers; skips are clean; JSON shape.

No timing assertions: the machines are shared. Expected numbers are written out here, not taken
from the benchmark's own reference functions.
"""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

from mcaframe.bench import peers
from mcaframe.bench.peer_workloads import robot_spec
from mcaframe.cli import main

ALL = peers.FRAMEWORKS + peers.EXTRAS


def _available(framework: str) -> bool:
    module = peers.peer_module(framework)
    return all(importlib.util.find_spec(r) is not None for r in module.REQUIRES)


def _chain_expected() -> np.ndarray:
    # source 1..7, three gains 1 + 1e-3 * ((k % 5) - 2) + 1e-4 for k = 0, 1, 2
    return np.arange(1.0, 8.0) * 0.9981 * 0.9991 * 1.0001


def _robot_expected(steps: int) -> np.ndarray:
    spec = robot_spec()
    out = []
    for arm in spec.arms:
        q, qd, f = arm.q0.copy(), np.zeros(7), np.zeros(14)
        for _ in range(steps):
            f = 0.8 * f + 0.2 * np.concatenate([q, qd])
            u = arm.kc @ (arm.target - arm.a @ f[:7])
            q, qd = q + 0.001 * u, u
        out.append(q)
    return np.array(out)


def test_mcaframe_computes_the_workloads():
    chain = peers.build("mcaframe", "chain", 3, robot_spec())
    chain.run(2)
    np.testing.assert_allclose(chain.result(), _chain_expected(), rtol=1e-12)
    robot = peers.build("mcaframe", "robot", 5, robot_spec())
    robot.run(3)
    np.testing.assert_allclose(robot.result(), _robot_expected(3), rtol=1e-9)
    assert not np.allclose(_robot_expected(3), _robot_expected(2))  # the check can fail


# Only installed peers are collected (the `bench` extra is optional and CI does not install
# it); missing ones are covered by the test of the skip line below, not counted as skips.
@pytest.mark.parametrize("framework", [f for f in ALL if f != "mcaframe" and _available(f)])
@pytest.mark.parametrize("workload", ["chain", "robot"])
def test_every_available_framework_matches_mcaframe(framework, workload):
    spec = robot_spec()
    n = 3 if workload == "chain" else len(spec.arms)
    case = peers.build(framework, workload, n, spec)
    if case is None:
        assert framework == "mcaframe-batched" and workload == "chain"
        return
    reference = peers.build("mcaframe", workload, n, spec)
    steps = 4
    case.run(steps)
    reference.run(steps)
    np.testing.assert_allclose(case.result(), reference.result(), rtol=1e-9, atol=1e-12)


def test_batched_case_really_batches_the_arms_and_the_plain_case_does_not():
    batched = peers.build("mcaframe-batched", "robot", 5, robot_spec())
    found = {(b["phase"], b["class"], len(b["modules"]))
             for b in batched.plan.partitions["main"].describe_batches()}
    assert found == {("sense", "ArmDriver", 5), ("sense", "ArmFilter", 5),
                     ("sense", "ArmKinematics", 5), ("control", "ArmController", 5),
                     ("control", "ArmDriver", 5)}
    plain = peers.build("mcaframe", "robot", 5, robot_spec())
    assert plain.plan.partitions["main"].describe_batches() == []


def _run(capsys, *argv):
    code = main(["bench", "peers", "--n", "3", "--rounds", "2", "--budget-ms", "0.5", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_missing_peer_is_skipped_with_an_install_hint(monkeypatch, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "bdsim" else real(name, *a))
    code, out, err = _run(capsys, "--frameworks", "mcaframe,bdsim", "--workloads", "chain")
    assert code == 0
    assert "bdsim: skipped, 'bdsim' is not installed (pip install 'mcaframe[bench]'" in out
    assert "Traceback" not in out + err
    assert any(line.split()[:3] == ["chain", "3", "mcaframe"] for line in out.splitlines())
    assert not any(line.split()[2:3] == ["bdsim"] for line in out.splitlines())


def test_broken_or_wrong_peer_is_reported_not_timed(monkeypatch, capsys):
    hand = peers.peer_module("hand-loop")
    numpy_peer = peers.peer_module("numpy")

    def broken(n):
        raise RuntimeError("no such block")

    class Wrong:
        def run(self, steps):
            pass

        def result(self):
            return np.zeros(7)

    monkeypatch.setattr(hand, "build_chain", broken)
    monkeypatch.setattr(numpy_peer, "build_chain", lambda n: Wrong())
    code, out, err = _run(capsys, "--frameworks", "hand-loop,numpy", "--workloads", "chain")
    assert code == 0
    assert "hand-loop: skipped chain N=3, it failed: RuntimeError: no such block" in out
    assert "numpy: skipped chain N=3, its numbers differ from mcaframe's" in out
    assert "Traceback" not in out + err


def test_json_shape(capsys):
    code, out, _ = _run(capsys, "--json", "--frameworks", "mcaframe,hand-loop,numpy")
    assert code == 0
    rows = json.loads(out)
    assert {(r["workload"], r["framework"]) for r in rows} == {
        (w, f) for w in ("chain", "robot") for f in ("mcaframe", "hand-loop", "numpy")}
    code, out, _ = _run(capsys, "--json", "--frameworks", "hand-loop", "--batched")
    assert code == 0
    assert {(r["workload"], r["framework"]) for r in json.loads(out)} == {
        ("chain", "mcaframe"), ("chain", "hand-loop"),
        ("robot", "mcaframe"), ("robot", "hand-loop"), ("robot", "mcaframe-batched")}
    for row in rows:
        assert {"workload", "n", "framework", "us_per_step", "ratio_to_mcaframe"} <= set(row)
        assert row["framework"] in ALL
        assert row["us_per_step"] > 0
        assert row["n"] == (3 if row["workload"] == "chain" else 5)
        if row["framework"] == "mcaframe":
            assert row["ratio_to_mcaframe"] == 1.0


def test_bad_arguments_are_user_errors(capsys):
    code, _, err = _run(capsys, "--frameworks", "simulink")
    assert code == 1
    assert "simulink" in err and "choose from" in err
    assert main(["bench", "peers", "--n", "ten"]) == 1
