"""rosbag2's sqlite3 storage (.db3) is read like an MCAP bag: per-step topics as CDR arrays, the rest decoded,
and the run's description from its topic (a db3 bag has no metadata records)."""
import numpy as np
import pytest

from arm_common import run_description as rd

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
