"""Every recorded run that drives CAN boards carries its raw frames on `/can/<bus>`, and they
decode with cantools against joint_boards.dbc into the values the driver published."""

import can
import cantools
import pytest

from mcaframe.groups.armar import build_robot
from mcaframe.groups.scenarios.fetch_and_place import scenario as fetch
from mcaframe.log import open as open_log
from mcaframe.modules.can import DBC_PATH, JointDriver, protocol

DB = cantools.database.load_file(DBC_PATH)
ARM = "fetch_and_place/armar/right_arm/driver"


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    path = tmp_path_factory.mktemp("can") / "run.mcap"
    fetch.run(sim=True, record=str(path), duration=5.0, quiet=True)
    with open_log(str(path)) as log:
        yield log


def _frames(log, topic):
    return [(t, f["id"], bytes.fromhex(f["data"]), f["rx"])
            for t, message in log.read_json(topic) for f in message["frames"]]


def test_every_driver_has_a_frames_topic(log):
    buses = sorted(t.removeprefix("/can/") for t in log.topics if t.startswith("/can/"))
    drivers = sorted(f"fetch_and_place/armar/{s}/driver"
                     for s in ("head", "left_arm", "right_arm", "torso", "platform"))
    assert buses == drivers


def test_frames_decode_with_cantools_and_end_with_the_stop_hooks_disable(log):
    frames = _frames(log, f"/can/{ARM}")
    kinds = set()
    for _, ident, data, _ in frames:
        DB.decode_message(ident, data, decode_choices=False, allow_truncated=True)
        kinds.add(DB.get_message_by_frame_id(ident).name.rsplit("_", 1)[0])
    assert kinds == {"COMMAND", "HEARTBEAT", "STATE", "SETPOINT", "BOARD_STATUS"}
    last = frames[-1]
    assert last[1] == protocol.COMMAND_ID and not last[3]
    assert DB.decode_message(last[1], last[2], decode_choices=False)["Command"] == \
        protocol.Command.DISABLE


def test_decoded_states_are_what_the_driver_published(log):
    """The STATE frames read in a cycle are the measured joint positions of that cycle's
    port message, to the frame's resolution."""
    joints = _right_arm_joints()
    by_board = {}
    for joint in joints:
        by_board.setdefault(joint.board, []).append(joint)
    ports = log.read("/fetch_and_place/armar")
    row_of = {round(t, 6): k for k, t in enumerate(ports.times)}
    compared = moving = 0
    start = {j.name: ports[f"right_arm.driver.so.q_{j.name}"][0] for j in joints}
    for t, ident, data, rx in _frames(log, f"/can/{ARM}"):
        if not rx or not protocol.STATE_BASE < ident <= protocol.STATE_BASE + protocol.MAX_NODE:
            continue
        row = row_of[round(t, 6)]
        signals = DB.decode_message(ident, data, decode_choices=False, allow_truncated=True)
        for joint in by_board[ident - protocol.STATE_BASE]:
            logged = ports[f"right_arm.driver.so.q_{joint.name}"][row]
            assert signals[f"Position_{joint.slot}"] == pytest.approx(logged, abs=1e-6)
            compared += 1
            moving += abs(logged - start[joint.name]) > 0.05
    assert compared > 500 and moving > 50  # the arm reached for the bottle meanwhile


def _right_arm_joints():
    robot = build_robot()
    drivers = [m for m in robot.walk() if isinstance(m, JointDriver) and "right_arm" in m.path]
    assert len(drivers) == 1
    return drivers[0].joints


def test_a_hardware_bus_is_named_by_its_channel():
    joints = _right_arm_joints()[:3]
    assert JointDriver("d", joints, interface="socketcan", channel="can3").bus_name == "can3"
    assert JointDriver("d", joints).bus_name == "d"  # a virtual bus: the driver's path


def test_a_parts_frame_batch_is_the_logs_message_byte_for_byte():
    """A part encodes its frames as text; the recording part writes those bytes as they are,
    so they must be what the Recorder writes for the same frames."""
    import json

    from mcaframe.log.recorder import encode_frames, frames_object

    batches = [[(0x101, bytes(range(16)), True), (0x7FF, b"", False)],
               [can.Message(arbitration_id=0x80, data=b"\x00\xff", is_rx=False),
                can.Message(arbitration_id=0x1, data=b"\x10")], [], [(3, b"\x01")]]
    for frames in batches:
        encoded = encode_frames(frames)
        assert encoded == json.dumps(frames_object(frames)).encode()
        assert json.loads(encoded) == frames_object(frames)
