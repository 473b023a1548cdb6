"""rosbag2's metadata.yaml (arm_recording.metadata_yaml): the bag's description, and its text in yaml-cpp's layout.

Two oracles: the layout of a metadata.yaml as `ros2 bag record` (Jazzy) writes it, spelled out here line by line,
and PyYAML, which must read every text back as the values it was made from.
"""
import os

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from arm_recording import metadata_yaml as my

QOS = [{"history": "keep_last", "depth": 10, "reliability": "reliable", "durability": "volatile",
        "deadline": {"sec": 9223372036, "nsec": 854775807}, "avoid_ros_namespace_conventions": False}]
HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"

# What rosbag2 writes for a bag of one file with two topics, 3 messages from t = 1.5 s to 4 s (yaml-cpp's block
# style: a sequence under a key two spaces deeper, a mapping item opening on its "- " line, [] and {} inline).
EXPECTED = """\
rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 2500000000
  starting_time:
    nanoseconds_since_epoch: 1500000000
  message_count: 3
  topics_with_message_count:
    - topic_metadata:
        name: /chatter
        type: std_msgs/msg/String
        serialization_format: cdr
        offered_qos_profiles:
          - history: keep_last
            depth: 10
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
      message_count: 3
    - topic_metadata:
        name: /quiet
        type: std_msgs/msg/String
        serialization_format: cdr
        offered_qos_profiles: []
        type_description_hash: ""
      message_count: 0
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - talk_0.mcap
  files:
    - path: talk_0.mcap
      starting_time:
        nanoseconds_since_epoch: 1500000000
      duration:
        nanoseconds: 2500000000
      message_count: 3
  custom_data:
    scenario: flex2-point
  ros_distro: jazzy
"""


def two_topics():
    return [(my.topic_metadata("/chatter", "std_msgs/msg/String", QOS, HASH), 3),
            (my.topic_metadata("/quiet", "std_msgs/msg/String", [], ""), 0)]


def test_a_bags_description_is_written_as_rosbag2_writes_it():
    info = my.bagfile_information([("talk_0.mcap", 1_500_000_000, 4_000_000_000, 3)], two_topics(), 1_500_000_000,
                                  4_000_000_000,
                                  {"scenario": "flex2-point"}, "jazzy")
    assert my.file_text(info) == EXPECTED
    assert yaml.safe_load(EXPECTED)[my.TOP_KEY] == info
    # The MCAP record `rosbag2` holds the same mapping at the top level.
    assert my.serialized_metadata(info) == my.dump(info) + "\n"
    assert yaml.safe_load(my.serialized_metadata(info)) == info


def test_an_empty_bag_starts_at_the_end_of_time_and_lasts_nothing():
    info = my.bagfile_information([("e_0.mcap", None, None, 0)], [], None, None, {}, "rolling")
    assert info["starting_time"] == {"nanoseconds_since_epoch": 2**63 - 1} == info["files"][0]["starting_time"]
    assert info["duration"] == {"nanoseconds": 0} and info["message_count"] == 0
    assert info["custom_data"] is None and info["ros_distro"] == "rolling"
    text = my.file_text(info)
    assert "  topics_with_message_count: []\n" in text and "  custom_data: ~\n" in text
    assert (my.METADATA_VERSION, my.ROS_DISTRO) == (9, "jazzy")


def test_a_topic_without_messages_counts_for_nothing():
    info = my.bagfile_information([("b_0.mcap", None, None, 0)], [(my.topic_metadata("/a", "t/msg/T", [], ""), 0)],
                                  None, None, {}, "jazzy")
    assert info["message_count"] == 0 and info["starting_time"]["nanoseconds_since_epoch"] == my.EMPTY_START_NS


@pytest.mark.parametrize("value, text", [
    (None, "~"), (True, "true"), (False, "false"), (0, "0"), (-12, "-12"), (2**63 - 1, "9223372036854775807"),
    ("/joint_states", "/joint_states"), ("sensor_msgs/msg/JointState", "sensor_msgs/msg/JointState"),
    ("_x.y-z", "_x.y-z"), ("", '""'), ("7", '"7"'), ("a b", '"a b"'), ("-a", '"-a"'), ("x:", '"x:"'),
    (".5", '".5"'), ("~", '"~"'), ("é", '"é"')])
def test_a_scalar_is_written_plain_only_when_yaml_reads_it_back_as_it_was(value, text):
    assert my.scalar(value) == text
    assert yaml.safe_load(f"k: {text}")["k"] == value


@pytest.mark.parametrize("word", ["true", "false", "yes", "no", "on", "off", "null", "y", "n"])
def test_the_words_yaml_reads_as_booleans_or_null_are_quoted_as_strings(word):
    for spelled in (word, word.upper(), word.capitalize()):
        assert my.scalar(spelled) == f'"{spelled}"'
        assert yaml.safe_load(my.dump({"k": spelled})) == {"k": spelled}


def test_quoting_escapes_what_a_reader_would_take_otherwise():
    text = 'a"b\\c\nd\te\x01\x1f\x7f\x85\u2028\u2029\x9f\ufffe\uffff end'
    assert my.quote(text) == ('"a\\"b\\\\c\\nd\\te\\x01\\x1f\\x7f\\u0085\\u2028\\u2029\\u009f\\ufffe\\uffff end"')
    assert yaml.safe_load(my.quote(text)) == text
    assert my.quote("\x20~\x7e\xa0") == '" ~~\xa0"'      # printable ones stay as they are


@pytest.mark.parametrize("value", [1.5, b"raw", (1, 2), object()])
def test_only_what_bag_metadata_holds_can_be_written(value):
    with pytest.raises(TypeError, match=f"^cannot write {type(value).__name__} into bag metadata$"):
        my.dump({"k": value})


def test_collections_nest_in_yaml_cpps_block_layout():
    node = {"a": [[1, 2], {}, [], {"b": [], "c": {}}, "x"], "d": {"e": None}, "f": []}
    assert my.dump(node) == ("a:\n"
                             "  - - 1\n"
                             "    - 2\n"
                             "  - {}\n"
                             "  - []\n"
                             "  - b: []\n"
                             "    c: {}\n"
                             "  - x\n"
                             "d:\n"
                             "  e: ~\n"
                             "f: []")
    assert yaml.safe_load(my.dump(node)) == node
    assert my.dump([]) == "" and my.dump(5) == "5" and my.dump(["a"]) == "- a"


KEYS = st.text(min_size=1, max_size=6)
VALUES = st.recursive(st.none() | st.booleans() | st.integers(-2**63, 2**63) | st.text(max_size=12),
                      lambda inner: st.lists(inner, max_size=3) | st.dictionaries(KEYS, inner, max_size=3),
                      max_leaves=12)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(st.dictionaries(KEYS, VALUES, max_size=4))
def test_every_mapping_reads_back_as_it_was_written(node):
    assert yaml.safe_load(my.dump(node) or "{}") == node


def test_the_file_is_replaced_whole(tmp_path):
    path = tmp_path / "metadata.yaml"
    info = my.bagfile_information([("x_0.mcap", 1, 2, 3)], two_topics(), 1, 2, {}, "jazzy")
    my.write_file(path, info)
    assert path.read_text(encoding="utf-8") == my.file_text(info)
    assert sorted(os.listdir(tmp_path)) == ["metadata.yaml"]      # nothing left beside it
    (tmp_path / my.TMP_NAME).mkdir()                               # a write that fails ...
    with pytest.raises(OSError):
        my.write_file(path, my.bagfile_information([("x_0.mcap", None, None, 0)], [], None, None, {}, "jazzy"))
    assert path.read_text(encoding="utf-8") == my.file_text(info)  # ... leaves the previous file whole
    assert my.TMP_NAME == ".metadata.yaml.tmp"


def test_a_topics_metadata_names_its_type_qos_and_hash():
    assert my.topic_metadata("/a", "p/msg/T", QOS, HASH) == {
        "name": "/a", "type": "p/msg/T", "serialization_format": "cdr", "offered_qos_profiles": QOS,
        "type_description_hash": HASH}


def test_a_split_bag_lists_each_file_with_its_own_span_and_count():
    """rosbag2's layout for a bag of two files: the bag spans both, each file its own messages."""
    info = my.bagfile_information([("s_0.mcap", 10, 40, 2), ("s_1.mcap", 50, 90, 1), ("s_2.mcap", None, None, 0)],
                                  two_topics(), 10, 90, {}, "jazzy")
    assert info["relative_file_paths"] == ["s_0.mcap", "s_1.mcap", "s_2.mcap"]
    assert info["duration"] == {"nanoseconds": 80} and info["starting_time"] == {"nanoseconds_since_epoch": 10}
    assert info["files"] == [
        {"path": "s_0.mcap", "starting_time": {"nanoseconds_since_epoch": 10}, "duration": {"nanoseconds": 30},
         "message_count": 2},
        {"path": "s_1.mcap", "starting_time": {"nanoseconds_since_epoch": 50}, "duration": {"nanoseconds": 40},
         "message_count": 1},
        {"path": "s_2.mcap", "starting_time": {"nanoseconds_since_epoch": my.EMPTY_START_NS},
         "duration": {"nanoseconds": 0}, "message_count": 0}]
    assert list(info)[2:4] == ["duration", "starting_time"] and list(info["files"][0])[:2] == ["path", "starting_time"]
