"""The rosbag2 MCAP bag as BagWriter writes it (arm_recording.bag_writer).

Bags written by ``BagWriter`` are read back with independent readers: ``rosbags`` (``AnyReader``, which also
checks every type hash against the stored definition), ``mcap``'s own reader with ``mcap_ros2``'s
``DecoderFactory``, and our ``read_bag`` for a killed recording (the others refuse a file without a footer).

Message bytes come from two sources (the ``message_bytes`` fixture, conftest.py): ``rosbags``' CDR serializer,
exact-size CDR without any ROS installation, and a real rclpy publisher to a ``raw=True`` subscription in this
process, i.e. the bytes the recorder sees. Message definitions come from ``AMENT_PREFIX_PATH`` when it holds the
ROS message packages, and otherwise from a small fake ament prefix, so a ROS-less machine runs the rest.
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

pytest.importorskip("mcap")
pytest.importorskip("mcap_ros2")
pytest.importorskip("rosbags")

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

from arm_recording import message_definitions as md  # noqa: E402
from arm_recording.bag_reader import read_bag  # noqa: E402
from arm_recording.bag_writer import BagWriter  # noqa: E402
from arm_recording.qos_profiles import qos_profiles_yaml  # noqa: E402
from known_bags import (CLOCK, JOINT_STATE, STANDARD_QOS, STANDARD_TOPICS, check_standard_fields,  # noqa: E402
                        mcap_file)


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


def test_bag_layout_matches_rosbag2(standard_bag, message_bytes, prefixes):
    mcap_path = mcap_file(standard_bag)
    assert sorted(p.name for p in standard_bag.iterdir()) == ["metadata.yaml", mcap_path.name]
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
    info = yaml.safe_load((standard_bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]

    assert set(schemas) == set(STANDARD_TOPICS.values())
    for topic, type_name in STANDARD_TOPICS.items():
        definition = md.message_definition(type_name, prefixes)
        assert schemas[type_name].encoding == "ros2msg"
        assert schemas[type_name].data.decode() == definition.text
        channel = channels[topic]
        assert channel.message_encoding == "cdr"
        assert schemas[type_name].id == channel.schema_id
        assert channel.metadata == {"offered_qos_profiles": STANDARD_QOS[topic],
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
    for topic, type_name in STANDARD_TOPICS.items():
        meta = by_topic[topic]["topic_metadata"]
        assert by_topic[topic]["message_count"] == len(message_bytes[topic])
        assert (meta["type"], meta["serialization_format"]) == (type_name, "cdr")
        assert meta["type_description_hash"] == channels[topic].metadata["topic_type_hash"]
        # The same QoS in both places (rosbags drops every message otherwise): a list in
        # metadata.yaml that is the channel's string, parsed.
        assert isinstance(meta["offered_qos_profiles"], list)
        assert meta["offered_qos_profiles"] == yaml.safe_load(STANDARD_QOS[topic])
    # ... and textually the same lines, indented.
    text = (standard_bag / "metadata.yaml").read_text()
    assert textwrap.indent(STANDARD_QOS["/joint_states"], " " * 10) in text

    # rosbag2's own record holds the bag metadata mapping; our extra records are there too.
    assert yaml.safe_load(records["rosbag2"]["serialized_metadata"]) == info
    assert records["parameters"] == {"Ts": "0.001", "mode": "zoh"}
    assert attachments == [("scenario.yaml", "application/yaml", b"controller: lqr_pid\n")]


def test_rosbags_reads_every_message(standard_bag, message_bytes):
    info = yaml.safe_load((standard_bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with AnyReader([standard_bag]) as reader:  # also checks each type hash against the definition
        assert reader.message_count == info["message_count"]
        got: dict[str, list] = {topic: [] for topic in STANDARD_TOPICS}
        for connection, log_time, raw in reader.messages():
            got[connection.topic].append((log_time, reader.deserialize(raw, connection.msgtype)))
        counts = {c.topic: c.msgcount for c in reader.connections}
    for topic, items in message_bytes.items():
        assert counts[topic] == len(items) == len(got[topic])
        for (log, _, fields), (log_read, msg) in zip(items, got[topic]):
            assert log_read == log
            check_standard_fields(topic, msg, fields)


def test_mcap_ros2_decoder_reads_every_message(standard_bag, message_bytes):
    got: dict[str, list] = {topic: [] for topic in STANDARD_TOPICS}
    with open(mcap_file(standard_bag), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            got[channel.topic].append((message.log_time, message.publish_time, decoded))
    for topic, items in message_bytes.items():
        assert len(got[topic]) == len(items)
        for (log, _, fields), (log_read, publish, msg) in zip(items, got[topic]):
            assert (log_read, publish) == (log, log - 5)
            check_standard_fields(topic, msg, fields)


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
    package = Path(__file__).resolve().parents[1]   # the writer under test, in the child too
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(package), os.environ.get("PYTHONPATH", "")]))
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


def test_rosbags_reads_a_complete_file_with_a_stale_metadata_count(standard_bag, message_bytes, tmp_path):
    """If only metadata.yaml is stale (count 0, as after a kill), rosbags still reads it all."""
    copy_dir = tmp_path / standard_bag.name
    copy_dir.mkdir()
    (copy_dir / mcap_file(standard_bag).name).write_bytes(mcap_file(standard_bag).read_bytes())
    info = yaml.safe_load((standard_bag / "metadata.yaml").read_text())
    info["rosbag2_bagfile_information"]["message_count"] = 0
    for topic in info["rosbag2_bagfile_information"]["topics_with_message_count"]:
        topic["message_count"] = 0
    (copy_dir / "metadata.yaml").write_text(yaml.safe_dump(info))
    with AnyReader([copy_dir]) as reader:
        assert reader.message_count == 0  # it trusts metadata.yaml for the totals ...
        read = sum(1 for _ in reader.messages())  # ... but reads the messages from the file
    assert read == sum(map(len, message_bytes.values()))


def metadata(bag_dir: Path) -> dict:
    return yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def test_refusals_name_what_is_wrong(tmp_path, prefixes):
    with pytest.raises(ValueError, match="^storage_chunk_size 1023 is below 1 KiB$"):
        BagWriter(tmp_path / "small", 1023, prefixes=prefixes)
    writer = BagWriter(tmp_path / "w", 1024, prefixes=prefixes)
    writer.add_topic("/clock", CLOCK, qos_profiles_yaml())
    with pytest.raises(ValueError, match=f"^topic /clock is already recorded as {CLOCK}, not {JOINT_STATE}$"):
        writer.add_topic("/clock", JOINT_STATE, qos_profiles_yaml())
    with pytest.raises(KeyError, match="topic /unknown was not added to the bag"):
        writer.write("/unknown", b"", 0, 0)
    with pytest.raises(ValueError, match="^the metadata name 'rosbag2' is reserved for the bag metadata$"):
        writer.add_metadata("rosbag2", {})
    writer.close()
    for late in (lambda: writer.add_topic("/a", CLOCK, ""), lambda: writer.add_metadata("m", {}),
                 lambda: writer.add_attachment("a", "text/plain", b""), writer.flush,
                 lambda: writer.write("/unknown", b"", 0, 0)):
        with pytest.raises(ValueError, match=f"^bag {tmp_path / 'w'} is closed$"):
            late()
    assert writer.abandon()                      # closed already: nothing to abandon


def test_metadata_yaml_follows_the_recording_from_its_start(tmp_path, prefixes):
    writer = BagWriter(tmp_path / "run" / "deep", 4096, prefixes=prefixes, custom_data={"k": 1}, ros_distro="kilted")
    assert writer.bag_dir == tmp_path / "run" / "deep" and writer.mcap_path.name == "deep_0.mcap"
    empty = metadata(writer.bag_dir)
    assert (empty["message_count"], empty["topics_with_message_count"], empty["ros_distro"]) == (0, [], "kilted")
    assert empty["custom_data"] == {"k": "1"} and empty["relative_file_paths"] == ["deep_0.mcap"]
    writer.add_topic("/clock", CLOCK, qos_profiles_yaml())
    assert [t["topic_metadata"]["name"] for t in metadata(writer.bag_dir)["topics_with_message_count"]] == ["/clock"]
    clock = b"\x00\x01\x00\x00" + bytes(8)
    for log in (50, 20, 90, 70):                 # the log times as received, not sorted
        writer.write("/clock", clock, log, log)
    assert metadata(writer.bag_dir)["message_count"] == 0          # a chunk not yet finished is not counted
    assert writer.message_count == 4 and writer.topic_message_counts() == {"/clock": 4}
    writer.flush()
    flushed = metadata(writer.bag_dir)
    assert flushed["message_count"] == 4 and flushed["topics_with_message_count"][0]["message_count"] == 4
    assert (flushed["starting_time"]["nanoseconds_since_epoch"], flushed["duration"]["nanoseconds"]) == (20, 70)
    writer.close()
    assert metadata(writer.bag_dir) == flushed
    assert sorted(p.name for p in writer.bag_dir.iterdir()) == ["deep_0.mcap", "metadata.yaml"]


def test_one_schema_serves_every_topic_of_its_type(tmp_path, prefixes):
    with BagWriter(tmp_path / "two", prefixes=prefixes) as writer:
        assert [writer.add_topic(t, CLOCK, qos_profiles_yaml()) for t in ("/a", "/b")] == [1, 2]
        writer.add_topic("/c", JOINT_STATE, qos_profiles_yaml())
    with open(mcap_file(tmp_path / "two"), "rb") as f:
        summary = make_reader(f).get_summary()
    assert sorted(s.name for s in summary.schemas.values()) == [CLOCK, JOINT_STATE]
    assert {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()} == {
        "/a": CLOCK, "/b": CLOCK, "/c": JOINT_STATE}


def test_attachments_and_metadata_are_stored_as_given(tmp_path, prefixes):
    import time
    before = time.time_ns()
    with BagWriter(tmp_path / "att", prefixes=prefixes) as writer:
        writer.add_attachment("now.txt", "text/plain", bytearray(b"hi"))
        writer.add_attachment("then.txt", "text/plain", b"old", log_time_ns=5, create_time_ns=3)
        writer.add_metadata("numbers", {1: 2.5, "k": True})
    after = time.time_ns()
    with open(mcap_file(tmp_path / "att"), "rb") as f:
        reader = make_reader(f)
        attachments = {a.name: a for a in reader.iter_attachments()}
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    now = attachments["now.txt"]
    assert before <= now.log_time == now.create_time <= after and now.data == b"hi"
    assert (attachments["then.txt"].log_time, attachments["then.txt"].create_time) == (5, 3)
    assert records["numbers"] == {"1": "2.5", "k": "True"}


def test_the_disk_reserve_is_there_while_the_bag_is_open(tmp_path, prefixes):
    from arm_recording.bag_writer import RESERVE_NAME
    writer = BagWriter(tmp_path / "r", prefixes=prefixes)
    assert writer.reserve_path == tmp_path / "r" / RESERVE_NAME and RESERVE_NAME.startswith(".")
    assert writer.reserve_path.stat().st_size > 0 and not any(writer.reserve_path.read_bytes())
    writer.close()
    assert not writer.reserve_path.exists()


def test_by_default_a_chunk_closes_at_128_kib(tmp_path, prefixes):
    with BagWriter(tmp_path / "big", prefixes=prefixes) as writer:
        writer.add_topic("/clock", CLOCK, qos_profiles_yaml())
        for k in range(6000):                    # 12-byte messages in 43-byte records: about 260 KB
            writer.write("/clock", b"\x00\x01\x00\x00" + k.to_bytes(8, "little"), k, k)
    with open(mcap_file(tmp_path / "big"), "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    # The first chunk closes with the first record that takes it to 128 KiB or more; the rest is the second.
    assert [c.uncompressed_size for c in chunks] == [math.ceil(128 * 1024 / 43) * 43,
                                                    (6000 - math.ceil(128 * 1024 / 43)) * 43]


def test_a_close_that_fails_for_another_reason_still_releases_the_file(tmp_path, prefixes):
    writer = BagWriter(tmp_path / "x", prefixes=prefixes)
    writer.add_topic("/clock", CLOCK, qos_profiles_yaml())

    def broken():
        raise RuntimeError("broken")
    writer._writer.finish = broken
    with pytest.raises(RuntimeError, match="broken"):
        writer.close()
    assert not writer.reserve_path.exists()
    with pytest.raises(ValueError, match="is closed"):
        writer.write("/clock", bytes(12), 0, 0)
    writer.close()                                # closed already
