"""A split recording (BagWriter's max_bag_size / max_bag_duration), as `ros2 bag record` splits one: numbered files
in one directory, each complete, listed in metadata.yaml; read whole by our reader and by rosbags (the second
implementation); a writer killed mid-file leaves every closed file whole."""
import random
import shutil

import pytest
import yaml

from arm_recording.bag_reader import read_bag
from arm_recording.bag_stream import BagStream
from arm_recording.bag_writer import BagWriter
from arm_recording.qos_profiles import qos_profiles_yaml
from arm_recording.readable_part import scan_mcap

PAYLOAD = 200


def data(i: int) -> bytes:
    """Message i's bytes: its number, then noise (zstd cannot shrink it, so the file's size is the messages')."""
    return i.to_bytes(4, "little") + random.Random(i).randbytes(PAYLOAD - 4)


def written(bag_dir, n, close=True, **limits):
    """n messages on /a, 1 ms apart from t = 1 s (log time), chunks of 1 KiB."""
    w = BagWriter(bag_dir, 1024, **limits)
    w.add_topic("/a", "std_msgs/msg/String", qos_profiles_yaml())
    for i in range(n):
        w.write("/a", data(i), 1_000_000_000 + i * 1_000_000, 0)
    if close:
        w.close()
    return w


def info(bag_dir):
    return yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def complete(path) -> bool:
    with open(path, "rb") as f:
        return scan_mcap(f, path.stat().st_size).complete


def test_a_size_limit_splits_into_numbered_files_each_at_least_that_size(tmp_path):
    w = written(tmp_path / "run", 400, max_bag_size=20_000)
    files = sorted((tmp_path / "run").glob("*.mcap"))
    assert w.files == [tmp_path / "run" / f"run_{k}.mcap" for k in range(len(files))] and len(files) >= 3
    meta = info(tmp_path / "run")
    assert meta["relative_file_paths"] == [f.name for f in w.files]
    # A file is split off at the first message after it holds the limit on disk: a full file is at least the
    # limit, and exceeds it by less than a chunk and its summary.
    for f in w.files[:-1]:
        assert 20_000 <= f.stat().st_size < 20_000 + 1024 + 4096, f
    assert all(complete(f) for f in w.files)
    counts = [entry["message_count"] for entry in meta["files"]]
    assert sum(counts) == 400 == meta["message_count"] and min(counts) > 0


def test_a_duration_limit_gives_each_file_that_long_a_stretch_of_messages(tmp_path):
    """1 ms apart and 0.1 s a file: file k holds messages 100 k to 100 k + 99, and says so."""
    written(tmp_path / "run", 350, max_bag_duration=0.1)
    meta = info(tmp_path / "run")
    assert meta["relative_file_paths"] == [f"run_{k}.mcap" for k in range(4)]
    starts = [entry["starting_time"]["nanoseconds_since_epoch"] for entry in meta["files"]]
    assert starts == [1_000_000_000 + 100_000_000 * k for k in range(4)]
    assert [entry["duration"]["nanoseconds"] for entry in meta["files"]] == [99_000_000] * 3 + [49_000_000]
    assert [entry["message_count"] for entry in meta["files"]] == [100, 100, 100, 50]
    for k in range(4):
        stream = BagStream(tmp_path / "run" / f"run_{k}.mcap")
        assert [payload for _, _, payload in stream] == [data(i) for i in range(100 * k, min(100 * k + 100, 350))]
    assert meta["duration"]["nanoseconds"] == 349_000_000 and meta["message_count"] == 350


def test_a_split_bag_reads_whole_in_order_by_us_and_by_rosbags(tmp_path):
    rosbags = pytest.importorskip("rosbags.rosbag2")
    w = written(tmp_path / "run", 300, max_bag_size=10_000)
    assert len(w.files) > 2
    ours = read_bag(tmp_path / "run", raw_topics=["/a"])
    assert [payload for _, payload in ours.raw["/a"]] == [data(i) for i in range(300)] and not ours.truncated
    with rosbags.Reader(tmp_path / "run") as reader:
        assert reader.message_count == 300
        theirs = [(t, bytes(raw)) for _, t, raw in reader.messages()]
    assert theirs == [(1_000_000_000 + i * 1_000_000, data(i)) for i in range(300)]


def test_every_file_split_off_is_whole_when_the_writer_is_killed(tmp_path):
    """A kill: the files as the disk has them while the writer is still writing the last one."""
    w = written(tmp_path / "live", 300, close=False, max_bag_size=10_000)
    shutil.copytree(tmp_path / "live", tmp_path / "killed")
    w.close()
    killed = sorted((tmp_path / "killed").glob("*.mcap"))
    assert len(killed) >= 3
    assert all(complete(f) for f in killed[:-1]) and not complete(killed[-1])
    assert info(tmp_path / "killed")["relative_file_paths"] == [f.name for f in killed]
    bag = read_bag(tmp_path / "killed", raw_topics=["/a"])
    got = [payload for _, payload in bag.raw["/a"]]
    assert bag.truncated and bag.truncation_reason.startswith(killed[-1].name)
    # all but the chunk still open: 1 KiB holds at most five of these messages
    assert 300 - 5 <= len(got) <= 300 and got == [data(i) for i in range(len(got))]


def test_no_limit_is_one_file_and_a_negative_limit_is_refused(tmp_path):
    w = written(tmp_path / "one", 300)
    assert w.files == [tmp_path / "one" / "one_0.mcap"] and info(tmp_path / "one")["message_count"] == 300
    with pytest.raises(ValueError, match="must be >= 0"):
        BagWriter(tmp_path / "bad", max_bag_size=-1)
    with pytest.raises(ValueError, match="must be >= 0"):
        BagWriter(tmp_path / "bad2", max_bag_duration=-0.1)


def test_topics_added_after_a_split_and_records_go_to_the_file_being_written(tmp_path):
    w = BagWriter(tmp_path / "run", 1024, max_bag_duration=0.5)
    w.add_topic("/a", "std_msgs/msg/String", qos_profiles_yaml())
    w.write("/a", data(0), 0, 0)
    w.write("/a", data(1), 600_000_000, 0)          # 0.6 s on: the second file
    w.add_topic("/b", "std_msgs/msg/String", qos_profiles_yaml())
    w.write("/b", data(2), 700_000_000, 0)
    w.add_metadata("late", {"k": "v"})
    w.close()
    stream = BagStream(tmp_path / "run")
    assert [(t, topic) for t, topic, _ in stream] == [(0, "/a"), (600_000_000, "/a"), (700_000_000, "/b")]
    assert [(r.name, r.file.name) for r in stream.metadata if r.name != "rosbag2"] == [("late", "run_1.mcap")]
    assert [r.file.name for r in stream.metadata if r.name == "rosbag2"] == ["run_0.mcap", "run_1.mcap"]
    assert {t["topic_metadata"]["name"]: t["message_count"]
            for t in info(tmp_path / "run")["topics_with_message_count"]} == {"/a": 2, "/b": 1}


def test_each_file_is_a_whole_mcap_that_mcaps_indexed_reader_reads(tmp_path):
    """mcap's reader goes through each file's own summary (its index): together they hold every message once."""
    from mcap.reader import make_reader
    w = written(tmp_path / "run", 300, max_bag_size=10_000)
    got = []
    for f in w.files:
        with open(f, "rb") as stream:
            reader = make_reader(stream)
            assert reader.get_summary().statistics.message_count > 0
            got += [(m.log_time, bytes(m.data)) for _, _, m in reader.iter_messages(log_time_order=True)]
    assert got == [(1_000_000_000 + i * 1_000_000, data(i)) for i in range(300)]
