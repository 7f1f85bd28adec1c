"""Simulated boards on their own, talked to through a raw python-can bus as the PC would."""

import itertools
from dataclasses import replace

import can
import pytest

from mcaframe.modules.can import JointStatus, SimulatedBoards, joint_layout, protocol
from mcaframe.modules.can.frames import new_frame

_channels = itertools.count()


class Pc:
    """The PC side: a bus connection plus the frames it received, decoded."""

    def __init__(self, joints, **board_options):
        channel = f"test-boards-{next(_channels)}"
        self.joints = joints
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.boards = SimulatedBoards(joints, channel=channel, **board_options)
        self.seq = 0
        self.layout = {}  # node -> joint names in slot order
        for joint in sorted(joints, key=lambda j: (j.board, j.slot)):
            self.layout.setdefault(joint.board, []).append(joint.name)

    def send(self, arbitration_id, data):
        self.bus.send(new_frame(arbitration_id, data, fd=len(data) > 8))

    def command(self, command, node=0):
        self.send(protocol.COMMAND_ID, protocol.encode_command(command, node))

    def setpoints(self, targets, enable=True):
        """One SETPOINT frame per board that has a joint in `targets` (name -> q)."""
        for node, names in self.layout.items():
            if not any(name in targets for name in names):
                continue
            self.seq = (self.seq + 1) & 0xFF
            slots = [(targets.get(name, 0.0), 0.0, self.seq, enable) for name in names]
            self.send(protocol.setpoint_id(node), protocol.encode_setpoints(slots))

    def heartbeat(self):
        self.send(protocol.HEARTBEAT_ID, protocol.encode_heartbeat(0))

    def frames(self):
        out = []
        while (message := self.bus.recv(0.0)) is not None:
            out.append(message)
        return out

    def states(self):
        """joint name -> (q, dq, i, status, seq) from this batch's STATE frames."""
        out = {}
        for message in self.frames():
            node = message.arbitration_id - protocol.STATE_BASE
            if node in self.layout:
                names = self.layout[node]
                out.update(zip(names, protocol.decode_states(message.data, len(names)),
                               strict=True))
        return out

    def close(self):
        self.boards.close()
        self.bus.shutdown()


@pytest.fixture
def pc():
    rig = Pc(joint_layout(["a", "b", "c"], 2))
    yield rig
    rig.close()


def cycle(pc, targets, dt=0.01, enable=True):
    pc.heartbeat()
    pc.setpoints(targets, enable)
    pc.boards.advance(dt)
    return pc.states()


def test_each_setpoint_frame_is_answered_with_the_boards_state_echoing_seq(pc):
    pc.command(protocol.Command.ENABLE)
    states = cycle(pc, {"a": 0.0, "c": 0.0})
    assert set(states) == {"a", "b", "c"}
    # board 1 got seq-1, board 2 got seq: every slot echoes its own frame's seq
    assert [states[n][4] for n in "abc"] == [(pc.seq - 1) & 0x0F] * 2 + [pc.seq & 0x0F]
    assert all(s[3] == JointStatus.OK for s in states.values())


def test_disabled_board_brakes_and_says_so(pc):
    states = cycle(pc, {"a": 1.0})
    assert states["a"][3] == JointStatus.DISABLED
    for _ in range(20):
        states = cycle(pc, {"a": 1.0})
    assert pc.boards.joint("a").position == 0.0


def test_velocity_limit_holds_during_a_step(pc):
    pc.command(protocol.Command.ENABLE)
    v_max = pc.boards.joint("a").spec.velocity_limit
    peak = 0.0
    for _ in range(100):
        cycle(pc, {"a": 1.0, "b": 0.0, "c": 0.0})
        peak = max(peak, abs(pc.boards.joint("a").velocity))
    assert peak == pytest.approx(v_max, rel=1e-3)
    assert pc.boards.joint("a").position == pytest.approx(1.0, abs=1e-3)
    assert pc.boards.joint("b").position == 0.0


def test_lost_heartbeat_brakes_the_board_and_reports():
    rig = Pc(joint_layout(["a", "b", "c"], 2), heartbeat_timeout=0.05)
    try:
        rig.command(protocol.Command.ENABLE)
        cycle(rig, {"a": 1.0, "c": 1.0})
        cycle(rig, {"a": 1.0, "c": 1.0})
        assert rig.boards.joint("a").velocity > 0
        # the PC goes quiet: both boards must brake on their own
        rig.boards.advance(0.06)
        reports = {(m.arbitration_id - protocol.BOARD_STATUS_BASE,
                    protocol.decode_board_status(m.data).error) for m in rig.frames()
                   if m.arbitration_id > protocol.BOARD_STATUS_BASE}
        assert reports == {(1, JointStatus.HEARTBEAT_LOST), (2, JointStatus.HEARTBEAT_LOST)}
        assert rig.boards.joint("a").velocity == 0.0
        states = cycle(rig, {"a": 1.0, "b": 1.0, "c": 1.0})
        assert {a: s[3] for a, s in states.items()} == {a: JointStatus.HEARTBEAT_LOST
                                                        for a in "abc"}
        rig.command(protocol.Command.ENABLE)  # re-arming clears the latched fault
        states = cycle(rig, {"a": 1.0, "b": 1.0, "c": 1.0})
        assert all(s[3] == JointStatus.OK for s in states.values())
    finally:
        rig.close()


def test_position_limit_brakes_only_that_joint(pc):
    pc.command(protocol.Command.ENABLE)
    upper = pc.boards.joint("a").spec.upper
    for _ in range(300):
        states = cycle(pc, {"a": upper + 0.5, "b": 0.3, "c": 0.0})
    assert states["a"][3] == JointStatus.POSITION_LIMIT
    assert states["b"][3] == JointStatus.OK and states["b"][0] == pytest.approx(0.3, abs=1e-3)
    assert upper <= pc.boards.joint("a").position <= upper + 0.01
    assert pc.boards.board(1).last_error == JointStatus.POSITION_LIMIT


def test_sustained_overcurrent_brakes_and_reports():
    joints = [replace(j, overcurrent_time=0.05) for j in joint_layout(["a", "b"], 2)]
    rig = Pc(joints)
    try:
        rig.command(protocol.Command.ENABLE)
        load = rig.boards.joint("a")
        load.load = 0.8 * load.spec.torque_limit  # holding it needs more than the continuous
        statuses = []
        for _ in range(20):
            statuses.append(cycle(rig, {"a": 0.0, "b": 0.0})["a"][3])
        assert statuses[0] == JointStatus.OK
        assert statuses[-1] == JointStatus.OVERCURRENT
        first = statuses.index(JointStatus.OVERCURRENT)
        assert 5 <= first <= 8  # 50 ms of overcurrent at 10 ms per cycle, plus the reply lag
        assert rig.boards.joint("b").status == JointStatus.OK
    finally:
        rig.close()


def test_reset_command_makes_the_board_boot_silently_then_announce(pc):
    pc.command(protocol.Command.ENABLE)
    cycle(pc, {"a": 0.0, "c": 0.0})
    pc.command(protocol.Command.RESET, node=1)
    states = cycle(pc, {"a": 0.0, "c": 0.0}, dt=0.01)
    assert set(states) == {"c"}  # board 1 (a, b) is booting and silent
    pc.boards.advance(0.02)
    boots = [protocol.decode_board_status(m.data) for m in pc.frames()
             if m.arbitration_id == protocol.board_status_id(1)]
    assert [b.state for b in boots] == [protocol.BoardState.BOOT]
    states = cycle(pc, {"a": 0.0, "c": 0.0})
    assert states["a"][3] == JointStatus.DISABLED and states["c"][3] == JointStatus.OK


def test_malformed_setpoints_are_ignored_and_counted(pc):
    pc.command(protocol.Command.ENABLE)
    pc.send(protocol.setpoint_id(1), bytes(8))  # board 1 has 2 joints: 16 bytes
    pc.boards.advance(0.01)
    assert pc.states() == {}
    assert pc.boards.board(1).bad_frames == 1


def test_simulated_time_is_deterministic():
    def run():
        rig = Pc(joint_layout(["a", "b", "c"], 2))
        try:
            rig.command(protocol.Command.ENABLE)
            trace = []
            for k in range(80):
                states = cycle(rig, {"a": 0.7 if k > 5 else 0.0, "b": -0.4, "c": 0.1})
                trace.append(sorted(states.items()))
            return trace
        finally:
            rig.close()

    assert run() == run()


def test_thread_mode_answers_without_advance():
    rig = Pc(joint_layout(["a", "b"], 2))
    try:
        rig.boards.start(rate_hz=1000.0)
        rig.command(protocol.Command.ENABLE)
        rig.heartbeat()
        rig.setpoints({"a": 0.2})
        reply = None
        for _ in range(50):  # functional wait for the reply, not a timing check
            message = rig.bus.recv(0.1)
            if message is not None and message.arbitration_id == protocol.state_id(1):
                reply = message
                break
        assert reply is not None
        assert protocol.decode_states(reply.data, 2)[0][4] == rig.seq & 0x0F
        with pytest.raises(protocol.ProtocolError, match="own thread"):
            rig.boards.advance(0.01)
    finally:
        rig.close()
    assert not rig.boards.running


def test_a_tick_too_long_for_the_joint_loops_is_refused():
    with pytest.raises(protocol.ProtocolError, match="too long for joint 'a'"):
        SimulatedBoards(joint_layout(["a"]), channel="test-boards-refused", period=0.005)
