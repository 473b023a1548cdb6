"""The rosbag2 MCAP format: message definitions, BagWriter and read_bag.

Bags written by ``BagWriter`` are read back with three independent readers: ``rosbags``
(``AnyReader``, which also checks every type hash against the stored definition), ``mcap_ros2``'s
``DecoderFactory`` and our ``read_bag``.

Message bytes come from two sources:

* ``rosbags``' CDR serializer: exact-size CDR without any ROS installation;
* a real rclpy publisher and a ``raw=True`` subscription in this process, i.e. the bytes the
  recorder sees. These tests skip cleanly when rclpy is missing. (``serialize_message`` is not
  used for data: it pads some messages, e.g. a JointState with an empty ``effort``, and rosbags
  rejects the padded bytes; ``test_serialize_message_pads_but_raw_bytes_are_exact`` shows it.)

Message definitions come from ``AMENT_PREFIX_PATH`` when it holds the ROS message packages, and
otherwise from a small fake ament prefix written here, so a ROS-less machine runs the rest.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("mcap")
pytest.importorskip("mcap_ros2")
pytest.importorskip("rosbags")

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rosbags.highlevel import AnyReader, AnyReaderError  # noqa: E402
from rosbags.rosbag2.metadata import parse_qos  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from arm_recording import message_definitions as md  # noqa: E402
from arm_recording.bag_reader import joint_state_arrays, read_bag, scan_mcap  # noqa: E402
from arm_recording.bag_writer import (  # noqa: E402
    BagWriter, dump_qos_profiles, qos_profile, qos_profiles_yaml)

JOINT_STATE = "sensor_msgs/msg/JointState"
CLOCK = "rosgraph_msgs/msg/Clock"
DIAGNOSTICS = "diagnostic_msgs/msg/DiagnosticArray"
TOPICS = {"/joint_states": JOINT_STATE, "/clock": CLOCK, "/diagnostics": DIAGNOSTICS}
JOINTS = ["link1", "link2", "motor1", "motor2"]
SEPARATOR = "=" * 80

# What rosbag2 puts after each type's own text, in this order (sorted names as written in the
# .msg files, depth first, each type once): the oracle for the concatenated definitions.
DEPENDENCIES = {
    JOINT_STATE: ["std_msgs/Header", "builtin_interfaces/Time"],
    CLOCK: ["builtin_interfaces/Time"],
    DIAGNOSTICS: ["diagnostic_msgs/DiagnosticStatus", "diagnostic_msgs/KeyValue",
                  "std_msgs/Header", "builtin_interfaces/Time"],
}

# Minimal copies of the real definitions (same fields, so the same type hashes) for machines
# without ROS message packages.
FAKE_MSGS = {
    "builtin_interfaces/msg/Time": "# seconds and nanoseconds\nint32 sec\nuint32 nanosec\n",
    "std_msgs/msg/Header": "# Standard metadata\n\nbuiltin_interfaces/Time stamp\n\nstring frame_id\n",
    JOINT_STATE: "std_msgs/Header header\n\nstring[] name\nfloat64[] position\n"
                 "float64[] velocity\nfloat64[] effort\n",
    CLOCK: "builtin_interfaces/Time clock\n",
    "diagnostic_msgs/msg/KeyValue": "string key\nstring value\n",
    "diagnostic_msgs/msg/DiagnosticStatus": "# levels\nbyte OK=0\nbyte WARN=1\nbyte ERROR=2\n"
                                            "byte STALE=3\n\nbyte level\nstring name\n"
                                            "string message\nstring hardware_id\nKeyValue[] values\n",
    DIAGNOSTICS: "std_msgs/Header header # for timestamp\nDiagnosticStatus[] status # components\n",
}

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
N_JOINT_STATES = 300
CHUNK = 4096  # small chunks so the test bags have many


# ---------------------------------------------------------------------------------------------
# Fixtures: where definitions come from, and message bytes
# ---------------------------------------------------------------------------------------------

def _write_fake_prefix(root: Path, msgs: dict[str, str]) -> Path:
    for type_name, text in msgs.items():
        package, _, name = type_name.split("/")
        marker = root / "share" / "ament_index" / "resource_index" / "packages" / package
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.touch()
        msg_dir = root / "share" / package / "msg"
        msg_dir.mkdir(parents=True, exist_ok=True)
        (msg_dir / f"{name}.msg").write_text(text, encoding="utf-8")
        if type_name in TYPESTORE.types:
            description = {"type_hashes": [
                {"type_name": type_name, "hash_string": TYPESTORE.hash_rihs01(type_name)}]}
            (msg_dir / f"{name}.json").write_text(json.dumps(description), encoding="utf-8")
    return root


@pytest.fixture(scope="module")
def prefixes(tmp_path_factory) -> tuple[str, ...]:
    """The installed message packages if there are any, else a fake prefix."""
    real = md.ament_prefixes()
    try:
        for type_name in TOPICS.values():
            md.find_interface_file(type_name, ".msg", real)
        return real
    except md.DefinitionNotFoundError:
        return (str(_write_fake_prefix(tmp_path_factory.mktemp("fake_prefix"), FAKE_MSGS)),)


def _expected_messages() -> dict[str, list[tuple[int, dict]]]:
    """The test data: (log_time_ns, fields) per topic, including one repeated stamp."""
    out: dict[str, list[tuple[int, dict]]] = {topic: [] for topic in TOPICS}
    for k in range(N_JOINT_STATES):
        stamp_ns = k * 1_000_000 if k != 101 else 100 * 1_000_000  # k=101 repeats stamp 100
        q = [0.001 * k * (j + 1) for j in range(len(JOINTS))]
        fields = {"stamp_ns": stamp_ns, "name": JOINTS, "position": q,
                  "velocity": [10.0 * v for v in q],
                  # every third message has no effort: the case serialize_message pads
                  "effort": [] if k % 3 == 0 else [0.5 * v for v in q]}
        out["/joint_states"].append((1_000_000_000 + k * 1_000_000 + 7, fields))
        if k % 10 == 0:
            out["/clock"].append((1_000_000_000 + k * 1_000_000 + 3, {"stamp_ns": stamp_ns}))
        if k % 50 == 0:
            out["/diagnostics"].append((1_000_000_000 + k * 1_000_000 + 9, {
                "stamp_ns": stamp_ns, "level": 1, "name": "current_driver",
                "message": f"saturated {k}", "values": [("motor1", "2.5"), ("motor2", "-2.5")]}))
    return out


def _time(stamp_ns: int) -> tuple[int, int]:
    return divmod(stamp_ns, 1_000_000_000)


def _rosbags_bytes(topic: str, f: dict) -> bytes:
    types = TYPESTORE.types
    sec, nsec = _time(f["stamp_ns"])
    stamp = types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)
    header = types["std_msgs/msg/Header"](stamp=stamp, frame_id="world")
    if topic == "/joint_states":
        msg = types[JOINT_STATE](header=header, name=f["name"],
                                 position=np.array(f["position"], dtype=np.float64),
                                 velocity=np.array(f["velocity"], dtype=np.float64),
                                 effort=np.array(f["effort"], dtype=np.float64))
    elif topic == "/clock":
        msg = types[CLOCK](clock=stamp)
    else:
        kv = types["diagnostic_msgs/msg/KeyValue"]
        status = types["diagnostic_msgs/msg/DiagnosticStatus"](
            level=f["level"], name=f["name"], message=f["message"], hardware_id="",
            values=[kv(key=k, value=v) for k, v in f["values"]])
        msg = types[DIAGNOSTICS](header=header, status=[status])
    return bytes(TYPESTORE.serialize_cdr(msg, TOPICS[topic]))


def _rclpy_message(topic: str, f: dict):
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header
    sec, nsec = _time(f["stamp_ns"])
    header = Header(stamp=Time(sec=sec, nanosec=nsec), frame_id="world")
    if topic == "/joint_states":
        return JointState(header=header, name=f["name"], position=f["position"],
                          velocity=f["velocity"], effort=f["effort"])
    if topic == "/clock":
        return Clock(clock=Time(sec=sec, nanosec=nsec))
    return DiagnosticArray(header=header, status=[DiagnosticStatus(
        level=bytes([f["level"]]), name=f["name"], message=f["message"],
        values=[KeyValue(key=k, value=v) for k, v in f["values"]])])


def _message_classes():
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    return {"/joint_states": JointState, "/clock": Clock, "/diagnostics": DiagnosticArray}


@pytest.fixture(scope="module")
def rclpy_node():
    """A node in its own context, on a private topic namespace (other runs share the domain)."""
    rclpy = pytest.importorskip("rclpy")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from rclpy.executors import SingleThreadedExecutor
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f"bag_format_test_{os.getpid()}", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    yield node, executor, f"/bag_format_test_{os.getpid()}"
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)


@pytest.fixture(scope="module")
def rclpy_raw_bytes(rclpy_node) -> dict[str, list[bytes]]:
    """The bytes a raw=True subscription receives for each test message, in order."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    node, executor, namespace = rclpy_node
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    received: dict[str, list[bytes]] = {topic: [] for topic in TOPICS}
    publishers = {}
    for topic, cls in _message_classes().items():
        publishers[topic] = node.create_publisher(cls, namespace + topic, qos)
        node.create_subscription(cls, namespace + topic,
                                 lambda data, t=topic: received[t].append(data), qos, raw=True)
    deadline = time.monotonic() + 10.0
    while any(p.get_subscription_count() == 0 for p in publishers.values()):
        assert time.monotonic() < deadline, "raw subscriptions never matched the publishers"
        executor.spin_once(timeout_sec=0.05)
    for topic, items in _expected_messages().items():
        for k, (_, fields) in enumerate(items):
            publishers[topic].publish(_rclpy_message(topic, fields))
            while len(received[topic]) <= k:
                assert time.monotonic() < deadline + 20.0, f"{topic}: message {k} never arrived"
                executor.spin_once(timeout_sec=0.05)
    return received


@pytest.fixture(scope="module", params=["rosbags_cdr", "rclpy_raw"])
def message_bytes(request) -> dict[str, list[tuple[int, bytes, dict]]]:
    """(log_time_ns, raw CDR, expected fields) per topic, from one of the two byte sources."""
    expected = _expected_messages()
    if request.param == "rclpy_raw":
        raw = request.getfixturevalue("rclpy_raw_bytes")
    else:
        raw = {t: [_rosbags_bytes(t, f) for _, f in items] for t, items in expected.items()}
    return {t: [(log, data, f) for (log, f), data in zip(items, raw[t])]
            for t, items in expected.items()}


QOS = {
    "/joint_states": qos_profiles_yaml("reliable", "volatile", "keep_last", 100),
    "/clock": qos_profiles_yaml("best_effort", "volatile", "keep_last", 1),
    "/diagnostics": qos_profiles_yaml("reliable", "transient_local", "keep_last", 10),
}


def _write_bag(bag_dir: Path, message_bytes, prefixes, chunk_size: int = CHUNK) -> Path:
    """Write the test data in log-time order, as a recorder would."""
    with BagWriter(bag_dir, chunk_size, prefixes=prefixes,
                   custom_data={"scenario": "flex2_fixed_point"}) as writer:
        for topic, type_name in TOPICS.items():
            writer.add_topic(topic, type_name, QOS[topic])
        writer.add_attachment("scenario.yaml", "application/yaml", b"controller: lqr_pid\n")
        writer.add_metadata("parameters", {"Ts": "0.001", "mode": "zoh"})
        stream = sorted((log, topic, data) for topic, items in message_bytes.items()
                        for log, data, _ in items)
        for log, topic, data in stream:
            writer.write(topic, data, log, log - 5)
    return bag_dir


@pytest.fixture(scope="module")
def bag(tmp_path_factory, message_bytes, prefixes) -> Path:
    return _write_bag(tmp_path_factory.mktemp("bags") / "run_a", message_bytes, prefixes)


def _mcap_file(bag_dir: Path) -> Path:
    return bag_dir / f"{bag_dir.name}_0.mcap"


def _check_fields(topic: str, msg, f: dict, ros_time=lambda t: (t.sec, t.nanosec)) -> None:
    """A decoded message (any reader's object) carries the expected fields."""
    if topic == "/clock":
        assert ros_time(msg.clock) == _time(f["stamp_ns"])
        return
    assert ros_time(msg.header.stamp) == _time(f["stamp_ns"])
    assert msg.header.frame_id == "world"
    if topic == "/joint_states":
        assert list(msg.name) == f["name"]
        for key in ("position", "velocity", "effort"):
            np.testing.assert_array_equal(np.asarray(getattr(msg, key), dtype=float), f[key])
    else:
        (status,) = msg.status
        level = status.level
        assert (level[0] if isinstance(level, (bytes, bytearray)) else int(level)) == f["level"]
        assert (status.name, status.message) == (f["name"], f["message"])
        assert [(kv.key, kv.value) for kv in status.values] == f["values"]


# ---------------------------------------------------------------------------------------------
# Message definitions
# ---------------------------------------------------------------------------------------------

def test_full_text_follows_rosbag2_layout(tmp_path):
    """Sorted dependencies as written, qualified by package, depth first, each type once."""
    prefix = _write_fake_prefix(tmp_path, {
        "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec\n",
        "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
        "demo_msgs/msg/Inner": "# a comment line\nuint8 KIND=1\nfloat64 x\n",
        "demo_msgs/msg/Outer": "std_msgs/Header header\nInner a # same package\n"
                               "  Inner[4] b\ndemo_msgs/Inner[] c\nstring<=8 short\n",
    })
    text = md.full_text("demo_msgs/msg/Outer", (str(prefix),))
    assert text == (
        "std_msgs/Header header\nInner a # same package\n  Inner[4] b\ndemo_msgs/Inner[] c\n"
        "string<=8 short\n"
        f"\n{SEPARATOR}\nMSG: demo_msgs/Inner\n"
        "# a comment line\nuint8 KIND=1\nfloat64 x\n"
        f"\n{SEPARATOR}\nMSG: std_msgs/Header\n"
        "builtin_interfaces/Time stamp\nstring frame_id\n"
        f"\n{SEPARATOR}\nMSG: builtin_interfaces/Time\n"
        "int32 sec\nuint32 nanosec\n")
    assert md.full_text("demo_msgs/Outer", (str(prefix),)) == text  # short name works too
    with pytest.raises(md.DefinitionNotFoundError):
        md.full_text("demo_msgs/msg/Missing", (str(prefix),))


@pytest.mark.parametrize("type_name", list(TOPICS.values()))
def test_definition_is_the_concatenated_msg_files(type_name, prefixes):
    """The text equals the .msg files joined in rosbag2's order; the hash is the installed one."""
    def msg_file(name: str) -> str:
        path = md.find_interface_file(md.canonical_type_name(name), ".msg", prefixes)
        return path.read_text(encoding="utf-8")

    expected = msg_file(type_name) + "".join(
        f"\n{SEPARATOR}\nMSG: {dep}\n{msg_file(dep)}" for dep in DEPENDENCIES[type_name])
    definition = md.message_definition(type_name, prefixes)
    assert definition.text == expected
    assert definition.encoding == "ros2msg"
    # rosbags computes RIHS01 from the field definitions on its own: an independent check.
    assert definition.type_hash == TYPESTORE.hash_rihs01(type_name)
    assert definition.type_hash.startswith("RIHS01_")


# ---------------------------------------------------------------------------------------------
# QoS strings
# ---------------------------------------------------------------------------------------------

def test_qos_profiles_yaml_layout():
    assert qos_profiles_yaml("best_effort", "transient_local", "keep_last", 7) == textwrap.dedent("""\
        - history: keep_last
          depth: 7
          reliability: best_effort
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false""")
    (parsed,) = parse_qos(qos_profiles_yaml("reliable", "volatile", "keep_all", 0))
    assert (parsed.history.name, parsed.reliability.name, parsed.durability.name) == (
        "KEEP_ALL", "RELIABLE", "VOLATILE")
    two = dump_qos_profiles([qos_profile(deadline_ns=1_500_000_000), qos_profile(depth=1)])
    first, second = yaml.safe_load(two)
    assert first["deadline"] == {"sec": 1, "nsec": 500_000_000} and second["depth"] == 1
    with pytest.raises(ValueError):
        qos_profiles_yaml("sometimes")


def test_writer_refuses_misuse(tmp_path, prefixes):
    writer = BagWriter(tmp_path / "misuse", prefixes=prefixes)
    writer.add_topic("/clock", CLOCK, qos_profiles_yaml())
    assert writer.add_topic("/clock", CLOCK, qos_profiles_yaml()) == 1  # same topic, same channel
    with pytest.raises(ValueError, match="already recorded"):
        writer.add_topic("/clock", JOINT_STATE, qos_profiles_yaml())
    with pytest.raises(ValueError, match="list of mappings"):
        writer.add_topic("/other", CLOCK, "history: keep_last")  # v8-style single mapping
    with pytest.raises(KeyError):
        writer.write("/unknown", b"", 0, 0)
    with pytest.raises(ValueError, match="reserved"):
        writer.add_metadata("rosbag2", {})
    writer.close()
    writer.close()  # closing twice is harmless
    with pytest.raises(ValueError, match="closed"):
        writer.write("/clock", bytes(12), 0, 0)
    with pytest.raises(FileExistsError):
        BagWriter(tmp_path / "misuse", prefixes=prefixes)  # never overwrite a recording


# ---------------------------------------------------------------------------------------------
# The bag as written
# ---------------------------------------------------------------------------------------------

def test_bag_layout_matches_rosbag2(bag, message_bytes, prefixes):
    mcap_path = _mcap_file(bag)
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", mcap_path.name]
    with open(mcap_path, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        assert header.profile == "ros2" and header.library.startswith("arm_recording")
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        channels = {c.topic: c for c in summary.channels.values()}
        records = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = [(a.name, a.media_type, a.data) for a in reader.iter_attachments()]
        assert summary.statistics.chunk_count > 5  # small chunks, as configured
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]

    assert set(schemas) == set(TOPICS.values())
    for topic, type_name in TOPICS.items():
        definition = md.message_definition(type_name, prefixes)
        assert schemas[type_name].encoding == "ros2msg"
        assert schemas[type_name].data.decode() == definition.text
        channel = channels[topic]
        assert channel.message_encoding == "cdr"
        assert schemas[type_name].id == channel.schema_id
        assert channel.metadata == {"offered_qos_profiles": QOS[topic],
                                    "topic_type_hash": definition.type_hash}

    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy"
    assert info["relative_file_paths"] == [mcap_path.name]
    assert (info["compression_format"], info["compression_mode"]) == ("", "")
    assert info["custom_data"] == {"scenario": "flex2_fixed_point"}
    logs = sorted(log for items in message_bytes.values() for log, _, _ in items)
    assert info["message_count"] == len(logs) == summary.statistics.message_count
    assert info["starting_time"]["nanoseconds_since_epoch"] == logs[0]
    assert info["duration"]["nanoseconds"] == logs[-1] - logs[0]
    assert info["files"] == [{"path": mcap_path.name, "starting_time": info["starting_time"],
                              "duration": info["duration"], "message_count": len(logs)}]
    by_topic = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    for topic, type_name in TOPICS.items():
        meta = by_topic[topic]["topic_metadata"]
        assert by_topic[topic]["message_count"] == len(message_bytes[topic])
        assert (meta["type"], meta["serialization_format"]) == (type_name, "cdr")
        assert meta["type_description_hash"] == channels[topic].metadata["topic_type_hash"]
        # The same QoS in both places (rosbags drops every message otherwise): a list in
        # metadata.yaml that is the channel's string, parsed.
        assert isinstance(meta["offered_qos_profiles"], list)
        assert meta["offered_qos_profiles"] == yaml.safe_load(QOS[topic])
    # ... and textually the same lines, indented.
    text = (bag / "metadata.yaml").read_text()
    assert textwrap.indent(QOS["/joint_states"], " " * 10) in text

    # rosbag2's own record holds the bag metadata mapping; our extra records are there too.
    assert yaml.safe_load(records["rosbag2"]["serialized_metadata"]) == info
    assert records["parameters"] == {"Ts": "0.001", "mode": "zoh"}
    assert attachments == [("scenario.yaml", "application/yaml", b"controller: lqr_pid\n")]


def test_rosbags_reads_every_message(bag, message_bytes):
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with AnyReader([bag]) as reader:  # also checks each type hash against the definition
        assert reader.message_count == info["message_count"]
        got: dict[str, list] = {topic: [] for topic in TOPICS}
        for connection, log_time, raw in reader.messages():
            got[connection.topic].append((log_time, reader.deserialize(raw, connection.msgtype)))
        counts = {c.topic: c.msgcount for c in reader.connections}
    for topic, items in message_bytes.items():
        assert counts[topic] == len(items) == len(got[topic])
        for (log, _, fields), (log_read, msg) in zip(items, got[topic]):
            assert log_read == log
            _check_fields(topic, msg, fields)


def test_mcap_ros2_decoder_reads_every_message(bag, message_bytes):
    got: dict[str, list] = {topic: [] for topic in TOPICS}
    with open(_mcap_file(bag), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            got[channel.topic].append((message.log_time, message.publish_time, decoded))
    for topic, items in message_bytes.items():
        assert len(got[topic]) == len(items)
        for (log, _, fields), (log_read, publish, msg) in zip(items, got[topic]):
            assert (log_read, publish) == (log, log - 5)
            _check_fields(topic, msg, fields)


def test_read_bag_reads_every_message_and_record(bag, message_bytes):
    result = read_bag(bag)
    assert not result.truncated and result.truncation_reason == ""
    assert result.undecodable == {}
    assert result.topic_types == TOPICS
    assert result.bag_metadata["message_count"] == sum(map(len, message_bytes.values()))
    for topic, items in message_bytes.items():
        assert [log for log, _ in result.messages[topic]] == [log for log, _, _ in items]
        for (_, _, fields), (_, msg) in zip(items, result.messages[topic]):
            _check_fields(topic, msg, fields)
    assert result.attachment("scenario.yaml").data == b"controller: lqr_pid\n"
    assert result.metadata_named("parameters") == [{"Ts": "0.001", "mode": "zoh"}]
    assert len(result.metadata_named("rosbag2")) == 1
    # A bare .mcap file reads the same.
    bare = read_bag(_mcap_file(bag))
    assert bare.message_counts == result.message_counts and bare.bag_metadata is None


def test_joint_state_arrays_by_stamp(bag, message_bytes):
    stamps, names, position, velocity, effort = arrays = joint_state_arrays(
        read_bag(bag, topics=["/joint_states"]), "/joint_states")
    expected = [f for _, _, f in message_bytes["/joint_states"]]
    kept = [f for k, f in enumerate(expected) if k != 101]  # k=101 repeats the stamp of k=100
    assert arrays.duplicates == 1
    assert names == JOINTS
    np.testing.assert_array_equal(arrays.stamps_ns, [f["stamp_ns"] for f in kept])
    np.testing.assert_allclose(stamps, [f["stamp_ns"] / 1e9 for f in kept])
    assert position.shape == velocity.shape == effort.shape == (len(kept), len(JOINTS))
    np.testing.assert_array_equal(position, [f["position"] for f in kept])
    np.testing.assert_array_equal(velocity, [f["velocity"] for f in kept])
    for row, f in zip(effort, kept):  # empty effort arrays become NaN rows
        np.testing.assert_array_equal(row, f["effort"] or [np.nan] * len(JOINTS))
    with pytest.raises(KeyError):
        joint_state_arrays(read_bag(bag, topics=["/clock"]), "/joint_states")


# ---------------------------------------------------------------------------------------------
# Truncated and killed recordings
# ---------------------------------------------------------------------------------------------

def _messages_in_complete_chunks(mcap_path: Path, cut: int) -> int:
    """Messages in the chunks of the full file that end before byte ``cut`` (from its index)."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk
    with open(mcap_path, "rb") as f:
        indexes = make_reader(f).get_summary().chunk_indexes
        total = 0
        for index in indexes:
            if index.chunk_start_offset + index.chunk_length <= cut:
                f.seek(index.chunk_start_offset + 9)  # past the opcode and length
                chunk = Chunk.read(ReadDataStream(f))
                total += sum(isinstance(r, Message) for r in breakup_chunk(chunk))
    return total


def test_truncated_copy_reads_up_to_the_last_complete_chunk(bag, message_bytes, tmp_path):
    full = _mcap_file(bag)
    data = full.read_bytes()
    cut = len(data) // 2
    copy_dir = tmp_path / bag.name
    copy_dir.mkdir()
    (copy_dir / full.name).write_bytes(data[:cut])
    (copy_dir / "metadata.yaml").write_bytes((bag / "metadata.yaml").read_bytes())

    result = read_bag(copy_dir)
    assert result.truncated
    assert "ends inside" in result.truncation_reason and full.name in result.truncation_reason
    expected_count = _messages_in_complete_chunks(full, cut)
    assert 0 < sum(result.message_counts.values()) == expected_count
    # What was recovered is, per topic, the start of what was written.
    for topic, items in message_bytes.items():
        got = result.messages[topic]
        assert [log for log, _ in got] == [log for log, _, _ in items[:len(got)]]
    assert result.attachment("scenario.yaml").data == b"controller: lqr_pid\n"

    # rosbags needs the footer: it refuses the truncated file instead of reading part of it.
    with pytest.raises(AnyReaderError, match="magic"):
        with AnyReader([copy_dir]):
            pass


def test_first_metadata_reads_the_record_without_the_messages(bag, tmp_path):
    from arm_recording.bag_reader import first_metadata
    assert first_metadata(bag, "parameters") == {"Ts": "0.001", "mode": "zoh"}
    assert first_metadata(_mcap_file(bag), "parameters") == {"Ts": "0.001", "mode": "zoh"}
    assert first_metadata(bag, "no_such_record") is None
    data = _mcap_file(bag).read_bytes()        # a killed recording still has its opening records
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:len(data) // 2])
    assert first_metadata(cut, "parameters") == {"Ts": "0.001", "mode": "zoh"}


@pytest.mark.parametrize("cut", ["mid_header", "record_boundary", "zero_tail"])
def test_read_bag_reports_each_kind_of_damage(bag, tmp_path, cut):
    data = _mcap_file(bag).read_bytes()
    with open(_mcap_file(bag), "rb") as f:
        fourth_chunk = make_reader(f).get_summary().chunk_indexes[3]
    boundary = fourth_chunk.chunk_start_offset
    damaged = {"mid_header": data[:boundary + 4],
               "record_boundary": data[:boundary],
               "zero_tail": data[:boundary] + bytes(5000)}[cut]
    path = tmp_path / "damaged.mcap"
    path.write_bytes(damaged)
    with open(path, "rb") as f:
        scan = scan_mcap(f, len(damaged))
    assert not scan.complete and scan.readable_end == boundary
    result = read_bag(path)
    assert result.truncated and result.truncation_reason.startswith("damaged.mcap: ")
    assert sum(result.message_counts.values()) > 0


@pytest.mark.parametrize("data", [b"", b"\x89MCA"])
def test_read_bag_accepts_a_file_killed_before_its_header(tmp_path, data):
    path = tmp_path / "early_0.mcap"
    path.write_bytes(data)
    result = read_bag(path)
    assert result.truncated and "opening magic" in result.truncation_reason
    assert result.messages == {}


KILLED_WRITER = """
import sys, time
from pathlib import Path
from arm_recording.bag_writer import BagWriter, qos_profiles_yaml
bag_dir, prefix = Path(sys.argv[1]), sys.argv[2]
writer = BagWriter(bag_dir, 4096, prefixes=[prefix] if prefix else None)
writer.add_topic("/clock", "rosgraph_msgs/msg/Clock", qos_profiles_yaml(depth=1))
def clock(k):
    return bytes([0, 1, 0, 0]) + k.to_bytes(4, "little") + bytes(4)
for k in range(1000):
    writer.write("/clock", clock(k), k, k)
writer.flush()
print("FLUSHED", writer.message_count, flush=True)
k, stop = 1000, time.monotonic() + 20
while time.monotonic() < stop:  # keep writing until killed
    writer.write("/clock", clock(k), k, k)
    k += 1
    if k == 3000:   # dozens of 4 KiB chunks finished since the flush, and the writer goes on into the next
        print("WROTE", k, flush=True)
"""


def test_sigkilled_recording_stays_readable(tmp_path, prefixes):
    src = Path(__file__).resolve().parents[2] / "src" / "arm_bringup"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")]))
    bag_dir = tmp_path / "killed"
    prefix = prefixes[0] if len(prefixes) == 1 else ""
    child = subprocess.Popen([sys.executable, "-c", KILLED_WRITER, str(bag_dir), prefix],
                             stdout=subprocess.PIPE, text=True, env=env)
    try:
        line = child.stdout.readline()
        assert line.startswith("FLUSHED"), f"writer did not start: {line!r}"
        line = child.stdout.readline()   # killed once it has written 2000 more, in the middle of a chunk
        assert line.startswith("WROTE"), f"writer stopped: {line!r}"
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=10)
        child.stdout.close()
    assert child.returncode == -signal.SIGKILL

    # metadata.yaml is the one refreshed at the flush: topics listed, counts as flushed.
    info = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["message_count"] == 1000
    assert [t["topic_metadata"]["name"] for t in info["topics_with_message_count"]] == ["/clock"]

    result = read_bag(bag_dir)
    assert result.truncated
    assert "no footer" in result.truncation_reason or "ends inside" in result.truncation_reason
    clocks = result.messages["/clock"]
    # The chunks finished after the flush survive as well: a 4 KiB chunk holds under 100 of these records, so
    # all but the last few of the 3000 written before "WROTE" are in finished chunks.
    assert len(clocks) >= 2900
    assert [log for log, _ in clocks] == list(range(len(clocks)))  # a gap-free prefix
    assert clocks[-1][1].clock.sec == len(clocks) - 1


def test_rosbags_reads_a_complete_file_with_a_stale_metadata_count(bag, message_bytes, tmp_path):
    """If only metadata.yaml is stale (count 0, as after a kill), rosbags still reads it all."""
    copy_dir = tmp_path / bag.name
    copy_dir.mkdir()
    (copy_dir / _mcap_file(bag).name).write_bytes(_mcap_file(bag).read_bytes())
    info = yaml.safe_load((bag / "metadata.yaml").read_text())
    info["rosbag2_bagfile_information"]["message_count"] = 0
    for topic in info["rosbag2_bagfile_information"]["topics_with_message_count"]:
        topic["message_count"] = 0
    (copy_dir / "metadata.yaml").write_text(yaml.safe_dump(info))
    with AnyReader([copy_dir]) as reader:
        assert reader.message_count == 0  # it trusts metadata.yaml for the totals ...
        read = sum(1 for _ in reader.messages())  # ... but reads the messages from the file
    assert read == sum(map(len, message_bytes.values()))


# ---------------------------------------------------------------------------------------------
# Bags recorded as several files
# ---------------------------------------------------------------------------------------------

def test_read_bag_joins_split_files(tmp_path, message_bytes, prefixes):
    """A directory like a split `ros2 bag record`: <bag>_0.mcap, <bag>_1.mcap, metadata.yaml."""
    first = {t: items[: len(items) // 2] for t, items in message_bytes.items()}
    second = {t: items[len(items) // 2:] for t, items in message_bytes.items()}
    a = _write_bag(tmp_path / "split", first, prefixes)
    b = _write_bag(tmp_path / "part2" / "split", second, prefixes)
    (a / "split_1.mcap").write_bytes(_mcap_file(b).read_bytes())
    info = yaml.safe_load((a / "metadata.yaml").read_text())
    info["rosbag2_bagfile_information"]["relative_file_paths"] = ["split_0.mcap", "split_1.mcap"]
    (a / "metadata.yaml").write_text(yaml.safe_dump(info))

    result = read_bag(a)
    assert [p.name for p in result.files] == ["split_0.mcap", "split_1.mcap"]
    assert not result.truncated
    for topic, items in message_bytes.items():
        assert [log for log, _ in result.messages[topic]] == [log for log, _, _ in items]
    (a / "metadata.yaml").unlink()  # without metadata.yaml the files go by their index
    assert [p.name for p in read_bag(a).files] == ["split_0.mcap", "split_1.mcap"]


# ---------------------------------------------------------------------------------------------
# Why the recorder keeps raw bytes (needs rclpy)
# ---------------------------------------------------------------------------------------------

def test_serialize_message_pads_but_raw_bytes_are_exact(rclpy_raw_bytes):
    from rclpy.serialization import serialize_message
    expected = _expected_messages()["/joint_states"]
    k = 0  # effort is empty for k % 3 == 0
    fields = expected[k][1]
    raw = rclpy_raw_bytes["/joint_states"][k]
    assert raw == _rosbags_bytes("/joint_states", fields)  # the wire bytes are exact CDR
    TYPESTORE.deserialize_cdr(raw, JOINT_STATE)
    padded = serialize_message(_rclpy_message("/joint_states", fields))
    # Longer than the wire bytes (and its alignment padding is not even zeroed).
    assert len(padded) > len(raw)
    with pytest.raises(Exception, match="size mismatch"):
        TYPESTORE.deserialize_cdr(padded, JOINT_STATE)


def test_qos_from_discovery_is_what_ros2_bag_record_stores(rclpy_node, rclpy_raw_bytes):
    """Discovered publisher QoS converts to rosbag2's profile: history unknown, depth 0."""
    from arm_recording.bag_writer import qos_profile_from_rclpy
    node, _, namespace = rclpy_node
    (info,) = node.get_publishers_info_by_topic(namespace + "/joint_states")
    profile = qos_profile_from_rclpy(info.qos_profile)
    infinite = {"sec": 9223372036, "nsec": 854775807}
    assert profile == {"history": "unknown", "depth": 0, "reliability": "reliable",
                       "durability": "volatile", "deadline": infinite, "lifespan": infinite,
                       "liveliness": "automatic", "liveliness_lease_duration": infinite,
                       "avoid_ros_namespace_conventions": False}
    assert str(info.topic_type_hash) == md.message_definition(JOINT_STATE).type_hash
