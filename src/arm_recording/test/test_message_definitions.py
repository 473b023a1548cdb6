"""Full message definitions and type hashes as rosbag2 stores them (arm_recording.message_definitions).

The oracles: the .msg files themselves joined in rosbag2's order (sorted dependencies as written, depth first,
each type once), and rosbags, which computes RIHS01 hashes from the field definitions on its own.
"""
import pytest

from arm_recording import message_definitions as md
from known_bags import CLOCK, DIAGNOSTICS, JOINT_STATE, STANDARD_TOPICS, STORE, write_fake_prefix

SEPARATOR = "=" * 80
# What rosbag2 puts after each type's own text, in this order (sorted names as written in the .msg files, depth
# first, each type once): the oracle for the concatenated definitions.
DEPENDENCIES = {
    JOINT_STATE: ["std_msgs/Header", "builtin_interfaces/Time"],
    CLOCK: ["builtin_interfaces/Time"],
    DIAGNOSTICS: ["diagnostic_msgs/DiagnosticStatus", "diagnostic_msgs/KeyValue",
                  "std_msgs/Header", "builtin_interfaces/Time"],
}


def test_full_text_follows_rosbag2_layout(tmp_path):
    """Sorted dependencies as written, qualified by package, depth first, each type once."""
    prefix = write_fake_prefix(tmp_path, {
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


@pytest.mark.parametrize("type_name", list(STANDARD_TOPICS.values()))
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
    assert definition.type_hash == STORE.hash_rihs01(type_name)
    assert definition.type_hash.startswith("RIHS01_")


def test_the_prefixes_are_ament_prefix_paths_in_order(monkeypatch):
    import os
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join(["/opt/a", "", "/opt/b"]))
    assert md.ament_prefixes() == ("/opt/a", "/opt/b")
    monkeypatch.delenv("AMENT_PREFIX_PATH")
    assert md.ament_prefixes() == ()


@pytest.mark.parametrize("name, parts", [("std_msgs/msg/Header", ("std_msgs", "msg", "Header")),
                                         ("std_msgs/Header", ("std_msgs", "msg", "Header")),
                                         ("example/srv/Add_Two2", ("example", "srv", "Add_Two2"))])
def test_a_type_name_with_or_without_its_namespace(name, parts):
    assert md.split_type_name(name) == parts
    assert md.canonical_type_name(name) == "/".join(parts)


@pytest.mark.parametrize("name", ["Header", "std_msgs/msg/Header/x", "2pkg/msg/T", "pkg//T", "pkg/msg/", " a/b"])
def test_what_is_not_a_type_name_is_refused(name):
    with pytest.raises(ValueError, match=f"^not a ROS interface type name: {name!r}$".replace("[", r"\[")):
        md.split_type_name(name)


def test_dependencies_are_the_non_primitive_field_types_as_rosbag2_finds_them():
    text = ("# Header header  (a comment: no field)\n"
            "std_msgs/Header header\n"
            "  Point[] points\n"
            "Point[3] triangle\n"
            "geometry_msgs/Pose pose # a comment\n"
            "string<=8 short\n"
            "bool flag\nbyte b\nchar c\nfloat32 f\nfloat64 d\nint8 i8\nuint8 u8\nint16 i16\nuint16 u16\n"
            "int32 i32\nuint32 u32\nint64 i64\nuint64 u64\nstring s\n"
            "uint8 KIND=1\n"
            "Zeta z\nalpha a\n")
    # As written, qualified by the referring package, sorted byte-wise (capitals first), each once.
    assert md.parse_dependencies(text, "demo_msgs") == [
        "demo_msgs/Point", "demo_msgs/Zeta", "demo_msgs/alpha", "geometry_msgs/Pose", "std_msgs/Header"]
    assert md.parse_dependencies("", "p") == [] and md.parse_dependencies("Inner x", "p") == ["p/Inner"]


def test_a_file_is_found_in_the_first_prefix_that_registers_its_package(tmp_path):
    a, b, c = (write_fake_prefix(tmp_path / n, {"demo_msgs/msg/T": f"int32 {n}\n"}) for n in ("a", "b", "c"))
    (a / "share" / "ament_index" / "resource_index" / "packages" / "demo_msgs").unlink()   # a: the file only
    found = md.find_interface_file("demo_msgs/msg/T", ".msg", (str(a), str(b), str(c)))
    assert found == b / "share" / "demo_msgs" / "msg" / "T.msg"
    assert md.find_interface_file("demo_msgs/T", ".msg", (str(a),)) == a / "share" / "demo_msgs" / "msg" / "T.msg"
    with pytest.raises(md.DefinitionNotFoundError, match=r"^share/demo_msgs/msg/U\.msg not found in "
                                                         f"AMENT_PREFIX_PATH={a}:{b}$"):
        md.find_interface_file("demo_msgs/msg/U", ".msg", (str(a), str(b)))
    with pytest.raises(md.DefinitionNotFoundError, match=r"AMENT_PREFIX_PATH=\(empty\)$"):
        md.find_interface_file("demo_msgs/msg/U", ".msg", ())
    assert issubclass(md.DefinitionNotFoundError, LookupError)


def test_a_msg_file_is_taken_byte_for_byte(tmp_path):
    prefix = write_fake_prefix(tmp_path, {"crlf_msgs/msg/T": "x"})
    (prefix / "share" / "crlf_msgs" / "msg" / "T.msg").write_bytes(b"int32 a\r\n# \xc3\xa9t\xc3\xa9\r\n")
    assert md.full_text("crlf_msgs/msg/T", (str(prefix),)) == "int32 a\r\n# été\r\n"


def test_a_definition_that_includes_itself_is_refused(tmp_path):
    prefix = write_fake_prefix(tmp_path, {"loop_msgs/msg/A": "B b\n", "loop_msgs/msg/B": "loop_msgs/A a\n"})
    # rosbag2 stops at a depth of 50; each type is written once, so only a cycle reaches it.
    deep = {f"deep_msgs/msg/T{i}": f"T{i + 1} next\n" for i in range(49)} | {"deep_msgs/msg/T49": "int32 x\n"}
    deep_prefix = write_fake_prefix(tmp_path / "deep", deep)
    assert md.full_text("deep_msgs/msg/T0", (str(deep_prefix),)).count("MSG: ") == 49
    too_deep = write_fake_prefix(tmp_path / "too", deep | {"deep_msgs/msg/T49": "T50 next\n",
                                                            "deep_msgs/msg/T50": "int32 x\n"})
    with pytest.raises(RecursionError, match="^definition of deep_msgs/msg/T0 nests too deeply$"):
        md.full_text("deep_msgs/msg/T0", (str(too_deep),))
    assert "MSG: loop_msgs/A" in md.full_text("loop_msgs/msg/A", (str(prefix),))   # written once: no loop


def test_the_type_hash_is_the_installed_descriptions_or_empty(tmp_path):
    import json
    prefix = write_fake_prefix(tmp_path, {"hash_msgs/msg/T": "int32 x\n", "hash_msgs/msg/U": "int32 y\n"})
    folder = prefix / "share" / "hash_msgs" / "msg"
    (folder / "T.json").write_text(json.dumps({"type_hashes": [
        {"type_name": "hash_msgs/msg/Other", "hash_string": "RIHS01_other"},
        {"type_name": "hash_msgs/msg/T", "hash_string": "RIHS01_mine"}]}))
    (folder / "U.json").write_text(json.dumps({"type_hashes": [{"type_name": "x/msg/Y", "hash_string": "h"}]}))
    assert md.type_hash("hash_msgs/T", (str(prefix),)) == "RIHS01_mine"
    assert md.type_hash("hash_msgs/msg/U", (str(prefix),)) == ""            # no entry for the type itself
    (folder / "U.json").write_text("{}")
    assert md.type_hash("hash_msgs/msg/U", (str(prefix),)) == ""
    (folder / "U.json").unlink()
    assert md.type_hash("hash_msgs/msg/U", (str(prefix),)) == ""            # built before Iron: none installed
    definition = md.message_definition("hash_msgs/T", [str(prefix)])
    assert definition == md.MessageDefinition("hash_msgs/msg/T", "int32 x\n", "RIHS01_mine", "ros2msg")


def test_without_prefixes_given_the_ament_prefix_path_is_searched(tmp_path, monkeypatch):
    prefix = write_fake_prefix(tmp_path, {"env_msgs/msg/T": "int32 x\n"})
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(prefix))
    assert md.message_definition("env_msgs/msg/T").text == "int32 x\n"
    assert md.full_text("env_msgs/msg/T") == "int32 x\n" and md.type_hash("env_msgs/msg/T") == ""
    assert md.find_interface_file("env_msgs/msg/T", ".msg") == prefix / "share" / "env_msgs" / "msg" / "T.msg"
