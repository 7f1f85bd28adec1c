"""ARMAR's task run served live, driven by Foxglove's own client (tests/js/live_client.mjs):
`mcaframe run armar --task nets/tasks/hand_over.toml --sim --live --record`.

The client decodes the CAN frames, /tf, /robot_description and a SceneUpdate with the schemas
the server advertised and must see what the recording of the same run holds, message for
message at the same log times; and it edits the running task through the task runner's
services (insert, drop, a refused reorder, a restart of the running subtask), each effect
then found in the recorded log.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import cantools
import numpy as np
import pytest
from foxglove_readers import JS_DIR, node, read_mcap

from mcaframe.log import open as open_log
from mcaframe.modules.can import DBC_PATH
from mcaframe.nets.tasks import task_file

WORLD = "task_world"
BUS = f"/can/{WORLD}/armar/right_arm/driver"
SCENE = f"/{WORLD}/world/scene"
FIRINGS = f"/{WORLD}/tasks/firings"
RUNNER = f"/{WORLD}/tasks"
TOPICS = [BUS, "/tf", "/robot_description", SCENE, RUNNER]
GLANCE = {"name": "glance", "subsystem": "head", "action": "look_at",
          "parameters": {"object": "bottle", "hold": 0.2}, "after": ["let_go"]}


def _service(name, request):
    return {"op": "call", "service": name, "request": request}


STEPS = [
    {"op": "subscribe", "topics": TOPICS},
    {"op": "wait", "topic": "/tf", "count": 5},
    {"op": "wait", "topic": "/robot_description", "count": 1},
    {"op": "wait", "topic": SCENE, "count": 1},
    {"op": "wait", "topic": BUS, "count": 5},
    _service("/mcaframe/task/insert", {"subtask": GLANCE, "before": ["drive"]}),  # 5
    _service("/mcaframe/task/drop", {"name": "watch_hand_over"}),
    _service("/mcaframe/task/reorder", {"name": "drive", "after": ["drive"]}),  # 7
    _service("/mcaframe/task/cancel_current", {"name": "nope"}),  # 8
    # "look" (the only subtask that waits for nothing but an event) runs
    {"op": "wait", "topic": RUNNER, "count": 1,
     "match": {"so.subtasks_running": 1, "so.subtasks_done": 0}},
    _service("/mcaframe/group/hold", {"group": f"{WORLD}/armar/head"}),  # 10
    _service("/mcaframe/task/restart_current", {"name": "look"}),  # 11
    _service("/mcaframe/group/release", {"group": f"{WORLD}/armar/head"}),  # 12
    {"op": "sleep", "ms": 300},
    _service("/mcaframe/run/stop", {"reason": "test over"}),  # 14
]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The client's report, the recording (Foxglove's reader) and the log's path."""
    log = tmp_path_factory.mktemp("armar_live") / "run.mcap"
    server = subprocess.Popen(
        [sys.executable, "-m", "mcaframe", "run", "armar", "--task",
         str(task_file("hand_over")), "--sim", "--live", "127.0.0.1:0", "--speed", "5",
         "--record", str(log), "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = server.stderr.readline()
        assert "live view on ws://" in line, line + server.stderr.read()
        url = line.split("live view on ", 1)[1].split()[0]
        client = subprocess.run([node(), str(JS_DIR / "live_client.mjs"), url,
                                 json.dumps(STEPS)], capture_output=True, text=True,
                                timeout=120, cwd=JS_DIR,
                                env={**os.environ, "LIVE_CLIENT_TIMEOUT_MS": "90000"})
        assert client.returncode == 0, client.stderr
        out, err = server.communicate(timeout=60)  # the client's last call stopped the run
    finally:
        server.kill()
        server.wait()
    verdict = json.loads(out)
    # stopped before the task was done: not a success, and said why
    assert server.returncode == 1 and not verdict["success"], err
    recording = read_mcap(log, topics=TOPICS[:-1])
    return json.loads(client.stdout), recording, log, verdict


def _by_time(messages, key="logTime"):
    """Log time -> the messages at it (the run's last cycle also has the stop hooks' frames)."""
    out: dict[int, list] = {}
    for m in messages:
        out.setdefault(int(m[key]), []).append(m["data"])
    return out


def _pairs(live, recorded):
    """Each streamed message with the recorded ones of its log time (it must be one)."""
    for t, messages in live.items():
        for message in messages:
            assert message in recorded[t], t
            yield t, message


def test_can_frames_are_the_buses_own_and_as_recorded(run):
    client, recording, _, _ = run
    live = _by_time(client["messages"][BUS])
    recorded = _by_time(recording["messages"][BUS], "logTimeNs")
    db = cantools.database.load_file(DBC_PATH)
    kinds = set()
    for _, message in _pairs(live, recorded):  # same frames at the same log time
        for frame in message["frames"]:
            definition = db.get_message_by_frame_id(frame["id"])  # a frame of the boards' DBC
            db.decode_message(frame["id"], bytes.fromhex(frame["data"]), decode_choices=False,
                              allow_truncated=True)
            kinds.add(definition.name.rsplit("_", 1)[0])
    assert {"HEARTBEAT", "STATE"} <= kinds


def test_tf_and_the_robot_description_agree_and_match_the_recording(run):
    client, recording, _, _ = run
    description = client["messages"]["/robot_description"][0]["data"]["data"]  # sent late
    assert description == recording["messages"]["/robot_description"][0]["data"]["data"]
    urdf = ET.fromstring(description)
    links = {link.get("name") for link in urdf.iter("link")}
    joints = {j.find("child").get("link"): j.find("parent").get("link")
              for j in urdf.iter("joint")}
    live = _by_time(client["messages"]["/tf"])
    recorded = _by_time(recording["messages"]["/tf"], "logTimeNs")
    assert len(live) >= 5
    for t, message in _pairs(live, recorded):
        for transform in message["transforms"]:
            child = transform["child_frame_id"]
            if child in joints:  # a joint's transform goes from its parent link to its child
                assert transform["header"]["frame_id"] == joints[child]
            assert child in links or child in {"base_link", "odom"}, child
            q = transform["transform"]["rotation"]
            assert abs(sum(q[k] ** 2 for k in "xyzw") - 1.0) < 1e-9
            assert int(transform["header"]["stamp"]["sec"]) * 10**9 + int(
                transform["header"]["stamp"]["nanosec"]) == t  # stamped with its log time


def _rotation(q) -> np.ndarray:
    x, y, z, w = (q[k] for k in "xyzw")
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _rpy(text: str | None) -> np.ndarray:
    r, p, y = (float(v) for v in (text or "0 0 0").split())
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_a_moving_joints_transform_is_its_urdf_origin_turned_about_its_axis(run):
    """Read against the URDF alone: a revolute joint's transform keeps the joint origin's
    translation, and what it adds to the origin's rotation is a turn about the joint's axis
    (which leaves the axis where it is), by the angle the joint is at."""
    client, _, _, _ = run
    urdf = ET.fromstring(client["messages"]["/robot_description"][0]["data"]["data"])
    revolute = {}
    for joint in urdf.iter("joint"):
        if joint.get("type") in ("revolute", "continuous"):
            origin = joint.find("origin")
            axis = joint.find("axis")
            revolute[joint.find("child").get("link")] = (
                np.array([float(v) for v in (origin.get("xyz") if origin is not None
                                             else "0 0 0").split()]),
                _rpy(origin.get("rpy") if origin is not None else None),
                np.array([float(v) for v in (axis.get("xyz") if axis is not None
                                             else "1 0 0").split()]))
    checked = turned = 0
    for message in client["messages"]["/tf"]:
        for transform in message["data"]["transforms"]:
            if transform["child_frame_id"] not in revolute:
                continue
            xyz, origin, axis = revolute[transform["child_frame_id"]]
            t = transform["transform"]["translation"]
            np.testing.assert_allclose([t["x"], t["y"], t["z"]], xyz, atol=1e-9)
            turn = origin.T @ _rotation(transform["transform"]["rotation"])
            np.testing.assert_allclose(turn @ axis, axis, atol=1e-9)
            checked += 1
            turned += not np.allclose(turn, np.eye(3), atol=1e-6)
    assert checked >= 20 and turned > 0  # the arms and the head are not all at zero


def test_a_scene_update_decodes_to_the_recorded_entities(run):
    client, recording, _, _ = run
    live = _by_time(client["messages"][SCENE])
    recorded = _by_time(recording["messages"][SCENE], "logTimeNs")
    assert live
    for _, message in _pairs(live, recorded):
        assert message["entities"] and all(e["id"] and e["frame_id"] for e in message["entities"])


def test_the_operators_task_edits_are_verified_applied_and_in_the_log(run):
    client, _, log, verdict = run
    results = client["results"]
    assert results[5]["ok"]["result"]["applied"] is True
    assert "glance" in results[5]["ok"]["result"]["subtasks"]
    assert results[6]["ok"]["result"]["applied"] is True
    assert "watch_hand_over" not in results[6]["ok"]["result"]["subtasks"]
    assert "subtask 'drive': it cannot run after itself" in results[7]["error"]
    assert "'nope' is not running" in results[8]["error"]
    assert results[10]["ok"]["held"] is True and results[12]["ok"]["held"] is False
    restart = results[11]["ok"]["result"]
    assert restart["applied"] is True and restart["net_version"] == 4
    assert verdict["reason"] == "the task did not finish"  # the operator stopped it

    with open_log(str(log)) as recorded:
        operator = [message for _, message in recorded.read_json("/mcaframe/operator")]
        nets = [message for _, message in recorded.read_json(f"/{WORLD}/tasks/task_net")]
        swaps = [message for _, message in recorded.read_json(f"/{WORLD}/tasks/swaps")]
        firings = [message for _, message in recorded.read_json(FIRINGS)]
    requests = [o["request"] for o in operator]
    assert requests.count("/mcaframe/task/insert") == 1 and "/mcaframe/run/stop" in requests
    refused = next(o for o in operator if o["request"] == "/mcaframe/task/reorder")
    assert "cannot run after itself" in refused["error"]
    assert [n["version"] for n in nets] == [1, 2, 3, 4]
    assert "glance" in nets[-1]["subtasks"] and "watch_hand_over" not in nets[-1]["subtasks"]
    assert [s["kind"] for s in swaps if s["kind"] == "swap"] == ["swap"] * 3
    looks = [f["version"] for f in firings if f["transition"] == "look.start"]
    assert len(looks) == 2 and looks[-1] == 4  # started, then over again by the restart
