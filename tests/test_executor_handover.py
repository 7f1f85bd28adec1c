"""Multi-rate hand-over: 1 kHz + 100 Hz + 30 Hz containers in one plan.

The rule under test (documented in mcaframe/executor/executor.py): a consumer cycle sees the
producer's latest cycle that completed before it started, every element from that one cycle.
"""

import numpy as np

from mcaframe import Group, Module
from mcaframe.executor import Executor, RealtimeConfig

WIDTH = 7


class Stamp(Module):
    """Writes its own cycle number into every element: a torn vector would show two numbers."""

    def __init__(self, name, prefix):
        names = [f"{prefix}{i}" for i in range(WIDTH)]
        super().__init__(name, sensor_outputs=names)

    def sense(self):
        self.so[:] = self.time.cycle


class Watch(Module):
    """Records (own cycle, time, every input element) each cycle."""

    def __init__(self, name, inputs, prefix=None):
        outputs = [f"{prefix}{i}" for i in range(WIDTH)] if prefix else []
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=outputs)
        self.seen = []

    def sense(self):
        self.seen.append((self.time.cycle, self.time.now, self.si.copy()))
        if len(self.so):
            self.so[:] = self.time.cycle


def three_rate_plan():
    root = Group("robot")
    joint = root.add(Group("joint", container="joint"))
    stamp = joint.add(Stamp("stamp", "f"))
    joint.export("so", stamp)
    coord = root.add(Group("coord", container="coord"))
    fast_names = [f"f{i}" for i in range(WIDTH)]
    mid = coord.add(Watch("mid", fast_names, prefix="m"))
    coord.export("si", mid)
    coord.export("so", mid, names=[f"m{i}" for i in range(WIDTH)])
    vision = root.add(Group("vision", container="vision"))
    slow = vision.add(Watch("slow", fast_names + [f"m{i}" for i in range(WIDTH)]))
    vision.export("si", slow)
    root.sensor_edge(joint, coord)
    root.sensor_edge(joint, vision)
    root.sensor_edge(coord, vision)
    return root.compile(), mid, slow


RATES = {"joint": 1000.0, "coord": 100.0, "vision": 30.0}


def test_slow_containers_see_the_latest_complete_value():
    plan, mid, slow = three_rate_plan()
    assert list(plan.partitions) == ["joint", "coord", "vision"]
    Executor(plan, RATES, log=lambda line: None).run(duration=2.0)
    assert len(mid.seen) == 200 and len(slow.seen) == 60
    for cycle, now, si in mid.seen:
        # coord cycle at t = 10*cycle ms; the joint cycle at the same instant is declared
        # earlier, so it has completed: joint cycles 0..10*cycle done, the latest is 10*cycle.
        assert now == cycle / 100
        assert np.all(si == 10 * cycle)
    for cycle, now, si in slow.seen:
        assert now == (cycle * 1_000_000_000 // 30) / 1e9
        t_ns = cycle * 1_000_000_000 // 30
        latest_joint = t_ns // 1_000_000  # joint slots at k ms with k ms <= t
        latest_coord = t_ns // 10_000_000
        assert np.all(si[:WIDTH] == latest_joint), (cycle, si)
        assert np.all(si[WIDTH:] == latest_coord), (cycle, si)


def test_each_consumer_sees_one_producer_cycle_per_vector():
    """No torn vectors: within one fetched vector every element comes from the same cycle."""
    plan, mid, slow = three_rate_plan()
    Executor(plan, RATES, log=lambda line: None).run(duration=1.0)
    for watcher in (mid, slow):
        for _, _, si in watcher.seen:
            assert len(set(si[:WIDTH].tolist())) == 1
            assert len(set(si[WIDTH:].tolist())) <= 1


def test_real_threads_hand_over_whole_vectors():
    """Same plan on real threads (no timing asserted): values only grow and are never torn."""
    plan, mid, slow = three_rate_plan()
    executor = Executor(plan, RATES, clock="real", realtime=RealtimeConfig.off(),
                        log=lambda line: None, print_table=False)
    executor.run(duration=0.3)
    assert mid.seen and slow.seen
    for watcher in (mid, slow):
        previous = -1.0
        for _, _, si in watcher.seen:
            assert len(set(si[:WIDTH].tolist())) == 1
            assert si[0] >= previous
            previous = si[0]


def test_phased_grids_move_the_slow_containers_by_half_a_fast_period():
    """phases="auto": coord and vision wake 0.5 ms after the joint slots, under both clocks;
    a coord cycle then sees the joint cycle that started 0.5 ms before it, whatever the
    declaration order."""
    plan, mid, slow = three_rate_plan()
    lines = []
    Executor(plan, RATES, log=lines.append, phases="auto").run(duration=0.1)
    assert [round(now * 1e4, 6) for _, now, _ in mid.seen] == [5 + 100 * k for k in range(10)]
    for cycle, _, si in mid.seen:
        assert np.all(si == 10 * cycle)
    assert any("coord 100 Hz +500 us" in line for line in lines)


def test_phases_are_checked():
    import pytest

    from mcaframe.executor import ExecutorError

    plan, _, _ = three_rate_plan()
    with pytest.raises(ExecutorError, match=r"phase of container 'coord' must be in \[0, 0.01\)"):
        Executor(plan, RATES, phases={"coord": 0.02})
    with pytest.raises(ExecutorError, match="unknown containers"):
        Executor(plan, RATES, phases={"arm": 0.0})
