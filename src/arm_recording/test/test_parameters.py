"""The recorder's schema and the topics of a run (arm_recording.parameters).

The oracle for the topics is the code that publishes them: every `create_publisher(Type, "/topic", ...)` of a
node module under src/ (read from the source, nothing started), the motor command's two topics and the run's
description. Every one of those is recorded, with the type its publisher uses, and nothing else is.
"""
import ast
from pathlib import Path

import pytest

from arm_common import motor_command, run_description
from arm_common.parameters import ParameterError, validate
from arm_common.readiness import READY_TOPIC
from arm_recording.parameters import RECORDER_PARAMETERS, RUN_TOPICS

SRC = Path(__file__).resolve().parents[2]


def published_topics() -> dict[str, set[str]]:
    """topic -> the types (pkg/msg/Type) its publishers in the project's modules use, where both are literal."""
    found: dict[str, set[str]] = {}
    for path in SRC.glob("*/*/**/*.py"):
        if "/test/" in str(path):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        types = {a.asname or a.name: f"{node.module.split('.')[0]}/msg/{a.name}" for node in ast.walk(tree)
                 if isinstance(node, ast.ImportFrom) and (node.module or "").endswith(".msg") for a in node.names}
        for call in ast.walk(tree):
            if (isinstance(call, ast.Call) and getattr(call.func, "attr", None) == "create_publisher"
                    and len(call.args) >= 2 and isinstance(call.args[0], ast.Name) and call.args[0].id in types
                    and isinstance(call.args[1], ast.Constant)):
                found.setdefault(call.args[1].value, set()).add(types[call.args[0].id])
    return found


def test_every_topic_the_nodes_publish_is_recorded_with_its_type():
    published = published_topics()
    assert {"/clock", "/joint_states", "/diagnostics", "/arm/reference", "/arm/markers"} <= set(published)
    # The driver's command topic comes from its setting, the run's description from arm_common.
    published.setdefault(motor_command.command_topic("zoh"), set()).add("sensor_msgs/msg/JointState")
    published.setdefault(motor_command.command_topic("policy"), set()).add("sensor_msgs/msg/JointState")
    published.setdefault(run_description.TOPIC, set()).add(run_description.TYPE)
    published.pop(READY_TOPIC, None)        # the start-up handshake, not the run
    assert {topic: {type_name} for topic, type_name in RUN_TOPICS.items()} == published


def test_every_run_topic_has_an_installed_message_type():
    from arm_recording.recorder_node import message_class
    for topic, type_name in RUN_TOPICS.items():
        package, kind, name = type_name.split("/")
        assert kind == "msg" and message_class(type_name).__name__ == name, topic


def test_the_recorder_records_every_run_topic_unless_told_otherwise():
    values = validate(RECORDER_PARAMETERS, {"bag": "/tmp/run"})
    assert values == {"bag": "/tmp/run", "topics": ",".join(RUN_TOPICS), "run_info": "", "chunk_size": 16 * 1024,
                      "max_bag_size": 0, "max_bag_duration": 0.0}
    assert values["topics"].split(",") == list(RUN_TOPICS)
    # No bag given: the node records into bags/rosbag2_<time> (recorder.default_bag), and into one file.
    assert validate(RECORDER_PARAMETERS, {})["bag"] == ""


@pytest.mark.parametrize("chunk_size, good", [(1024, True), (1023, False), (64 * 1024 * 1024, True),
                                              (64 * 1024 * 1024 + 1, False)])
def test_a_chunk_is_from_a_kilobyte_to_64_megabytes(chunk_size, good):
    # The writer refuses chunks below 1 KiB (BagWriter); the schema says so before any process starts.
    if good:
        assert validate(RECORDER_PARAMETERS, {"chunk_size": chunk_size})["chunk_size"] == chunk_size
    else:
        with pytest.raises(ParameterError, match="chunk_size"):
            validate(RECORDER_PARAMETERS, {"chunk_size": chunk_size})


def test_every_parameter_says_what_it_is():
    by_name = {p.name: p for p in RECORDER_PARAMETERS}
    assert list(by_name) == ["bag", "topics", "run_info", "chunk_size", "max_bag_size", "max_bag_duration"]
    assert [p.type for p in RECORDER_PARAMETERS] == ["str", "str", "str", "int", "int", "float"]
    assert by_name["chunk_size"].unit == "bytes" and all(p.description for p in RECORDER_PARAMETERS)
    assert (by_name["max_bag_size"].unit, by_name["max_bag_duration"].unit) == ("bytes", "s")


@pytest.mark.parametrize("name, value, good", [("max_bag_size", 0, True), ("max_bag_size", -1, False),
                                               ("max_bag_size", 2**50, True), ("max_bag_size", 2**50 + 1, False),
                                               ("max_bag_duration", 0.0, True), ("max_bag_duration", -0.5, False),
                                               ("max_bag_duration", 1e9, True), ("max_bag_duration", 2e9, False)])
def test_a_run_splits_its_bag_through_the_recorders_schema(name, value, good):
    from arm_recording.parameters import split_settings
    settings = {"controller": "pd", "duration": 5.0, name: value}     # a run's settings: only the split is taken
    if good:
        assert split_settings(settings) == {name: value}
    else:
        with pytest.raises(ParameterError, match=f"^parameter '{name}' = "):
            split_settings(settings)
    assert split_settings({"duration": 5.0}) == {}


def test_the_published_reference_describes_the_recorder_as_its_schema_does():
    """docs/parameters.md, the parameter reference users read, has a row per recorder parameter."""
    reference = SRC.parent / "docs" / "parameters.md"
    if not reference.is_file():
        pytest.skip("no docs/ beside src/ (a copy of the code alone)")
    text = reference.read_text(encoding="utf-8")
    section = text.split("### shared: recorder", 1)[1].split("\n## ", 1)[0]
    rows = [[cell.strip() for cell in line.strip("|").split("|")] for line in section.splitlines()
            if line.startswith("| `")]
    assert [(name.strip("`"), kind, default.strip("`"), unit, description)
            for name, kind, default, unit, _, description in rows] == [
        (p.name, p.type, '""' if p.default == "" else str(p.default), p.unit, p.description)
        for p in RECORDER_PARAMETERS]
