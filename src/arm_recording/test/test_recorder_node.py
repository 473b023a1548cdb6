"""The `recorder` node in this process, over real DDS in a domain of its own: a stand-in sim (a LockstepNode
that publishes the run's /clock, /joint_states and /diagnostics) drives its callbacks with real messages.

It announces itself only once the run's nodes have announced theirs and its readers have matched their writers;
it writes the bytes as they were published; it closes after the sim's final status once the run's nodes have
left the graph, or after a stop signal, each time after a drain; a loss event reported on a reader goes into
the bag and the exit code. The bytes it records are the wire bytes (rclpy's own serialiser pads some).
"""
import json
import time
from types import SimpleNamespace

import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("mcap")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from rclpy.event_handler import QoSSubscriptionEventType  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from arm_common import cdr  # noqa: E402
from arm_common.errors import EXIT_RECORDING  # noqa: E402
from arm_common.node_runtime import RUN_QOS_DEPTH, LockstepNode, NodeStartError, qos_for  # noqa: E402
from arm_recording.bag_reader import read_bag  # noqa: E402
from arm_recording.bag_writer import LOST_RECORD  # noqa: E402
from arm_recording.end_of_run import DRAIN_QUIET_S  # noqa: E402
from arm_recording.recorder_node import RecorderNode  # noqa: E402
from known_bags import JOINT_STATE, STORE, rclpy_message, rosbags_bytes, standard_messages  # noqa: E402

TOPICS = "/clock,/joint_states,/diagnostics"
RUN_INFO = {"scenario": "flex1-step", "system": "flex1", "nodes": {"sim": {"Ts": 0.001}}}   # the recorder apart


@pytest.fixture
def ros():
    """A context of its own, in a domain nobody else uses (the launcher's lease), and an executor."""
    from arm_bringup.launcher import DomainLease
    lease = DomainLease()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=lease.domain)
    executor = SingleThreadedExecutor(context=context)
    yield context, executor
    nodes = executor.get_nodes()
    executor.shutdown()
    for node in nodes:
        node.destroy_node()
    rclpy.shutdown(context=context)
    context.destroy()     # the participant goes now, so the next test's nodes in this domain never hear of it
    lease.release()


class StandInSim(LockstepNode):
    """What the recorder hears of a sim: its announcement, /clock, /joint_states and /diagnostics."""

    def __init__(self, context):
        super().__init__("sim", context=context)
        self.pubs = {t: self.create_publisher(c, t, qos_for(t))
                     for t, c in (("/clock", Clock), ("/joint_states", JointState), ("/diagnostics", DiagnosticArray))}
        self.announced = {}
        self.subscribe_ready(lambda name, a: self.announced.setdefault(name, a))

    def final_status(self) -> None:
        self.pubs["/diagnostics"].publish(DiagnosticArray(status=[DiagnosticStatus(
            name="sim", message="run complete", values=[KeyValue(key="steps", value="3"),
                                                         KeyValue(key="exit_code", value="0")])]))


def recorder_node(context, bag, run_info=RUN_INFO, topics=TOPICS):
    overrides = [Parameter("bag", value=str(bag)), Parameter("topics", value=topics)]
    if run_info is not None:
        path = bag.parent / "run_info.json"
        path.write_text(json.dumps(run_info))
        overrides.append(Parameter("run_info", value=str(path)))
    return RecorderNode(own_signals=False, context=context, parameter_overrides=overrides)


def spin_until(executor, condition, timeout=15.0, what="the condition"):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        executor.spin_once(timeout_sec=0.02)


def spin_for(executor, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)


def started(ros, tmp_path, **options):
    """A recorder and a stand-in sim, both built; the recorder announced."""
    context, executor = ros
    recorder = recorder_node(context, tmp_path / "run", **options)
    sim = StandInSim(context)
    for node in (recorder, sim):
        executor.add_node(node)
    recorder.on_built()
    spin_for(executor, 0.3)
    assert "recorder" not in sim.announced       # the sim has not announced itself yet
    sim.on_built()
    spin_until(executor, lambda: "recorder" in sim.announced, what="the recorder's announcement")
    return recorder, sim


def states(n):
    return [cdr.encode_joint_state(k * 1_000_000, ("q1", "q2"), [0.1 * k, -0.2 * k], [k, 2.0 * k])
            for k in range(n)]


def test_it_records_the_published_bytes_and_closes_once_the_run_has_ended_and_its_nodes_left(ros, tmp_path):
    context, executor = ros
    recorder, sim = started(ros, tmp_path)
    announced = sim.announced["recorder"]
    assert {"/clock", "/joint_states", "/diagnostics"} <= set(announced.subscribes)
    sent = states(20)
    t0 = time.time_ns()
    for k, raw in enumerate(sent):
        sim.pubs["/clock"].publish(cdr.encode_clock(k * 1_000_000))
        sim.pubs["/joint_states"].publish(raw)
    sim.final_status()
    spin_until(executor, lambda: recorder.recorder.writer.message_count == 41, what="the messages")
    spin_for(executor, 2 * DRAIN_QUIET_S)
    assert not recorder.done                      # the sim is still in the graph
    executor.remove_node(sim)
    sim.destroy_node()
    spin_until(executor, lambda: recorder.done, what="the recorder's end")
    assert recorder.exit_code == 0
    bag = read_bag(tmp_path / "run", raw_topics=["/joint_states", "/clock"])
    assert [raw for _, raw in bag.raw["/joint_states"]] == sent
    assert [cdr.stamp_of(raw) for _, raw in bag.raw["/clock"]] == [k * 1_000_000 for k in range(20)]
    assert all(t0 <= log <= time.time_ns() for log, _ in bag.raw["/joint_states"])   # the wall time received
    (status,) = bag.messages["/diagnostics"][0][1].status
    assert status.name == "sim" and [v.key for v in status.values] == ["steps", "exit_code"]
    assert {k: json.loads(v) for k, v in bag.metadata_named("arm_run")[0].items()} == RUN_INFO
    assert bag.bag_metadata["message_count"] == 41 and not bag.truncated


def test_each_topic_is_recorded_with_what_its_writers_offer(ros, tmp_path):
    import yaml
    context, executor = ros
    recorder = recorder_node(context, tmp_path / "run", run_info=None)
    recorder.close()
    qos = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"][0] for t in yaml.safe_load(
        (tmp_path / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["topics_with_message_count"]}
    assert {t: (q["reliability"], q["durability"], q["history"], q["depth"]) for t, q in qos.items()} == {
        "/clock": ("reliable", "volatile", "keep_last", RUN_QOS_DEPTH),
        "/joint_states": ("reliable", "volatile", "keep_last", RUN_QOS_DEPTH),
        "/diagnostics": ("reliable", "transient_local", "keep_last", 10)}
    assert read_bag(tmp_path / "run").metadata_named("arm_run") == []     # no run_info: no record


def test_the_run_ends_on_diagnostics_even_when_they_are_not_recorded(ros, tmp_path):
    context, executor = ros
    recorder, sim = started(ros, tmp_path, topics="/joint_states")
    sim.pubs["/joint_states"].publish(states(1)[0])
    sim.final_status()
    executor.remove_node(sim)
    sim.destroy_node()
    spin_until(executor, lambda: recorder.done, what="the recorder's end")
    assert recorder.exit_code == 0
    bag = read_bag(tmp_path / "run")
    assert bag.topic_types == {"/joint_states": JOINT_STATE} and len(bag.messages["/joint_states"]) == 1


def test_a_stop_signal_closes_after_a_drain_counted_from_the_signal_with_exit_130(ros, tmp_path):
    context, executor = ros
    recorder, sim = started(ros, tmp_path)
    sim.pubs["/joint_states"].publish(states(1)[0])
    spin_until(executor, lambda: recorder.recorder.writer.message_count == 1, what="the message")
    spin_for(executor, 2 * DRAIN_QUIET_S)          # the last message is long past
    signalled = time.monotonic()
    recorder.on_signal()
    spin_until(executor, lambda: recorder.done, what="the recorder's end")
    assert time.monotonic() - signalled > DRAIN_QUIET_S
    assert recorder.exit_code == 130 and read_bag(tmp_path / "run").message_counts["/joint_states"] == 1


def test_a_loss_reported_on_a_reader_goes_into_the_bag_and_the_exit_code(ros, tmp_path):
    context, executor = ros
    recorder, sim = started(ros, tmp_path)
    lost = SimpleNamespace(total_count=7, total_count_change=7)   # the fields of rclpy's QoSMessageLostInfo
    (handler,) = [h for h in recorder.readers["/joint_states"].event_handlers
                  if h.event_type == QoSSubscriptionEventType.RCL_SUBSCRIPTION_MESSAGE_LOST]
    handler.callback(lost)                          # what DDS reports on the reader's message-lost event
    sim.final_status()
    executor.remove_node(sim)
    sim.destroy_node()
    spin_until(executor, lambda: recorder.done, what="the recorder's end")
    assert recorder.exit_code == EXIT_RECORDING
    assert read_bag(tmp_path / "run").metadata_named(LOST_RECORD) == [{"/joint_states": "7"}]


def test_closed_otherwise_it_still_writes_a_complete_bag(ros, tmp_path):
    context, executor = ros
    recorder, sim = started(ros, tmp_path)
    sim.pubs["/joint_states"].publish(states(1)[0])
    spin_until(executor, lambda: recorder.recorder.writer.message_count == 1, what="the message")
    recorder.close()                                 # rclpy shut down, or its container stops
    assert not recorder.done
    bag = read_bag(tmp_path / "run")
    assert not bag.truncated and bag.message_counts["/joint_states"] == 1


def test_given_no_bag_it_records_into_bags_named_by_the_time(ros, tmp_path, monkeypatch):
    """As `ros2 bag record` does (rosbag2_<local time>), under the bags folder (ARM_BAGS_DIR, else ./bags)."""
    import time
    context, _ = ros
    monkeypatch.setenv("ARM_BAGS_DIR", str(tmp_path / "mine"))
    before = time.time()
    node = RecorderNode(own_signals=False, context=context)
    after = time.time()
    try:
        (bag,) = (tmp_path / "mine").iterdir()
        names = {time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S", time.localtime(t)) for t in (before, after)}
        assert bag.name in names and (bag / f"{bag.name}_0.mcap").is_file()
        assert node.recorder.bag == str(bag)
    finally:
        node.close()
        node.destroy_node()


def test_a_bag_it_cannot_write_stops_it_at_start_with_the_recordings_exit_code(ros, tmp_path):
    context, _ = ros
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "run_0.mcap").write_bytes(b"")   # never overwrite a recording
    with pytest.raises(NodeStartError, match="cannot write the bag") as taken:
        recorder_node(context, tmp_path / "run", run_info=None)
    assert taken.value.exit_code == EXIT_RECORDING


# -- why the recorder keeps raw bytes ------------------------------------------------------------------------
def test_serialize_message_pads_but_raw_bytes_are_exact(rclpy_raw_bytes):
    from rclpy.serialization import serialize_message
    expected = standard_messages()["/joint_states"]
    k = 0  # effort is empty for k % 3 == 0
    fields = expected[k][1]
    raw = rclpy_raw_bytes["/joint_states"][k]
    assert raw == rosbags_bytes("/joint_states", fields)  # the wire bytes are exact CDR
    STORE.deserialize_cdr(raw, JOINT_STATE)
    padded = serialize_message(rclpy_message("/joint_states", fields))
    # Longer than the wire bytes (and its alignment padding is not even zeroed).
    assert len(padded) > len(raw)
    with pytest.raises(Exception, match="size mismatch"):
        STORE.deserialize_cdr(padded, JOINT_STATE)
