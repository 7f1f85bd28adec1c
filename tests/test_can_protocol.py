"""The hand codec against hand-computed bytes and against cantools reading joint_boards.dbc."""

import cantools
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcaframe.modules.can import DBC_PATH, FrameCapture, JointDriver, joint_layout, protocol
from mcaframe.modules.can.protocol import ProtocolError

DB = cantools.database.load_file(DBC_PATH)


def test_state_bytes_by_hand():
    # 0.5 rad = 500000 = 0x07a120, -1 rad/s = -1000 = 0xfc18, 2 A = 2000 = 0x07d0,
    # status 2 | seq 5 << 4 = 0x52; little endian, one 8-byte slot per joint
    data = protocol.encode_states([(0.5, -1.0, 2.0, 2, 5)])
    assert data.hex() == "20a10718fcd00752"
    assert protocol.decode_states(bytes.fromhex("20a10718fcd00752"), 1) == [(0.5, -1.0, 2.0, 2, 5)]


def test_setpoint_bytes_by_hand():
    # -0.25 rad = -250000 = 0xfffc2f70, 0.5 rad/s = 500 = 0x01f4, seq 200, enable flag 1
    data = protocol.encode_setpoints([(-0.25, 0.5, 200, True)])
    assert data.hex() == "702ffcfff401c801"
    assert protocol.decode_setpoints(data, 1) == [(-0.25, 0.5, 200, True)]


def test_a_board_frame_has_one_slot_per_joint_padded_to_an_fd_length():
    assert [protocol.frame_length(n) for n in range(1, 9)] == [8, 16, 24, 32, 48, 48, 64, 64]
    data = protocol.encode_setpoints([(0.0, 0.0, 1, False)] * 4 + [(1.0, 0.0, 2, True)])
    assert len(data) == 48 and data[40:] == bytes(8)
    assert data[32:40].hex() == "40420f0000000201"  # 1 rad = 1000000 = 0x0f4240, slot 4
    with pytest.raises(ProtocolError, match="1..8 joints"):
        protocol.frame_length(9)


def test_values_the_frame_cannot_carry_saturate():
    [(q, v, i, status, seq)] = protocol.decode_states(
        protocol.encode_states([(100.0, -99.0, 99.0, 0, 17)]), 1)
    assert q == pytest.approx(8.388607)
    assert v == pytest.approx(-32.768)
    assert i == pytest.approx(32.767)
    assert seq == 1  # seq travels mod 16


def test_wrong_length_is_refused():
    with pytest.raises(ProtocolError, match="5 bytes, expected 8"):
        protocol.decode_states(bytes(5), 1)
    with pytest.raises(ProtocolError, match="16 bytes, expected 24"):
        protocol.decode_setpoints(bytes(16), 3)
    with pytest.raises(ProtocolError, match="expected 8"):
        protocol.decode_board_status(bytes(5))


def test_dbc_describes_every_protocol_frame():
    found = {m.frame_id: (m.length, m.is_fd) for m in DB.messages}
    expected = {protocol.COMMAND_ID: (2, False), protocol.HEARTBEAT_ID: (2, False)}
    for node in range(1, protocol.MAX_NODE + 1):
        expected[protocol.state_id(node)] = (64, True)
        expected[protocol.setpoint_id(node)] = (64, True)
        expected[protocol.board_status_id(node)] = (8, False)
    assert found == expected


def _hand_decode(frame_id: int, data: bytes) -> dict:
    """The hand codec's reading of one frame, in the DBC's signal names."""
    if frame_id == protocol.COMMAND_ID:
        command, node = protocol.decode_command(data)
        return {"Command": command, "Node": node}
    if frame_id == protocol.HEARTBEAT_ID:
        return {"Counter": protocol.decode_heartbeat(data)}
    node = frame_id & 0x7F
    if frame_id - node in (protocol.STATE_BASE, protocol.SETPOINT_BASE):
        slots = JOINTS_OF[len(data)]
        out = {}
        if frame_id - node == protocol.STATE_BASE:
            for s, (q, v, i, status, seq) in enumerate(protocol.decode_states(data, slots)):
                out.update({f"Position_{s}": q, f"Velocity_{s}": v, f"Current_{s}": i,
                            f"Status_{s}": status, f"Seq_{s}": seq})
        else:
            for s, (q, v, seq, enable) in enumerate(protocol.decode_setpoints(data, slots)):
                out.update({f"Position_{s}": q, f"VelocityFF_{s}": v, f"Seq_{s}": seq,
                            f"Enable_{s}": int(enable)})
        return out
    status = protocol.decode_board_status(data)
    return {"State": status.state, "Error": status.error, "Joint": status.joint,
            "Counter": status.counter, "Uptime": status.uptime_ms}


JOINTS_OF = {8: 1, 16: 2, 24: 3}  # the test layouts below use boards of 1..3 joints


def _assert_same(ours: dict, theirs: dict) -> None:
    assert set(ours) <= set(theirs)
    for name, value in ours.items():
        assert theirs[name] == pytest.approx(value, abs=1e-9), name


def test_cantools_decodes_captured_frames_like_the_hand_codec():
    joints = joint_layout(["j1", "j2", "j3", "j4", "j5", "j6"], 3)[:5]  # boards of 3 and 2
    capture = FrameCapture()
    driver = JointDriver("drv", joints, frame_listeners=[capture])
    driver.start()
    try:
        driver.time.dt = 0.01
        for cycle in range(60):
            driver.time.cycle = cycle
            driver.time.now = cycle * 0.01
            driver.ci[driver.CI.enable] = 1.0 if cycle >= 2 else 0.0
            driver.ci[driver.CI.q_j1] = 0.4 if cycle >= 5 else 0.0
            driver.ci[driver.CI.q_j5] = -0.3 if cycle >= 5 else 0.0
            driver.sense()
            driver.control()
    finally:
        driver.stop()
    kinds = set()
    moving = 0
    for frame in capture.frames:
        theirs = DB.decode_message(frame.arbitration_id, frame.data, decode_choices=False,
                                   allow_truncated=True)
        ours = _hand_decode(frame.arbitration_id, frame.data)
        _assert_same(ours, theirs)
        kinds.add(DB.get_message_by_frame_id(frame.arbitration_id).name.rsplit("_", 1)[0])
        if frame.rx and "Velocity_1" in ours:
            moving += sum(1 for s in range(3) if abs(ours.get(f"Velocity_{s}", 0.0)) > 0.5)
    assert kinds == {"COMMAND", "HEARTBEAT", "STATE", "SETPOINT", "BOARD_STATUS"}
    assert moving > 10  # real motion was captured, not only zeros


finite = {"allow_nan": False, "allow_infinity": False}
state_slot = st.tuples(st.floats(-8.3, 8.3, **finite), st.floats(-32.0, 32.0, **finite),
                       st.floats(-32.0, 32.0, **finite), st.integers(0, 15), st.integers(0, 15))
setpoint_slot = st.tuples(st.floats(-2000.0, 2000.0, **finite), st.floats(-32.0, 32.0, **finite),
                          st.integers(0, 255), st.booleans())


@settings(max_examples=150, deadline=None)
@given(node=st.integers(1, protocol.MAX_NODE), slots=st.lists(state_slot, min_size=1,
                                                               max_size=protocol.MAX_SLOTS))
def test_state_frames_agree_both_ways(node, slots):
    message = DB.get_message_by_frame_id(protocol.state_id(node))
    ours = protocol.encode_states(slots)
    theirs = message.decode(ours + bytes(64 - len(ours)), decode_choices=False)
    for s, (q, v, i, status, seq) in enumerate(slots):
        assert (theirs[f"Position_{s}"], theirs[f"Velocity_{s}"], theirs[f"Current_{s}"],
                theirs[f"Status_{s}"], theirs[f"Seq_{s}"]) == pytest.approx(
            (q, v, i, status, seq), abs=1e-3)
    signals = {}
    for s in range(protocol.MAX_SLOTS):
        q, v, i, status, seq = slots[s] if s < len(slots) else (0.0, 0.0, 0.0, 0, 0)
        signals.update({f"Position_{s}": q, f"Velocity_{s}": v, f"Current_{s}": i,
                        f"Status_{s}": status, f"Seq_{s}": seq})
    n = len(slots)
    assert message.encode(signals)[:protocol.frame_length(n)] == ours


@settings(max_examples=150, deadline=None)
@given(node=st.integers(1, protocol.MAX_NODE), slots=st.lists(setpoint_slot, min_size=1,
                                                               max_size=protocol.MAX_SLOTS))
def test_setpoint_frames_agree_both_ways(node, slots):
    message = DB.get_message_by_frame_id(protocol.setpoint_id(node))
    ours = protocol.encode_setpoints(slots)
    theirs = message.decode(ours + bytes(64 - len(ours)), decode_choices=False)
    for s, (q, v, seq, enable) in enumerate(slots):
        assert theirs[f"Position_{s}"] == pytest.approx(q, abs=5e-7)  # half a quantum
        assert theirs[f"VelocityFF_{s}"] == pytest.approx(v, abs=5e-4)
        assert (theirs[f"Seq_{s}"], theirs[f"Enable_{s}"]) == (seq, int(enable))
    signals = {}
    for s in range(protocol.MAX_SLOTS):
        q, v, seq, enable = slots[s] if s < len(slots) else (0.0, 0.0, 0, False)
        signals.update({f"Position_{s}": q, f"VelocityFF_{s}": v, f"Seq_{s}": seq,
                        f"Enable_{s}": int(enable)})
    n = len(slots)
    assert message.encode(signals)[:protocol.frame_length(n)] == ours


def test_status_value_table_names_match_the_enum():
    message = DB.get_message_by_frame_id(protocol.state_id(1))
    for s in range(protocol.MAX_SLOTS):
        choices = message.get_signal_by_name(f"Status_{s}").choices
        assert {int(k): str(v) for k, v in choices.items()} == {
            int(x): x.name for x in protocol.JointStatus}
