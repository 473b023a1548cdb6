"""A topic's offered_qos_profiles as rosbag2 stores them (arm_recording.qos_profiles): yaml-cpp's layout, what
rosbags' own parser reads from it, and what `ros2 bag record` stores for a discovered publisher."""
import textwrap

import pytest
import yaml

pytest.importorskip("rosbags")
from rosbags.rosbag2.metadata import parse_qos  # noqa: E402

from arm_recording import message_definitions as md  # noqa: E402
from arm_recording.qos_profiles import (dump_qos_profiles, qos_profile, qos_profile_from_rclpy,  # noqa: E402
                                        qos_profiles_yaml)
from known_bags import JOINT_STATE  # noqa: E402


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


def test_qos_from_discovery_is_what_ros2_bag_record_stores(rclpy_node, rclpy_raw_bytes):
    """Discovered publisher QoS converts to rosbag2's profile: history unknown, depth 0."""
    node, _, namespace = rclpy_node
    (info,) = node.get_publishers_info_by_topic(namespace + "/joint_states")
    profile = qos_profile_from_rclpy(info.qos_profile)
    infinite = {"sec": 9223372036, "nsec": 854775807}
    assert profile == {"history": "unknown", "depth": 0, "reliability": "reliable",
                       "durability": "volatile", "deadline": infinite, "lifespan": infinite,
                       "liveliness": "automatic", "liveliness_lease_duration": infinite,
                       "avoid_ros_namespace_conventions": False}
    assert str(info.topic_type_hash) == md.message_definition(JOINT_STATE).type_hash


def test_a_policy_is_a_name_in_any_case_an_rmw_value_or_an_enum():
    from enum import Enum
    Reliability = Enum("Reliability", {"BEST_EFFORT": 2})
    for given in ("best_effort", "BEST_EFFORT", 2, Reliability.BEST_EFFORT):
        assert qos_profile(reliability=given)["reliability"] == "best_effort"
    # rmw's enum values, as rosbag2 names them
    assert [qos_profile(history=v)["history"] for v in range(4)] == ["system_default", "keep_last", "keep_all",
                                                                    "unknown"]
    assert [qos_profile(reliability=v)["reliability"] for v in range(5)] == [
        "system_default", "reliable", "best_effort", "unknown", "best_available"]
    assert [qos_profile(durability=v)["durability"] for v in range(5)] == [
        "system_default", "transient_local", "volatile", "unknown", "best_available"]
    assert [qos_profile(liveliness=v)["liveliness"] for v in (0, 1, 3, 4, 5)] == [
        "system_default", "automatic", "manual_by_topic", "unknown", "best_available"]


@pytest.mark.parametrize("kwargs, message", [
    ({"reliability": True}, "reliability: True is not a QoS policy"),
    ({"history": 9}, "history: unknown rmw value 9"),
    ({"liveliness": 2}, "liveliness: unknown rmw value 2"),
    ({"durability": "sometimes"}, "durability: 'sometimes' is not one of ['best_available', 'system_default', "
                                  "'transient_local', 'unknown', 'volatile']"),
    ({"reliability": 1.0}, "reliability: 1.0 is not one of"),
    ({"deadline_ns": -1}, "negative QoS duration -1 ns")])
def test_what_is_not_a_policy_or_a_duration_is_refused_naming_it(kwargs, message):
    with pytest.raises(ValueError) as err:
        qos_profile(**kwargs)
    assert str(err.value).startswith(message)


def test_durations_are_seconds_and_nanoseconds_and_none_or_rclpys_infinite_is_infinite():
    infinite = {"sec": 9223372036, "nsec": 854775807}            # rmw's RMW_DURATION_INFINITE
    profile = qos_profile(deadline_ns=0, lifespan_ns=2**63 - 2, liveliness_lease_duration_ns=2**63 - 1)
    assert profile["deadline"] == {"sec": 0, "nsec": 0}
    assert profile["lifespan"] == {"sec": 9223372036, "nsec": 854775806}
    assert profile["liveliness_lease_duration"] == infinite == qos_profile()["deadline"]
    assert qos_profile(depth=3.0, avoid_ros_namespace_conventions=1)["depth"] == 3
    assert qos_profile(avoid_ros_namespace_conventions=1)["avoid_ros_namespace_conventions"] is True
    assert list(qos_profile()) == ["history", "depth", "reliability", "durability", "deadline", "lifespan",
                                   "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions"]


def test_a_list_of_no_profile_is_written_as_an_empty_sequence():
    assert dump_qos_profiles([]) == "[]" and yaml.safe_load(dump_qos_profiles(iter([]))) == []


def test_an_offered_qos_string_reads_back_as_its_list_or_is_refused():
    from arm_recording.qos_profiles import parse_offered_qos
    text = qos_profiles_yaml(depth=3)
    assert parse_offered_qos(text) == [qos_profile(depth=3)]
    assert parse_offered_qos("") == [] and parse_offered_qos("# nothing\n") == []
    with pytest.raises(ValueError, match="^offered_qos_profiles is not YAML: "):
        parse_offered_qos("- [unclosed")
    for not_a_list in ("history: keep_last", "- 1", "7"):
        with pytest.raises(ValueError, match=r"^offered_qos_profiles must be a YAML list of mappings \(metadata "
                                             r"version 9\); build it with qos_profiles_yaml\(\)$"):
            parse_offered_qos(not_a_list)
    for uncarried in ("- depth: 1.5\n", "- when: 2024-01-01\n", "- data: !!binary aGk=\n"):
        with pytest.raises(ValueError, match="^offered_qos_profiles has values metadata.yaml cannot carry: "):
            parse_offered_qos(uncarried)


def test_the_default_profile_is_rclpys_and_any_duration_past_rmws_infinite_is_infinite():
    from rclpy.qos import QoSPresetProfiles
    default = QoSPresetProfiles.DEFAULT.value
    assert qos_profile()["depth"] == default.depth == yaml.safe_load(qos_profiles_yaml())[0]["depth"]
    infinite = {"sec": 9223372036, "nsec": 854775807}
    for ns in (2**63, 2**63 + 2, 2**64):
        assert qos_profile(lifespan_ns=ns)["lifespan"] == infinite
