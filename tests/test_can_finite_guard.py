"""NaN from a controller never reaches a CAN joint board: the kernel's finite guard holds the
JointDriver's last finite setpoint (and its enable), raises the event and names the module."""

from __future__ import annotations

import itertools

import numpy as np

from mcaframe import Group, Module
from mcaframe.executor import Executor
from mcaframe.modules.can import FaultKind, FrameCapture, JointDriver, joint_layout, protocol

_channels = itertools.count()
JOINTS = ("shoulder", "elbow")
BAD_FROM, BAD_UNTIL = 20, 30  # cycles in which the controller outputs NaN


class Controller(Module):
    """Ramps both joints to 0.3 rad and enables; NaN in every output for a few cycles (an IK
    solver dividing by zero, say)."""

    controller_outputs = tuple(f"q_{j}" for j in JOINTS) + ("enable",)

    def control(self):
        cycle = self.time.cycle
        if BAD_FROM <= cycle < BAD_UNTIL:
            self.co[:] = np.nan
        else:
            self.co[:2] = min(0.3, 0.02 * cycle)
            self.co[2] = 1.0


def build(capture):
    root = Group("robot")
    arm = root.add(Group("arm"))
    controller = arm.add(Controller("ik"))
    driver = arm.add(JointDriver("driver", joint_layout(list(JOINTS), 2),
                                 channel=f"guard-test-{next(_channels)}",
                                 frame_listeners=[capture]))
    arm.control_edge(controller, driver)
    return root, driver


def setpoints(frame) -> list[float]:
    raw = protocol.setpoint_struct(len(JOINTS)).unpack(frame.data)
    return [raw[4 * k] * protocol.POSITION_SCALE for k in range(len(JOINTS))]


def test_nan_from_a_controller_never_reaches_the_boards():
    capture = FrameCapture()
    root, driver = build(capture)
    boards_seen = []

    class WatchBoards:
        def on_cycle(self, partition, t):
            boards = driver.boards
            boards_seen.append([boards.joint(j).setpoint for j in JOINTS])

        def close(self):
            pass

    result = Executor(root.compile(), 100.0, observers=[WatchBoards()],
                      print_table=False, log=lambda line: None).run(cycles=40)
    sent = [f for f in capture.frames if not f.rx
            and f.arbitration_id == protocol.SETPOINT_BASE + driver.joints[0].board]
    assert len(sent) == 40
    # cycles 15..19 command 0.3; 20..29 send NaN; the boards keep getting 0.3, within the
    # protocol's position resolution
    values = np.array([setpoints(f) for f in sent])
    assert np.all(np.isfinite(values))
    assert np.allclose(values[15:], 0.3, atol=protocol.POSITION_SCALE)
    # the boards take a frame in at their next step (the driver's next sense pass)
    assert np.allclose(np.array(boards_seen[16:]), 0.3, atol=protocol.POSITION_SCALE)
    # the NaN enable was held too: no DISABLE went out while the controller misbehaved
    commands = [protocol.decode_command(f.data) for f in capture.frames
                if not f.rx and f.arbitration_id == protocol.COMMAND_ID]
    assert (protocol.Command.DISABLE, 0) not in commands[:-1]  # only stop()'s, at the end
    assert commands[-1] == (protocol.Command.DISABLE, 0)
    # the driver never saw a non-finite setpoint: its own fallback did not have to act
    assert not [e for e in driver.events if e.kind == FaultKind.BAD_SETPOINT]
    # the run reports the guard, naming the guarded driver and the module that produced NaN
    assert result.exit_code == 1
    assert [(r["module"], r["element"], r["count"], r["first_cycle"], r["producer_module"])
            for r in result.held] == [
        ("robot/arm/driver", "q_shoulder", 10, BAD_FROM, "robot/arm/ik"),
        ("robot/arm/driver", "q_elbow", 10, BAD_FROM, "robot/arm/ik"),
        ("robot/arm/driver", "enable", 10, BAD_FROM, "robot/arm/ik")]
    assert result.held[0]["producer"] == "robot/arm/ik.co.q_shoulder"
