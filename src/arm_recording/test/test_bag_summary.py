"""`arm info`'s summary (arm_recording.bag_summary) of bags whose every message the test chose: counts, spans and
rates per topic and per file, the simulated span from the states' stamps, the run's description from its records
and topic, and the one screen of text."""
import shutil

import pytest

from arm_common import run_description as rd
from arm_recording.bag_summary import Span, cdr_string, summarize, text
from arm_recording.bag_writer import BagWriter
from arm_recording.qos_profiles import qos_profiles_yaml
from known_bags import T0, run_bag, string_cdr

def test_counts_spans_and_rates_per_topic_and_for_the_bag(tmp_path):
    run_bag(tmp_path / "run")
    s = summarize(tmp_path / "run")
    assert (s.spans["/joint_states"].count, s.spans["/clock"].count, s.spans[rd.TOPIC].count) == (300, 30, 1)
    assert s.spans["/joint_states"].rate_hz == pytest.approx(1000.0)        # 299 intervals of 1 ms
    assert s.spans["/clock"].rate_hz == pytest.approx(29 / 0.290)
    assert s.spans[rd.TOPIC].rate_hz == 0.0                                 # one message: no rate
    assert (s.whole.count, s.whole.first_ns, s.whole.last_ns) == (331, T0, T0 + 299_000_000)
    assert s.whole.duration_s == pytest.approx(0.299)
    assert s.sim_span_ns == (500_000_000, 799_000_000)
    assert s.topics["/clock"].type == "rosgraph_msgs/msg/Clock" and s.storage == "mcap"
    assert s.hashes["/joint_states"].startswith("RIHS01_")
    assert [f.path.name for f in s.files] == ["run_0.mcap"] and s.files[0].complete and s.truncation_reason == ""
    assert s.size == (tmp_path / "run" / "run_0.mcap").stat().st_size


def test_the_description_is_the_records_then_what_the_nodes_published(tmp_path):
    run_bag(tmp_path / "run")
    info = summarize(tmp_path / "run").run_info
    assert info["system"] == "flex2" and info["overrides"] == {"controller": "pd"}
    assert info["window"] == [0.5, 0.6]        # the sim's own description wins, as arm_analysis.load reads it


def test_a_split_bag_is_counted_per_file(tmp_path):
    w = run_bag(tmp_path / "run", max_bag_duration=0.1)
    s = summarize(tmp_path / "run")
    assert [f.path for f in s.files] == w.files and len(w.files) == 3
    # states 0-99 (+ the description, + 10 clocks), 100-199 (+ 10), 200-299 (+ 10)
    assert [f.span.count for f in s.files] == [111, 110, 110]
    assert [f.span.first_ns for f in s.files] == [T0, T0 + 100_000_000, T0 + 200_000_000]
    assert s.whole.count == 331


def test_a_killed_file_is_said_incomplete(tmp_path):
    w = run_bag(tmp_path / "live", close=False, max_bag_duration=0.1)
    shutil.copytree(tmp_path / "live", tmp_path / "killed")
    w.close()
    s = summarize(tmp_path / "killed")
    assert [f.complete for f in s.files] == [True, True, False]
    assert s.truncation_reason.startswith("live_2.mcap: ")   # the files keep the names they were written with
    assert "incomplete: arm reindex makes it whole" in text(s)


def test_the_screen_says_what_ros2_bag_info_says_and_the_run(tmp_path):
    run_bag(tmp_path / "run")
    screen = text(summarize(tmp_path / "run"))
    lines = screen.splitlines()
    assert lines[0] == "Files:             run_0.mcap"
    assert "Storage id:        mcap" in lines and "Duration:          0.299 s" in lines
    assert "Messages:          331" in lines
    assert "Simulated time:    0.5 to 0.799 s (/joint_states stamps)" in lines
    assert "Run:               flex2 flex2-point (controller=pd); window [0.5, 0.6] s" in lines
    assert ("Topic information: Topic: /arm/run_description | Type: std_msgs/msg/String | Count: 1 | Rate: 0.0 Hz"
            in lines)
    assert "                   Topic: /joint_states | Type: sensor_msgs/msg/JointState | Count: 300 | Rate: 1000.0 Hz" \
        in lines
    assert lines[-1].startswith("File:              run_0.mcap | ") and lines[-1].endswith(" | 331 messages | 0.299 s")


def test_a_foreign_bag_is_not_described(tmp_path):
    w = BagWriter(tmp_path / "x", 1024)
    w.add_topic("/a", "std_msgs/msg/String", qos_profiles_yaml())
    w.write("/a", string_cdr("hi"), 5, 5)
    w.close()
    screen = text(summarize(tmp_path / "x"))
    assert "Run:               not described (no arm_run record and no /arm/run_description)" in screen
    assert "Simulated time" not in screen


def test_a_string_message_reads_back_from_its_cdr():
    assert cdr_string(string_cdr("a {\"b\": 1} é")) == "a {\"b\": 1} é"
    assert cdr_string(b"\x00\x00\x00\x00" + (3).to_bytes(4, "big") + b"ok\0") == "ok"     # big-endian CDR
    assert cdr_string(string_cdr("")) == ""


def test_a_span_counts_and_rates():
    s = Span()
    assert (s.duration_s, s.rate_hz) == (0.0, 0.0)
    for t in (3_000_000_000, 1_000_000_000, 2_000_000_000):
        s.add(t)
    assert (s.count, s.first_ns, s.last_ns, s.duration_s, s.rate_hz) == (3, 1_000_000_000, 3_000_000_000, 2.0, 1.0)
    same = Span()
    same.add(5)
    same.add(5)
    assert same.rate_hz == 0.0


@pytest.mark.parametrize("damage, words", [("record", "its arm_run metadata is not JSON"),
                                           ("bytes", "a /arm/run_description message is not a std_msgs/String"),
                                           ("text", "/arm/run_description")])
def test_a_damaged_description_is_one_line_naming_it(tmp_path, damage, words):
    from arm_common.errors import RecordingUnreadable
    w = BagWriter(tmp_path / "x", 1024)
    w.add_topic(rd.TOPIC, rd.TYPE, qos_profiles_yaml())
    if damage == "record":
        w.add_metadata("arm_run", {"system": "{not json"})
    w.write(rd.TOPIC, {"record": string_cdr("{}"), "bytes": b"\x00\x01\x00\x00\xff\xff",
                       "text": string_cdr("not a description")}[damage], 5, 5)
    w.close()
    with pytest.raises(RecordingUnreadable, match=words) as err:
        summarize(tmp_path / "x")
    assert str(err.value).startswith(f"{tmp_path / 'x'}: ") and str(err.value).endswith(": the recording is damaged")
    assert "\n" not in str(err.value)


@pytest.fixture
def utc(monkeypatch):
    """Wall-clock times printed in UTC, whatever the machine's zone."""
    import time
    monkeypatch.setenv("TZ", "UTC")
    time.tzset()
    yield
    monkeypatch.undo()
    time.tzset()


def test_the_whole_screen_of_a_split_bag(tmp_path, utc):
    import time
    run_bag(tmp_path / "run", max_bag_duration=0.1)
    s = summarize(tmp_path / "run")
    start = time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(T0 / 1e9)) + f".{T0 % 10**9 // 10**6:03d}"
    lines = text(s).splitlines()
    assert lines[:8] == ["Files:             run_0.mcap, run_1.mcap, run_2.mcap",
                         f"Bag size:          {s.size / 1024:.1f} KiB in 3 files",
                         "Storage id:        mcap", "Duration:          0.299 s", f"Start:             {start}",
                         f"End:               {start[:-3]}{(T0 // 10**6 + 299) % 1000:03d}",
                         "Messages:          331", "Simulated time:    0.5 to 0.799 s (/joint_states stamps)"]
    assert [line.split(" | ")[2:] for line in lines if line.startswith("File:")] == [
        ["111 messages", "0.099 s"], ["110 messages", "0.099 s"], ["110 messages", "0.099 s"]]


def test_sizes_in_binary_units_and_times_to_the_millisecond(utc):
    from arm_recording.bag_summary import _run_line, _size, _when
    assert [_size(n) for n in (0, 1023, 1024, 1536, 1024**2 - 1, 1024**2, 5 * 1024**3, 3 * 1024**4)] == \
        ["0 B", "1023 B", "1.0 KiB", "1.5 KiB", "1024.0 KiB", "1.0 MiB", "5.0 GiB", "3072.0 GiB"]
    assert _when(None) == "-" and _when(1_500_000_000_123_456_789) == "2017-07-14 02:40:00.123"
    assert _run_line({}) == "not described (no arm_run record and no /arm/run_description)"
    assert _run_line({"scenario": "s"}) == "? s" and _run_line({"system": "x"}) == "x ?"
    assert _run_line({"system": "x", "scenario": "s", "overrides": {"a": 1, "b": 2}, "window": [1, 2.5]}) == \
        "x s (a=1, b=2); window [1, 2.5] s"


def test_a_span_of_one_message_has_no_rate_and_of_two_has_one():
    one, two = Span(), Span()
    one.add(10**9)
    two.add(10**9)
    two.add(3 * 10**9)
    assert one.rate_hz == 0.0 and two.rate_hz == 0.5 and Span().first_ns is None and Span().last_ns is None


def test_a_string_of_big_endian_cdr_and_a_message_too_short_to_say():
    assert cdr_string(b"\x00\x00" + b"\x00\x00" + (2).to_bytes(4, "big") + b"k\0") == "k"
    with pytest.raises(Exception):
        cdr_string(b"\x00")


def test_a_state_of_exactly_a_stamp_counts_in_the_simulated_span(tmp_path):
    from arm_common.cdr import encode_clock
    w = BagWriter(tmp_path / "x", 1024)
    w.add_topic("/joint_states", "sensor_msgs/msg/JointState", qos_profiles_yaml())
    w.write("/joint_states", encode_clock(7 * 10**9)[:12], 5, 5)     # a header and a stamp: 12 bytes
    w.write("/joint_states", b"\x00\x01\x00\x00\x05", 6, 6)           # too short: counted, not stamped
    w.close()
    s = summarize(tmp_path / "x")
    assert s.sim_span_ns == (7 * 10**9, 7 * 10**9) and s.whole.count == 2


def test_a_sqlite_bag_is_summarised_as_sqlite3_whole(tmp_path):
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    with Writer(tmp_path / "db3", version=8, storage_plugin=StoragePlugin.SQLITE3) as writer:
        c = writer.add_connection("/a", "std_msgs/msg/String", typestore=store)
        for k in range(3):
            writer.write(c, 10**9 * (k + 1), bytes(store.serialize_cdr(store.types["std_msgs/msg/String"](data="x"),
                                                                        "std_msgs/msg/String")))
    s = summarize(tmp_path / "db3")
    assert s.storage == "sqlite3" and [f.complete for f in s.files] == [True] and s.files[0].span.count == 3
    assert "Storage id:        sqlite3" in text(s)
