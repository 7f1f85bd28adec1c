"""An overrun escalation brings the CAN boards to their safe state: JointDriver.safe_state()
sends DISABLE in the escalating cycle, before the run stops (simulated clock, charged work)."""

from __future__ import annotations

import itertools

from mcaframe import Group, Module
from mcaframe.executor import Escalate, Executor, SimClock
from mcaframe.modules.can import FrameCapture, JointDriver, joint_layout, protocol

_channels = itertools.count()
JOINTS = ("shoulder", "elbow")
SLOW_FROM = 20  # from this cycle on the planner takes 15 ms per 10 ms cycle


class Planner(Module):
    """Enables the driver and holds a pose; from SLOW_FROM on it overruns every cycle."""

    controller_outputs = tuple(f"q_{j}" for j in JOINTS) + ("enable",)

    def __init__(self, name, clock):
        super().__init__(name)
        self.clock = clock

    def control(self):
        self.co[:] = (0.1, 0.1, 1.0)
        if self.time.cycle >= SLOW_FROM:
            self.clock.sleep(0.015)


def test_escalation_disables_the_boards_in_the_escalating_cycle():
    clock = SimClock()
    capture = FrameCapture()
    root = Group("robot")
    arm = root.add(Group("arm"))
    planner = arm.add(Planner("planner", clock))
    driver = arm.add(JointDriver("driver", joint_layout(list(JOINTS), 2),
                                 channel=f"escalation-test-{next(_channels)}",
                                 frame_listeners=[capture]))
    arm.control_edge(planner, driver)
    lines = []
    result = Executor(root.compile(), 100.0, clock=clock, log=lines.append,
                      overrun=Escalate(overruns=3, window=10)).run(cycles=200)
    assert result.exit_code == 1 and "too many overruns" in result.reason
    (escalation,) = result.escalations
    # overruns in cycles 20, 21, 22 (skip scheduling drops a slot after each): the third one
    # escalates
    assert escalation.startswith("container 'main': escalate (stop after 3 overruns in 10 "
                                 "cycles) triggered at cycle 22: safe_state() called on "
                                 "robot/arm/driver, robot/arm/planner, robot/arm")
    disables = [f for f in capture.frames
                if not f.rx and f.arbitration_id == protocol.COMMAND_ID
                and protocol.decode_command(f.data) == (protocol.Command.DISABLE, 0)]
    # one from safe_state() in the escalating cycle, one from the stop hook after it
    assert len(disables) == 2
    escalating_cycle_time = disables[0].timestamp
    setpoints_after = [f for f in capture.frames if not f.rx
                       and f.arbitration_id > protocol.SETPOINT_BASE
                       and f.timestamp > escalating_cycle_time]
    assert setpoints_after == []  # the run stopped: no setpoint followed the DISABLE
    assert capture.frames[-1].data == disables[-1].data
