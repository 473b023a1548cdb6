"""rosbag2's sqlite3 storage (.db3) is read like an MCAP bag: per-step topics as CDR arrays, the rest decoded,
and the run's description from its topic (a db3 bag has no metadata records)."""
import numpy as np
import pytest

from arm_common import cdr
from arm_common import run_description as rd
from arm_recording.replay_timing import PlaybackQos, offered_qos, paced

pytest.importorskip("rosbags")


def write_db3(folder):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    JointState, String = store.types["sensor_msgs/msg/JointState"], store.types["std_msgs/msg/String"]
    Header, Time = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    sim = {"system": "flex2", "scenario": "flex2-point", "run_settings": '{"controller": "pd"}', "window": [0.5, 1.0]}
    with Writer(folder, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        description = writer.add_connection(rd.TOPIC, rd.TYPE, typestore=store)
        states = writer.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        text = rd.message("sim", sim, ())
        writer.write(description, 0, store.serialize_cdr(String(data=text), rd.TYPE))
        for k in range(3):
            msg = JointState(header=Header(stamp=Time(sec=0, nanosec=k * 1_000_000), frame_id=""),
                             name=["link1", "link2"], position=np.array([0.1 * k, 0.2]),
                             velocity=np.array([0.0, 0.0]), effort=np.array([], dtype=float))
            writer.write(states, k + 1, store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


def test_a_db3_bag_reads_with_its_description_and_per_step_topics(tmp_path):
    from arm_analysis import load
    from arm_recording.sqlite_bag import is_sqlite_bag
    write_db3(tmp_path / "run")
    assert is_sqlite_bag(tmp_path / "run")
    rec = load(tmp_path / "run")
    assert rec.system == "flex2" and rec.scenario == "flex2-point"
    assert rec.settings == {"controller": "pd"} and rec.window == (0.5, 1.0)
    js = rec.joint_states
    assert js.names == ("link1", "link2") and js.stamps_ns.tolist() == [0, 1_000_000, 2_000_000]
    assert js.position[:, 0].tolist() == pytest.approx([0.0, 0.1, 0.2])
    bare = next((tmp_path / "run").glob("*.db3"))
    assert load(bare).scenario == "flex2-point"     # the .db3 file alone reads too


def test_a_sqlite3_bag_is_replayed_too(tmp_path):
    """rosbag2's sqlite3 storage (.db3), written by rosbags: its messages, types and QoS as `arm play` reads them."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    from known_bags import raw_messages
    store = get_typestore(Stores.ROS2_JAZZY)
    never = QosTime(sec=0, nsec=0)
    latched = Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, never, never,
                  QosLiveliness.AUTOMATIC, never, False)
    clocks = [cdr.encode_clock(t) for t in (0, 1_000_000, 2_000_000)]
    with Writer(tmp_path / "db3", version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        clock = writer.add_connection("/clock", "rosgraph_msgs/msg/Clock", typestore=store)
        design = writer.add_connection("/arm/controller_design", "std_msgs/msg/String", typestore=store,
                                       offered_qos_profiles=[latched])
        text = store.serialize_cdr(store.types["std_msgs/msg/String"](data="{}"), "std_msgs/msg/String")
        writer.write(design, 5, bytes(text))
        for i, raw in enumerate(clocks):
            writer.write(clock, 10 + i, raw)
    assert any((tmp_path / "db3").glob("*.db3"))
    topics, messages, truncated = raw_messages(tmp_path / "db3")
    assert truncated == "" and topics["/clock"].type == "rosgraph_msgs/msg/Clock"
    assert offered_qos(topics["/arm/controller_design"].offered_qos_profiles) == \
        PlaybackQos("reliable", "transient_local", "keep_last", 1)
    assert [(topic, data) for _, topic, data in messages] == \
        [("/arm/controller_design", bytes(text))] + [("/clock", raw) for raw in clocks]
    assert [due for due, _, _ in paced(messages, 1.0, by_clock=True)] == [0.0, 0.0, 0.001, 0.002]


def write_mixed_db3(folder):
    """A db3 bag: two states (kept raw by type), a design string, a status with damaged bytes, and /other."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    String = store.types["std_msgs/msg/String"]
    with Writer(folder, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        states = writer.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        design = writer.add_connection("/arm/controller_design", "std_msgs/msg/String", typestore=store)
        status = writer.add_connection("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", typestore=store)
        other = writer.add_connection("/other", "std_msgs/msg/String", typestore=store)
        for k in range(2):
            writer.write(states, 10 + k, cdr.encode_joint_state(k, ("q",), [0.5 * k]))
        writer.write(design, 5, store.serialize_cdr(String(data='{"K": 2}'), "std_msgs/msg/String"))
        writer.write(status, 6, b"\x00\x01\x00\x00\xff")
        writer.write(status, 7, b"\x00\x01\x00\x00\xfe")
        writer.write(other, 8, store.serialize_cdr(String(data="x"), "std_msgs/msg/String"))
    return folder


def test_a_db3_bag_fills_the_same_bag_as_an_mcap_does(tmp_path):
    from arm_recording.bag_reader import read_bag
    folder = write_mixed_db3(tmp_path / "mixed")
    bag = read_bag(folder, {"/arm/controller_design", "/diagnostics"}, raw_types={"sensor_msgs/msg/JointState"})
    assert bag.files == sorted(folder.glob("*.db3")) and len(bag.files) == 1
    assert bag.topic_types == {"/joint_states": "sensor_msgs/msg/JointState", "/arm/controller_design":
                               "std_msgs/msg/String", "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray"}
    assert bag.raw == {"/joint_states": [(10 + k, cdr.encode_joint_state(k, ("q",), [0.5 * k])) for k in range(2)]}
    assert [(t, m.data) for t, m in bag.messages["/arm/controller_design"]] == [(5, '{"K": 2}')]
    assert bag.messages["/diagnostics"] == [] and bag.undecodable == {"/diagnostics": 2}
    assert set(bag.decode_errors) == {"/diagnostics"} and ": " in bag.decode_errors["/diagnostics"]
    by_name = read_bag(folder / bag.files[0].name, set(), raw_topics={"/other"})    # the .db3 file itself
    assert list(by_name.raw) == ["/other"] and by_name.messages == {} and by_name.topic_types == {
        "/other": "std_msgs/msg/String"}
    everything = read_bag(folder)
    assert set(everything.messages) == {"/joint_states", "/arm/controller_design", "/diagnostics", "/other"}
    assert everything.messages["/joint_states"][1][1].position.tolist() == [0.5]


def test_a_db3_bag_streams_a_time_slice(tmp_path):
    from arm_recording.bag_stream import BagStream
    folder = write_mixed_db3(tmp_path / "mixed")
    assert [log for log, _, _ in BagStream(folder, start_ns=6, end_ns=10)] == [6, 7, 8, 10]   # both ends kept
    assert [log for log, _, _ in BagStream(folder, start_ns=11)] == [11]
    assert list(BagStream(folder, topics=())) == []


def test_a_sqlite_bag_is_a_db3_file_or_a_folder_of_them_without_mcap(tmp_path):
    from arm_recording.sqlite_bag import is_sqlite_bag
    folder = write_mixed_db3(tmp_path / "mixed")
    (db3,) = folder.glob("*.db3")
    assert is_sqlite_bag(folder) and is_sqlite_bag(db3)
    assert not is_sqlite_bag(tmp_path / "nothing") and not is_sqlite_bag(folder / "metadata.yaml")
    (folder / "x.mcap").write_bytes(b"")
    assert not is_sqlite_bag(folder)
    (tmp_path / "empty").mkdir()
    assert not is_sqlite_bag(tmp_path / "empty")


def test_undecoded_messages_for_replay_keep_their_types_and_qos(tmp_path):
    from known_bags import raw_messages
    from arm_recording.sqlite_bag import qos_yaml
    folder = write_mixed_db3(tmp_path / "mixed")
    topics, messages, truncated = raw_messages(folder)
    assert (topics["/joint_states"].type, topics["/joint_states"].offered_qos_profiles) == \
        ("sensor_msgs/msg/JointState", "[]\n")     # rosbags offered no QoS here
    assert [log for log, _, _ in messages] == [5, 6, 7, 8, 10, 11] and truncated == ""       # log-time order
    assert messages[-1] == (11, "/joint_states", cdr.encode_joint_state(1, ("q",), [0.5]))
    assert qos_yaml(None) == "[]\n" == qos_yaml([])
