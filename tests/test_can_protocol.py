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
    # status 2 | seq 5 << 4 = 0x52; little endian
    data = protocol.encode_state(0.5, -1.0, 2.0, 2, 5)
    assert data.hex() == "20a10718fcd00752"
    assert protocol.decode_state(bytes.fromhex("20a10718fcd00752")) == (0.5, -1.0, 2.0, 2, 5)


def test_setpoint_bytes_by_hand():
    # -0.25 rad = -250000 = 0xfffc2f70, 0.5 rad/s = 500 = 0x01f4, seq 200, enable flag 1
    data = protocol.encode_setpoint(-0.25, 0.5, 200, True)
    assert data.hex() == "702ffcfff401c801"
    assert protocol.decode_setpoint(data) == (-0.25, 0.5, 200, True)


def test_values_the_frame_cannot_carry_saturate():
    q, v, i, status, seq = protocol.decode_state(protocol.encode_state(100.0, -99.0, 99.0, 0, 17))
    assert q == pytest.approx(8.388607)
    assert v == pytest.approx(-32.768)
    assert i == pytest.approx(32.767)
    assert seq == 1  # seq travels mod 16


@pytest.mark.parametrize("decode", [protocol.decode_state, protocol.decode_setpoint,
                                    protocol.decode_board_status])
def test_wrong_length_is_refused(decode):
    with pytest.raises(ProtocolError, match="bytes, expected 8"):
        decode(bytes(5))


def test_dbc_describes_every_protocol_frame():
    ids = {m.frame_id: m for m in DB.messages}
    expected = {protocol.COMMAND_ID: 2, protocol.HEARTBEAT_ID: 2}
    for address in range(1, protocol.MAX_JOINT_ADDRESS + 1):
        expected[protocol.state_id(address)] = 8
        expected[protocol.setpoint_id(address)] = 8
    for node in range(1, protocol.MAX_NODE + 1):
        expected[protocol.board_status_id(node)] = 8
    assert {i: ids[i].length for i in ids} == expected


def _hand_decode(frame_id: int, data: bytes) -> dict:
    if frame_id == protocol.COMMAND_ID:
        command, node = protocol.decode_command(data)
        return {"Command": command, "Node": node}
    if frame_id == protocol.HEARTBEAT_ID:
        return {"Counter": protocol.decode_heartbeat(data)}
    if protocol.STATE_BASE < frame_id <= protocol.STATE_BASE + protocol.MAX_JOINT_ADDRESS:
        q, v, i, status, seq = protocol.decode_state(data)
        return {"Position": q, "Velocity": v, "Current": i, "Status": status, "Seq": seq}
    if protocol.SETPOINT_BASE < frame_id <= protocol.SETPOINT_BASE + protocol.MAX_JOINT_ADDRESS:
        q, v, seq, enable = protocol.decode_setpoint(data)
        return {"Position": q, "VelocityFF": v, "Seq": seq, "Enable": int(enable)}
    status = protocol.decode_board_status(data)
    return {"State": status.state, "Error": status.error, "Joint": status.joint,
            "Counter": status.counter, "Uptime": status.uptime_ms}


def _assert_same(ours: dict, theirs: dict) -> None:
    assert set(ours) <= set(theirs)
    for name, value in ours.items():
        assert theirs[name] == pytest.approx(value, abs=1e-9), name


def test_cantools_decodes_captured_frames_like_the_hand_codec():
    joints = joint_layout(["j1", "j2", "j3", "j4", "j5"], 2)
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
            driver.ci[driver.CI.q_j4] = -0.3 if cycle >= 5 else 0.0
            driver.sense()
            driver.control()
    finally:
        driver.stop()
    kinds = set()
    moving_states = 0
    for frame in capture.frames:
        theirs = DB.decode_message(frame.arbitration_id, frame.data, decode_choices=False)
        ours = _hand_decode(frame.arbitration_id, frame.data)
        _assert_same(ours, theirs)
        kinds.add(DB.get_message_by_frame_id(frame.arbitration_id).name.split("_")[0])
        if frame.rx and "Velocity" in ours and abs(ours["Velocity"]) > 0.5:
            moving_states += 1
    assert kinds == {"COMMAND", "HEARTBEAT", "STATE", "SETPOINT", "BOARD"}
    assert moving_states > 10  # real motion was captured, not only zeros


finite = {"allow_nan": False, "allow_infinity": False}


@settings(max_examples=200, deadline=None)
@given(
    address=st.integers(1, protocol.MAX_JOINT_ADDRESS),
    q=st.floats(-8.3, 8.3, **finite),
    v=st.floats(-32.0, 32.0, **finite),
    i=st.floats(-32.0, 32.0, **finite),
    status=st.integers(0, 15),
    seq=st.integers(0, 15),
)
def test_state_frames_agree_both_ways(address, q, v, i, status, seq):
    message = DB.get_message_by_frame_id(protocol.state_id(address))
    ours = protocol.encode_state(q, v, i, status, seq)
    _assert_same(_hand_decode(message.frame_id, ours),
                 message.decode(ours, decode_choices=False))
    theirs = message.encode({"Position": q, "Velocity": v, "Current": i, "Status": status,
                             "Seq": seq}, scaling=True)
    assert protocol.decode_state(theirs) == pytest.approx((q, v, i, status, seq), abs=1e-3)


@settings(max_examples=200, deadline=None)
@given(
    address=st.integers(1, protocol.MAX_JOINT_ADDRESS),
    q=st.floats(-2000.0, 2000.0, **finite),
    v=st.floats(-32.0, 32.0, **finite),
    seq=st.integers(0, 255),
    enable=st.booleans(),
)
def test_setpoint_frames_agree_both_ways(address, q, v, seq, enable):
    message = DB.get_message_by_frame_id(protocol.setpoint_id(address))
    ours = protocol.encode_setpoint(q, v, seq, enable)
    _assert_same(_hand_decode(message.frame_id, ours),
                 message.decode(ours, decode_choices=False))
    theirs = message.encode({"Position": q, "VelocityFF": v, "Seq": seq,
                             "Enable": int(enable)})
    decoded = protocol.decode_setpoint(theirs)
    assert decoded[:2] == pytest.approx((q, v), abs=1e-3)
    assert decoded[2:] == (seq, enable)


def test_status_value_table_names_match_the_enum():
    message = DB.get_message_by_frame_id(protocol.state_id(1))
    choices = message.get_signal_by_name("Status").choices
    assert {int(k): str(v) for k, v in choices.items()} == {
        int(s): s.name for s in protocol.JointStatus}
