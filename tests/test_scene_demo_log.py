"""The demo's log shows the robot in Foxglove's 3D panel: read with Foxglove's own TypeScript
readers, a recorded fetch-and-place holds the URDF, the transforms of every link, the world's
objects, the laser scans, the occupancy grid and the structure images, and their numbers agree
with the port values the same log records (and with the scene's own geometry)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from foxglove_readers import read_mcap

import mcaframe.log as mlog
from mcaframe.groups.armar.model import URDF_PATH
from mcaframe.groups.scenarios.fetch_and_place import scenario
from mcaframe.log.timebase import SIM_EPOCH_NS
from mcaframe.modules.world import fetch_scene

DURATION_S = 10.0  # the person is detected (1.9 s), the bottle grasped (7.4 s) and carried
PORTS = "/fetch_and_place/armar"
SCENE_TOPICS = ("/robot_description", "/tf", "/tf_static", "/scene", "/scan", "/grid",
                "/structure", "/firings")


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    path = tmp_path_factory.mktemp("demo") / "fetch_and_place.mcap"
    result = scenario.run(sim=True, record=str(path), duration=DURATION_S, quiet=True)
    assert path.exists() and result["firings"][:4] == ["look.start", "look.completed",
                                                      "grasp.start", "grasp.completed"]
    with mlog.open(str(path)) as log:
        ports = {topic: log.read(topic) for topic in (PORTS, "/fetch_and_place/bottle")}
        scene = [topic for topic in log.topics if topic.endswith(SCENE_TOPICS)]
    return read_mcap(path, topics=scene), ports


def _urdf_joints() -> list[tuple[str, str, str]]:
    root = ET.parse(URDF_PATH).getroot()
    return [(j.get("type"), j.find("parent").get("link"), j.find("child").get("link"))
            for j in root.iter("joint")]


def _row_at(data, name: str, log_time_ns: int) -> float:
    row = int(np.searchsorted(data.log_time_ns, log_time_ns))
    assert data.log_time_ns[row] == log_time_ns
    return float(data.column(name)[row])


def _pairs(message) -> set[tuple[str, str]]:
    return {(t["header"]["frame_id"], t["child_frame_id"]) for t in message["data"]["transforms"]}


def test_the_urdf_is_the_robot_description(demo):
    seen, _ = demo
    channel = seen["channels"]["/robot_description"]
    assert (channel["schemaName"], channel["schemaEncoding"], channel["messageEncoding"]) == \
        ("std_msgs/msg/String", "ros2msg", "cdr")
    (message,) = seen["messages"]["/robot_description"]
    assert message["logTime"] == SIM_EPOCH_NS  # a simulated run's start
    assert message["data"]["data"] == URDF_PATH.read_text()
    assert "<mesh" not in message["data"]["data"]  # primitives only: nothing to fetch


def test_transforms_cover_every_urdf_joint_at_the_rate(demo):
    seen, _ = demo
    joints = _urdf_joints()
    fixed = {(p, c) for kind, p, c in joints if kind == "fixed"}
    movable = {(p, c) for kind, p, c in joints if kind != "fixed"}
    (static,) = seen["messages"]["/tf_static"]
    assert _pairs(static) == fixed | {("map", "odom")}
    messages = seen["messages"]["/tf"]
    assert seen["channels"]["/tf"]["schemaName"] == "tf2_msgs/msg/TFMessage"
    assert all(_pairs(m) == movable | {("odom", "base_link")} for m in messages)
    # 30 Hz (the default rate) on the 100 Hz cycle grid, stamps equal to the log times
    assert seen["counts"]["/tf"] == pytest.approx(30 * DURATION_S, abs=2)
    gaps = np.diff([m["logTime"] for m in messages]) / 1e9
    assert set(np.round(gaps[:-1], 3)) <= {0.03, 0.04}  # the last: the run's end pose
    assert 0.0 < gaps[-1] <= 0.04
    for m in messages:
        stamp = m["data"]["transforms"][0]["header"]["stamp"]
        assert stamp["sec"] * 1_000_000_000 + stamp["nanosec"] == m["logTime"]


def _matrix(t: dict) -> np.ndarray:
    x, y, z, w = (t["rotation"][k] for k in "xyzw")
    out = np.eye(4)
    out[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                   [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                   [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    out[:3, 3] = [t["translation"][k] for k in "xyz"]
    return out


def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def test_the_hand_frame_is_where_the_kinematics_put_the_hand(demo):
    """map -> ... -> right_tcp composed from the logged transforms (as a viewer does) equals
    the hand pose the arm's own kinematics recorded in the same cycle."""
    seen, ports = demo
    parent_of: dict[str, tuple[str, np.ndarray]] = {}
    for t in seen["messages"]["/tf_static"][0]["data"]["transforms"]:
        parent_of[t["child_frame_id"]] = (t["header"]["frame_id"], _matrix(t["transform"]))
    arm = ports[PORTS]
    checked = 0
    moved = []
    for message in seen["messages"]["/tf"][::15]:
        frames = dict(parent_of)
        for t in message["data"]["transforms"]:
            frames[t["child_frame_id"]] = (t["header"]["frame_id"], _matrix(t["transform"]))
        pose, frame = np.eye(4), "right_tcp"
        while frame != "map":
            frame, step = frames[frame]
            pose = step @ pose
        hand = [_row_at(arm, f"right_arm.task.hand.so.hand_{a}", message["logTime"])
                for a in ("x", "y", "z", "roll", "pitch", "yaw")]
        np.testing.assert_allclose(pose[:3, 3], hand[:3], atol=1e-9)
        np.testing.assert_allclose(pose[:3, :3], _rpy(*hand[3:]), atol=1e-9)
        moved.append(pose[:3, 3])
        checked += 1
    assert checked >= 15
    assert np.ptp(np.array(moved), axis=0).max() > 0.3  # the arm reached out: a real check


def _entity(message: dict, entity_id: str) -> dict:
    (entity,) = [e for e in message["data"]["entities"] if e["id"] == entity_id]
    return entity


def test_the_bottle_entity_follows_the_bottle(demo):
    seen, ports = demo
    bottle = ports["/fetch_and_place/bottle"]
    messages = seen["messages"]["/fetch_and_place/bottle/scene"]
    assert seen["channels"]["/fetch_and_place/bottle/scene"]["schemaName"] == \
        "foxglove_msgs/msg/SceneUpdate"
    positions, holders = [], []
    for message in messages:
        entity = _entity(message, "bottle")
        assert entity["frame_id"] == "map"
        (cylinder,) = entity["cylinders"]
        at = [cylinder["pose"]["position"][a] for a in "xyz"]
        expected = [_row_at(bottle, f"so.{a}", message["logTime"]) for a in "xyz"]
        np.testing.assert_allclose(at, expected, atol=1e-12)
        positions.append(at)
        holders.append(dict((kv["key"], kv["value"]) for kv in entity["metadata"])["holder"])
    assert holders[0] == "person" and holders[-1] == "robot"
    carried = np.array([p for p, h in zip(positions, holders, strict=True) if h == "robot"])
    assert np.ptp(carried[:, :2], axis=0).max() > 0.05  # carried along by the driving robot
    # no message without a change: published when the bottle moves, not every check
    assert all(a != b for a, b in zip(positions, positions[1:], strict=False)
               ) or len(set(holders)) > 1


def test_the_room_table_and_person_are_drawn(demo):
    seen, _ = demo
    scene = fetch_scene()
    (table_update,) = seen["messages"]["/fetch_and_place/table/scene"]
    (cube,) = _entity(table_update, "table")["cubes"]
    table = scene.table
    assert cube["size"] == pytest.approx({"x": 2 * table.half_x, "y": 2 * table.half_y,
                                          "z": 2 * table.half_z})
    assert cube["pose"]["position"] == pytest.approx({"x": table.x, "y": table.y, "z": table.z})
    (room,) = seen["messages"]["/fetch_and_place/world/scene"]
    ids = {e["id"] for e in room["data"]["entities"]}
    assert ids == {"walls"} | {o.name for o in scene.obstacles}
    pillar = _entity(room, "pillar")["cylinders"][0]
    assert pillar["size"]["x"] == pytest.approx(2 * scene.obstacles[0].radius)
    person = seen["messages"]["/fetch_and_place/person/scene"]
    assert len(person) > 10  # the person walks up
    assert {len(_entity(m, "person")["spheres"]) for m in person} == {3}  # head, two hands


def test_laser_scans_are_in_the_lasers_frames(demo):
    seen, ports = demo
    arm = ports[PORTS]
    for laser in ("front_laser", "rear_laser"):
        topic = f"/fetch_and_place/armar/platform/{laser}/scan"
        messages = seen["messages"][topic]
        assert seen["channels"][topic]["schemaName"] == "foxglove_msgs/msg/LaserScan"
        assert seen["counts"][topic] >= 0.9 * 50 * DURATION_S / 2  # a scan every other cycle
        for message in messages[::40]:
            scan = message["data"]
            assert scan["frame_id"] == laser
            assert scan["start_angle"] == pytest.approx(-math.pi / 2)
            assert scan["end_angle"] == pytest.approx(math.pi / 2)
            expected = [_row_at(arm, f"platform.{laser}.so.range_{k:02d}", message["logTime"])
                        for k in range(len(scan["ranges"]))]
            assert scan["ranges"] == pytest.approx(expected, abs=0)


def test_the_occupancy_grid_is_a_grid(demo):
    seen, _ = demo
    topic = "/fetch_and_place/armar/platform/map/grid"
    messages = seen["messages"][topic]
    times = [m["logTime"] for m in messages]
    gaps = np.diff(times)
    assert times[0] == SIM_EPOCH_NS and len(times) >= 3
    assert (gaps[:-1] >= 1_000_000_000).all()  # at most once a second; the last: the run's end
    grid = messages[0]["data"]
    x0, y0, x1, y1 = fetch_scene().bounds
    columns = int(round((x1 - x0) / 0.05)) + 1
    rows = int(round((y1 - y0) / 0.05)) + 1
    assert (grid["frame_id"], grid["column_count"], grid["row_stride"]) == \
        ("map", columns, columns)
    assert len(grid["data"]) == rows * columns
    assert grid["pose"]["position"]["x"] == pytest.approx(x0 - 0.025)
    cells = np.array(grid["data"]).reshape(rows, columns)
    # the pillar (x 1.3, y 1.0) is occupied in the prior, the start pose is free
    def cell(x: float, y: float) -> int:
        return int(cells[round((y - y0) / 0.05), round((x - x0) / 0.05)])
    assert cell(1.3, 1.0) > 90 and cell(0.0, 0.0) < 50


def test_structure_images_follow_the_gating(demo):
    seen, _ = demo
    topic = "/fetch_and_place/coordination/structure"
    assert seen["channels"][topic]["schemaName"] == "foxglove_msgs/msg/CompressedImage"
    messages = seen["messages"][topic]
    firings = [m["logTime"] for m in seen["messages"]["/fetch_and_place/coordination/firings"]]
    # every cycle with firings changes the gating here (look starts; look ends and the grasp
    # starts; the grasp ends and the drive and the look at the table start; that look ends)
    changes = sorted(set(firings))
    assert len(changes) == 4
    # the gating at the start, after each change, and nothing else
    times = [m["logTime"] for m in messages]
    assert len(times) == 1 + len(changes) and times[0] == SIM_EPOCH_NS
    period = 1_000_000_000  # StructureImages.min_period_s: at most one image a second
    for previous, changed, drawn in zip(times[:-1], changes, times[1:], strict=True):
        if changed - previous >= period:
            assert 0 <= drawn - changed <= 20_000_000  # the next cycles, once the gates switched
        else:  # too soon after the last one: drawn once the period has passed
            assert 0 <= drawn - (previous + period) <= 20_000_000
    for message in messages:
        assert message["data"]["format"] == "png"
        assert bytes(message["data"]["data"][:8]) == b"\x89PNG\r\n\x1a\n"
