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
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.boards = SimulatedBoards(joints, channel=channel, **board_options)
        self.seq = 0

    def send(self, arbitration_id, data):
        self.bus.send(new_frame(arbitration_id, data))

    def command(self, command, node=0):
        self.send(protocol.COMMAND_ID, protocol.encode_command(command, node))

    def setpoint(self, address, q, enable=True):
        self.seq = (self.seq + 1) & 0xFF
        self.send(protocol.setpoint_id(address), protocol.encode_setpoint(q, 0.0, self.seq, enable))

    def heartbeat(self):
        self.send(protocol.HEARTBEAT_ID, protocol.encode_heartbeat(0))

    def frames(self):
        out = []
        while (message := self.bus.recv(0.0)) is not None:
            out.append(message)
        return out

    def states(self):
        """address -> last decoded STATE of this batch."""
        return {m.arbitration_id - protocol.STATE_BASE: protocol.decode_state(m.data)
                for m in self.frames()
                if protocol.STATE_BASE < m.arbitration_id <= protocol.STATE_BASE + 32}

    def close(self):
        self.boards.close()
        self.bus.shutdown()


@pytest.fixture
def pc():
    rig = Pc(joint_layout(["a", "b", "c"], 2))
    yield rig
    rig.close()


def cycle(pc, setpoints, dt=0.01, enable=True):
    pc.heartbeat()
    for address, q in setpoints.items():
        pc.setpoint(address, q, enable)
    pc.boards.advance(dt)
    return pc.states()


def test_each_setpoint_is_answered_with_the_state_echoing_seq(pc):
    pc.command(protocol.Command.ENABLE)
    states = cycle(pc, {1: 0.0, 2: 0.0, 3: 0.0})
    assert set(states) == {1, 2, 3}
    # the PC numbered the three setpoints seq-2, seq-1, seq: each reply echoes its own
    assert [states[a][4] for a in (1, 2, 3)] == [(pc.seq - 2 + k) & 0x0F for k in range(3)]
    assert all(s[3] == JointStatus.OK for s in states.values())


def test_disabled_board_brakes_and_says_so(pc):
    states = cycle(pc, {1: 1.0})
    assert states[1][3] == JointStatus.DISABLED
    for _ in range(20):
        states = cycle(pc, {1: 1.0})
    assert pc.boards.joint("a").position == 0.0


def test_velocity_limit_holds_during_a_step(pc):
    pc.command(protocol.Command.ENABLE)
    v_max = pc.boards.joint("a").spec.velocity_limit
    peak = 0.0
    for _ in range(100):
        cycle(pc, {1: 1.0, 2: 0.0, 3: 0.0})
        peak = max(peak, abs(pc.boards.joint("a").velocity))
    assert peak == pytest.approx(v_max, rel=1e-3)
    assert pc.boards.joint("a").position == pytest.approx(1.0, abs=1e-3)
    assert pc.boards.joint("b").position == 0.0


def test_lost_heartbeat_brakes_the_board_and_reports():
    rig = Pc(joint_layout(["a", "b", "c"], 2), heartbeat_timeout=0.05)
    try:
        rig.command(protocol.Command.ENABLE)
        cycle(rig, {1: 1.0, 3: 1.0})
        cycle(rig, {1: 1.0, 3: 1.0})
        assert rig.boards.joint("a").velocity > 0
        # the PC goes quiet: both boards must brake on their own
        rig.boards.advance(0.06)
        reports = [protocol.decode_board_status(m.data) for m in rig.frames()
                   if m.arbitration_id > protocol.BOARD_STATUS_BASE]
        assert {(r.error, r.joint) for r in reports} >= {
            (JointStatus.HEARTBEAT_LOST, 1), (JointStatus.HEARTBEAT_LOST, 3)}
        assert rig.boards.joint("a").velocity == 0.0
        states = cycle(rig, {1: 1.0, 2: 1.0, 3: 1.0})
        assert {a: s[3] for a, s in states.items()} == {a: JointStatus.HEARTBEAT_LOST
                                                        for a in (1, 2, 3)}
        rig.command(protocol.Command.ENABLE)  # re-arming clears the latched fault
        states = cycle(rig, {1: 1.0, 2: 1.0, 3: 1.0})
        assert all(s[3] == JointStatus.OK for s in states.values())
    finally:
        rig.close()


def test_position_limit_brakes_only_that_joint(pc):
    pc.command(protocol.Command.ENABLE)
    upper = pc.boards.joint("a").spec.upper
    for _ in range(300):
        states = cycle(pc, {1: upper + 0.5, 2: 0.3, 3: 0.0})
    assert states[1][3] == JointStatus.POSITION_LIMIT
    assert states[2][3] == JointStatus.OK and states[2][0] == pytest.approx(0.3, abs=1e-3)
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
            statuses.append(cycle(rig, {1: 0.0, 2: 0.0})[1][3])
        assert statuses[0] == JointStatus.OK
        assert statuses[-1] == JointStatus.OVERCURRENT
        first = statuses.index(JointStatus.OVERCURRENT)
        assert 5 <= first <= 8  # 50 ms of overcurrent at 10 ms per cycle, plus the reply lag
        assert rig.boards.joint("b").status == JointStatus.OK
    finally:
        rig.close()


def test_reset_command_makes_the_board_boot_silently_then_announce(pc):
    pc.command(protocol.Command.ENABLE)
    cycle(pc, {1: 0.0, 2: 0.0, 3: 0.0})
    pc.command(protocol.Command.RESET, node=1)
    states = cycle(pc, {1: 0.0, 2: 0.0, 3: 0.0}, dt=0.01)
    assert set(states) == {3}  # board 1 (joints 1, 2) is booting and silent
    pc.boards.advance(0.02)
    boots = [protocol.decode_board_status(m.data) for m in pc.frames()
             if m.arbitration_id == protocol.board_status_id(1)]
    assert [b.state for b in boots] == [protocol.BoardState.BOOT]
    states = cycle(pc, {1: 0.0, 2: 0.0, 3: 0.0})
    assert states[1][3] == JointStatus.DISABLED and states[3][3] == JointStatus.OK


def test_malformed_setpoints_are_ignored_and_counted(pc):
    pc.command(protocol.Command.ENABLE)
    pc.send(protocol.setpoint_id(1), bytes(5))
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
                states = cycle(rig, {1: 0.7 if k > 5 else 0.0, 2: -0.4, 3: 0.1})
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
        rig.setpoint(1, 0.2)
        reply = None
        for _ in range(50):  # functional wait for the reply, not a timing check
            message = rig.bus.recv(0.1)
            if message is not None and message.arbitration_id == protocol.state_id(1):
                reply = message
                break
        assert reply is not None
        assert protocol.decode_state(reply.data)[4] == rig.seq & 0x0F
        with pytest.raises(protocol.ProtocolError, match="own thread"):
            rig.boards.advance(0.01)
    finally:
        rig.close()
    assert not rig.boards.running
