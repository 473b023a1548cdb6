"""`arm reindex` (arm_recording.reindex): a killed recording made complete, the original kept as it was.

The oracle for what the new file holds is the killed file itself, read as it is (bag_reader reads a file without
its summary up to its last complete chunk); rosbags, which refuses a file without a footer, reads the new one.
"""
import hashlib

import pytest

pytest.importorskip("mcap")
pytest.importorskip("rosbags")

from arm_common.errors import EXIT_RECORDING, ArmError, RecordingUnreadable  # noqa: E402
from arm_recording.bag_reader import read_bag  # noqa: E402
from known_bags import raw_messages  # noqa: E402
from arm_recording.readable_part import scan_mcap  # noqa: E402
from arm_recording.bag_writer import RESERVE_NAME, BagWriter  # noqa: E402
from arm_recording.mcap_file import McapFile  # noqa: E402
from arm_recording.reindex import reindex  # noqa: E402
from known_bags import write_bag  # noqa: E402


def sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def complete(path):
    with open(path, "rb") as f:
        return scan_mcap(f, path.stat().st_size).complete


@pytest.fixture
def killed(tmp_path):
    """The known bag, its .mcap cut in the middle (as a SIGKILL leaves it), with the writer's disk reserve."""
    bag = write_bag(tmp_path / "run")
    mcap = bag / "run_0.mcap"
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    (bag / RESERVE_NAME).write_bytes(bytes(1024))
    return bag


def test_a_killed_bag_directory_gets_a_complete_file_and_keeps_the_original_beside_it(killed):
    before, cut = sha(killed / "run_0.mcap"), read_bag(killed / "run_0.mcap")
    _, cut_messages, _ = raw_messages(killed / "run_0.mcap")
    reason, target = reindex(killed)
    assert target == killed and reason == cut.truncation_reason.removeprefix("run_0.mcap: ")
    assert sorted(p.name for p in killed.iterdir()) == ["metadata.yaml", "run_0.mcap", "run_0.mcap.truncated"]
    assert sha(killed / "run_0.mcap.truncated") == before and complete(killed / "run_0.mcap")
    new = read_bag(killed)
    assert not new.truncated and new.message_counts == cut.message_counts
    assert raw_messages(killed)[1] == cut_messages            # every message, its log time and bytes
    assert new.bag_metadata["message_count"] == sum(cut.message_counts.values())
    assert new.metadata_named("arm_reindex") == [{"truncated": reason, "original": "run_0.mcap.truncated"}]
    assert new.metadata_named("arm_run") == cut.metadata_named("arm_run") and len(new.metadata_named("rosbag2")) == 1
    from rosbags.highlevel import AnyReader
    with AnyReader([killed]) as reader:
        assert sum(1 for _ in reader.messages()) == sum(cut.message_counts.values())


def test_a_complete_recording_is_left_as_it_is(tmp_path):
    bag = write_bag(tmp_path / "run")
    before = {p.name: sha(p) for p in bag.iterdir()}
    assert reindex(bag) == ("", None)
    assert {p.name: sha(p) for p in bag.iterdir()} == before


def test_a_killed_bare_file_gets_a_bag_directory_beside_it(killed, tmp_path):
    bare = tmp_path / "loose.mcap"
    bare.write_bytes((killed / "run_0.mcap").read_bytes())
    before = sha(bare)
    reason, target = reindex(bare)
    assert target == tmp_path / "loose_reindexed" and reason
    assert sorted(p.name for p in target.iterdir()) == ["loose_reindexed_0.mcap", "metadata.yaml"]
    assert sha(bare) == before
    assert read_bag(target).metadata_named("arm_reindex") == [{"truncated": reason, "original": "loose.mcap"}]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]    # no staging left
    with pytest.raises(RecordingUnreadable, match=f"{target} exists already: move it away to reindex {bare} again"):
        reindex(bare)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_there_must_be_a_recording(tmp_path):
    with pytest.raises(RecordingUnreadable, match="no recording at"):
        reindex(tmp_path / "nothing")


def test_what_cannot_be_carried_over_is_said(tmp_path):
    """A channel whose schema is missing, messages of a channel never declared, a QoS text metadata.yaml cannot
    carry (its topic is kept without it), in a file that was killed."""
    path = tmp_path / "odd.mcap"
    with open(path, "wb") as f:
        writer = McapFile(f, 1 << 20)
        writer.start("ros2", "test")
        string = writer.register_schema("std_msgs/msg/String", "ros2msg", b"string data\n")
        writer.register_channel("/orphan", "cdr", 9, {})
        writer.register_channel("/odd_qos", "cdr", string, {"offered_qos_profiles": "- depth: 1.5\n"})
        for i in range(3):
            writer.add_message(1, log_time=i, data=b"x", publish_time=i)
            writer.add_message(7, log_time=i, data=b"y", publish_time=i)
            writer.add_message(2, log_time=i, data=b"\x00\x01\x00\x00\x02\x00\x00\x00z\x00", publish_time=i)
        writer.flush()
    reason, target = reindex(path)
    assert reason.endswith("; not carried over: 1 channel '/orphan' (no usable schema), 3 messages of channel 1, "
                           "3 messages of channel 7")
    new = read_bag(target)
    assert new.topic_types == {"/odd_qos": "std_msgs/msg/String"}
    assert [m.data for _, m in new.messages["/odd_qos"]] == ["z"] * 3
    assert new.bag_metadata["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"] == []


def test_a_damaged_chunk_ends_what_is_carried_over_and_says_why(killed):
    data = bytearray((killed / "run_0.mcap").read_bytes())
    at = data.index(b"zstd") + 40        # inside the first chunk's compressed records
    data[at] ^= 0xFF
    (killed / "run_0.mcap").write_bytes(bytes(data))
    reason, _ = reindex(killed)
    assert reason.startswith("unreadable record: ")


@pytest.mark.disk_size("600k")
def test_without_room_for_the_new_file_the_recording_stays_as_it_was(small_disk):
    bag = small_disk / "run"
    writer = BagWriter(bag, storage_chunk_size=4096)
    writer.add_topic("/a", "std_msgs/msg/String", "")
    k = 0
    while (bag / "run_0.mcap").stat().st_size < 330_000:   # incompressible, so that two copies do not fit
        writer.write("/a", hashlib.sha512(str(k).encode()).digest() * 8, k, k)
        k += 1
    writer.abandon()
    before = {p.name: sha(p) for p in bag.iterdir()}
    with pytest.raises(ArmError, match=f"cannot reindex {bag}: No space left on device; the recording is unchanged"
                                       ) as err:
        reindex(bag)
    assert err.value.exit_code == EXIT_RECORDING
    assert {p.name: sha(p) for p in bag.iterdir()} == before
    assert [p.name for p in small_disk.iterdir()] == ["run"]          # the staging folder is gone
