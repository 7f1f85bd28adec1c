"""Any recorded run carries its coordination net and every firing, not only the scenarios."""

from mcaframe import Group, Module
from mcaframe.coordination import CoordinationModule
from mcaframe.executor import Executor
from mcaframe.log import Recorder
from mcaframe.log import open as open_log
from mcaframe.petri import NetBuilder


class Pulse(Module):
    """Raises `start` at 0.05 s and `finish` at 0.12 s: two events for the net."""

    sensor_outputs = ("start", "finish")

    def sense(self):
        self.so[0] = 1.0 if self.time.now >= 0.05 else 0.0
        self.so[1] = 1.0 if self.time.now >= 0.12 else 0.0


def test_recorder_attaches_the_net_and_logs_each_firing(tmp_path):
    net = (NetBuilder("job")
           .place("ready", initial=1).place("busy")
           .transition("go", ["ready"], ["busy"], event="start")
           .transition("done", ["busy"], ["ready"], event="finish").build())
    root = Group("cell")
    pulse = root.add(Pulse("pulse"))
    coord = root.add(CoordinationModule("coord", net))
    root.sensor_edge(pulse, coord)
    plan = root.compile()
    path = tmp_path / "run.mcap"
    recorder = Recorder(str(path), plan)
    Executor(plan, 100.0, observers=[recorder], print_table=False).run(duration=0.3)
    log = open_log(str(path))
    assert "<pnml" in log.net_pnml and 'id="go"' in log.net_pnml
    firings = log.read_json("/cell/coord/firings")
    assert [f["transition"] for _, f in firings] == ["go", "done"]
    assert [round(t, 2) for t, _ in firings] == [0.05, 0.12]
    assert firings[0][1]["event"] == "start"
    assert log.firings() == 2
