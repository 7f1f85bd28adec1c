"""The shipped demo scenario's log, as ROS 2 tools and Foxglove read it: a short simulated
`mcaframe run armar --scenario fetch-and-place --sim --record` gives a `ros2`-profile file with
epoch times and stable `mcaframe/msg/Type` names that decodes with mcap_ros2, with rosbags'
type system (each schema registered from the file, as ROS 2 tools do) and with Foxglove's
TypeScript readers, to the numbers mcaframe's reader gives; every JSON message validates
against its channel's JSON Schema."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest
from foxglove_readers import read_mcap
from jsonschema import Draft202012Validator
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

import mcaframe.log as mlog
from mcaframe.cli import main

EPOCH_2000_NS = 946_684_800 * 10**9  # simulated runs start at 2000-01-01T00:00:00Z
ROS_TYPE_NAME = re.compile(r"^[a-z][a-z0-9_]*/msg/[A-Z][A-Za-z0-9]*$")
# what the 3D viewer topics use: standard ROS 2 / Foxglove message types, not generated ones
VIEWER_TYPES = {"std_msgs/msg/String", "tf2_msgs/msg/TFMessage", "foxglove_msgs/msg/SceneUpdate",
                "foxglove_msgs/msg/LaserScan", "foxglove_msgs/msg/Grid",
                "foxglove_msgs/msg/CompressedImage"}
TYPE_NAME = re.compile(r"^mcaframe/msg/[A-Z][A-Za-z0-9]*$")
DURATION_S, RATE_HZ = 2.0, 100  # the scenario's rate; its net's first firing is at 1.89 s


@pytest.fixture(scope="module")
def scenario_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "fetch.mcap"
    main(["run", "armar", "--scenario", "fetch-and-place", "--sim", "--duration",
          str(DURATION_S), "--json", "--record", str(path)])  # the task is unfinished: exit 1
    with mlog.open(str(path)) as log:
        assert not log.truncated and not log.damaged
    return path


def _records(path):
    """(schema, channel, message) of every message, by the reference mcap reader."""
    with open(path, "rb") as stream:
        yield from make_reader(stream).iter_messages()


def _ports(path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Port topic -> (log times ns, values) by mcaframe's reader."""
    with mlog.open(str(path)) as log:
        return {topic: (data.log_time_ns, data.values)
                for topic in log.topics if log.topics[topic].kind == "port"
                for data in [log.read(topic)]}


def _leaves(value, out: list[float]) -> list[float]:
    """Every float of a decoded message (mcap_ros2 object, rosbags dataclass), in order."""
    if isinstance(value, float):
        out.append(value)
    elif dataclasses.is_dataclass(value):  # rosbags: fields, and its `__msgtype__` name
        for field in dataclasses.fields(value):
            if field.name != "__msgtype__":
                _leaves(getattr(value, field.name), out)
    else:
        for name in value.__slots__:
            _leaves(getattr(value, name), out)
    return out


def test_the_demo_log_has_the_ros2_profile_epoch_times_and_stable_type_names(scenario_log):
    with open(scenario_log, "rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
    assert summary.statistics.message_start_time == EPOCH_2000_NS
    assert summary.statistics.message_end_time >= EPOCH_2000_NS + int(1.9e9)
    port_schemas = {s.name for s in summary.schemas.values() if s.encoding == "ros2msg"}
    assert {"mcaframe/msg/Armar", "mcaframe/msg/Person", "mcaframe/msg/PointTracker",
            "mcaframe/msg/TaskRunner", "mcaframe/msg/PartitionClock"} <= port_schemas
    for schema in summary.schemas.values():
        if schema.encoding == "ros2msg":  # ports: mcaframe/msg/...; viewer topics: their own
            assert ROS_TYPE_NAME.match(schema.name), schema.name
            if schema.name in VIEWER_TYPES:
                continue  # their definitions are the public ones (scene_messages.py)
            for nested in re.findall(r"^MSG: (\S+)$", schema.data.decode(), re.MULTILINE):
                assert TYPE_NAME.match(nested), nested
            assert "FetchAndPlace" not in schema.data.decode()  # named by what, not where
    for name in port_schemas - VIEWER_TYPES:
        assert TYPE_NAME.match(name), name
    arm = [m.log_time for _, c, m in _records(scenario_log) if c.topic.endswith("/armar")]
    assert arm == [EPOCH_2000_NS + k * 10_000_000 for k in range(int(DURATION_S * RATE_HZ))]
    with mlog.open(str(scenario_log)) as log:
        assert log.time_base["start_utc"] == "2000-01-01T00:00:00.000000000Z"


def test_mcap_ros2_decodes_every_cdr_message_to_our_values(scenario_log):
    ours = _ports(scenario_log)
    decoded: dict[str, list] = {topic: [] for topic in ours}
    with open(scenario_log, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, value in reader.iter_decoded_messages(
                topics=list(ours), log_time_order=True):
            decoded[channel.topic].append((message.log_time, _leaves(value, [])))
    for topic, (times, values) in ours.items():
        assert [t for t, _ in decoded[topic]] == times.tolist(), topic
        theirs = np.array([row for _, row in decoded[topic]])
        assert theirs.tobytes() == values.tobytes(), topic  # NaN marks included, bit for bit


def test_rosbags_registers_every_schema_and_deserializes_every_message(scenario_log):
    store = get_typestore(Stores.EMPTY)
    with open(scenario_log, "rb") as stream:
        summary = make_reader(stream).get_summary()
    types: dict = {}
    for schema in summary.schemas.values():
        if schema.encoding == "ros2msg":
            types.update(get_types_from_msg(schema.data.decode(), schema.name))
    store.register(types)
    ours = _ports(scenario_log)
    seen: dict[str, list] = {topic: [] for topic in ours}
    for schema, channel, message in _records(scenario_log):
        if channel.message_encoding != "cdr":
            continue
        value = store.deserialize_cdr(message.data, schema.name)
        assert value.__msgtype__ == schema.name
        if channel.topic in seen:  # port topics, compared; viewer topics: decoded above
            seen[channel.topic].append((message.log_time, _leaves(value, [])))
    for topic, (times, values) in ours.items():
        rows = sorted(seen[topic], key=lambda item: item[0])
        assert [t for t, _ in rows] == times.tolist(), topic
        assert np.array([r for _, r in rows]).tobytes() == values.tobytes(), topic


def test_foxglove_reads_the_demo_log(scenario_log):
    seen = read_mcap(scenario_log, max_per_topic=2)  # decodes every message, keeps two
    assert seen["header"]["profile"] == "ros2"
    with mlog.open(str(scenario_log)) as log:
        for topic, info in log.topics.items():
            assert seen["counts"][topic] == info.message_count, topic
            assert seen["channels"][topic]["schemaName"] == info.schema_name
        robot = next(t for t in log.topics if t.endswith("/armar"))
        first = log.read(robot).values[0]
    message = seen["messages"][robot][0]
    assert message["logTime"] == EPOCH_2000_NS  # exact: a multiple of 2^14 ns
    flat: list[float] = []

    def walk(value):
        if isinstance(value, dict):
            for item in value.values():
                walk(item)
        else:
            flat.append(value)

    walk(message["data"])
    assert np.array_equal(np.array(flat, dtype=float), first, equal_nan=True)


def test_every_json_message_validates_against_its_channel_schema(scenario_log):
    validators: dict[int, Draft202012Validator] = {}
    counts: dict[str, int] = {}
    for schema, channel, message in _records(scenario_log):
        if channel.message_encoding != "json":
            continue
        assert schema.encoding == "jsonschema"
        document = json.loads(schema.data)
        assert document != {"type": "object"}, f"{channel.topic} has no real schema"
        validator = validators.get(channel.id)
        if validator is None:
            Draft202012Validator.check_schema(document)
            validator = validators[channel.id] = Draft202012Validator(document)
        validator.validate(json.loads(message.data))  # standard JSON: no NaN
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert counts["/mcaframe/stats"] >= 1  # /mcaframe/log: test_log_messages.py
    assert counts["/fetch_and_place/coordination/firings"] >= 1
    assert sum(n for topic, n in counts.items() if topic.startswith("/can/")) >= 5 * 200


def test_non_finite_floats_are_written_as_json_null(tmp_path):
    from test_log_graphs import build

    path = tmp_path / "nan.mcap"
    with mlog.Recorder(str(path), build().compile()) as recorder:
        recorder.log_json("/notes", 0.0, {"p99_us": float("nan"), "rates": [1.0, float("inf")]})
    [(_, channel, message)] = [r for r in _records(path) if r[1].topic == "/notes"]
    assert json.loads(message.data, parse_constant=lambda name: pytest.fail(name)) == {
        "p99_us": None, "rates": [1.0, None]}


def test_the_recorder_describes_its_channels_as_written(tmp_path):
    from test_log_graphs import build

    path = tmp_path / "channels.mcap"
    with mlog.Recorder(str(path), build(containers=True).compile()) as recorder:
        recorder.log_frames(0.0, [(0x101, b"\x01\x02")], bus="can0")
        described = {c.topic: c for c in recorder.channels()}
    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    written = {c.topic: (c, summary.schemas[c.schema_id]) for c in summary.channels.values()}
    assert set(described) == set(written)
    for topic, (channel, schema) in written.items():
        info = described[topic]
        assert (info.message_encoding, info.schema_name, info.schema_encoding) == (
            channel.message_encoding, schema.name, schema.encoding), topic
        assert info.schema.encode() == schema.data, topic
    assert described["/can/can0"].schema_name == "mcaframe.CanFrames"
