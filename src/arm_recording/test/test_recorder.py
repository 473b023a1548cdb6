"""The recorder without ROS (arm_recording.recorder): a real bag in a temporary folder, clocks and a log of the
test's own. What it writes and when it stamps it, a failed write, lost messages, the closing and the exit code."""
import errno
import json

import pytest
import yaml

pytest.importorskip("mcap")

from arm_common.cdr import encode_clock  # noqa: E402
from arm_common.errors import EXIT_RECORDING  # noqa: E402
from arm_recording.bag_reader import read_bag  # noqa: E402
from arm_recording.bag_writer import LOST_RECORD  # noqa: E402
from arm_recording.end_of_run import DRAIN_QUIET_S  # noqa: E402
from arm_recording.qos_profiles import qos_profiles_yaml  # noqa: E402
from arm_recording.recorder import STATUS_TOPIC, Recorder, read_run_info, recorded_topics  # noqa: E402

RUN_INFO = {"scenario": "flex1-step", "system": "flex1", "nodes": {"sim": {"Ts": 0.001}, "flex1_controller": {}}}
QOS = {"/clock": qos_profiles_yaml(depth=7), "/joint_states": qos_profiles_yaml(depth=9),
       "/diagnostics": qos_profiles_yaml(durability="transient_local", depth=10)}


class Log:
    def __init__(self):
        self.lines = []

    def info(self, text):
        self.lines.append(("info", text))

    def error(self, text):
        self.lines.append(("error", text))


class Clocks:
    """A wall clock [ns] and a monotonic clock [s] that the test moves."""

    def __init__(self):
        self.wall, self.now = 1_700_000_000_000_000_000, 100.0

    def wall_ns(self):
        return self.wall

    def monotonic(self):
        return self.now


def make(tmp_path, topics="/clock,/joint_states", run_info=RUN_INFO, composed=False):
    log, clocks, failures = Log(), Clocks(), []
    recorder = Recorder(str(tmp_path / "run"), topics, run_info, 4096, QOS.__getitem__, composed, log,
                        lambda: failures.append(True), wall_ns=clocks.wall_ns, monotonic=clocks.monotonic)
    return recorder, log, clocks, failures


def test_the_topics_and_the_run_info_are_read_from_the_parameters(tmp_path):
    assert recorded_topics("/clock,,/joint_states,") == ["/clock", "/joint_states"]
    assert recorded_topics("") == []
    assert read_run_info("") == {}
    (tmp_path / "info.json").write_text(json.dumps(RUN_INFO))
    assert read_run_info(str(tmp_path / "info.json")) == RUN_INFO


def test_the_bag_opens_with_the_run_record_and_each_topic_with_its_type_and_qos(tmp_path):
    recorder, _, _, _ = make(tmp_path)
    assert recorder.topics == ["/clock", "/joint_states"] and recorder.run_nodes == {"sim", "flex1_controller"}
    assert recorder.failed is False and recorder.closed is False and recorder.lost == {}
    recorder.close()
    bag = read_bag(tmp_path / "run")
    assert bag.topic_types == {"/clock": "rosgraph_msgs/msg/Clock", "/joint_states": "sensor_msgs/msg/JointState"}
    assert {k: json.loads(v) for k, v in bag.metadata_named("arm_run")[0].items()} == RUN_INFO
    meta = yaml.safe_load((tmp_path / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert [t["topic_metadata"]["offered_qos_profiles"] for t in meta["topics_with_message_count"]] == [
        yaml.safe_load(QOS["/clock"]), yaml.safe_load(QOS["/joint_states"])]
    with pytest.raises(KeyError):
        make(tmp_path / "other", topics="/no/such/topic")


def test_diagnostics_are_read_whether_or_not_they_are_recorded(tmp_path):
    recorder, _, _, _ = make(tmp_path)
    assert recorder.subscribed == ["/clock", "/joint_states", STATUS_TOPIC]
    both, _, _, _ = make(tmp_path / "b", topics="/diagnostics,/clock")
    assert both.subscribed == ["/diagnostics", "/clock"]
    assert make(tmp_path / "c", run_info={})[0].writer is not None


def test_a_message_is_written_at_its_wall_time_and_starts_the_drain_again(tmp_path):
    recorder, _, clocks, _ = make(tmp_path)
    clocks.now = 250.0
    recorder.record("/clock", encode_clock(5))
    assert recorder.end.last_message == 250.0
    clocks.wall += 1000
    recorder.record("/diagnostics", b"not recorded here")
    assert recorder.end.last_message == 250.0 and recorder.writer.message_count == 1
    recorder.close()
    bag = read_bag(tmp_path / "run", raw_topics=["/clock"])
    assert bag.raw["/clock"] == [(1_700_000_000_000_000_000, encode_clock(5))]
    assert yaml.safe_load((tmp_path / "run" / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]["starting_time"]["nanoseconds_since_epoch"] == 1_700_000_000_000_000_000


def test_the_sims_final_status_ends_the_run_and_the_drain_decides_when_to_close(tmp_path):
    recorder, _, clocks, _ = make(tmp_path)
    nobody, nothing = (lambda: []), (lambda: False)
    recorder.record("/clock", encode_clock(1))
    assert not recorder.may_close(nobody, nothing)
    recorder.on_status("sim", ["steps", "exit_code"])
    assert recorder.end.run_ended and not recorder.may_close(nobody, nothing)   # the drain has not passed
    clocks.now += 1.1 * DRAIN_QUIET_S
    assert recorder.may_close(nobody, nothing)
    assert not recorder.may_close(lambda: ["sim"], nothing)                      # a node of the run is still there
    composed, _, composed_clocks, _ = make(tmp_path / "composed", composed=True)
    composed.on_status("sim", ["exit_code"])
    composed_clocks.now += 1.1 * DRAIN_QUIET_S
    assert composed.may_close(lambda: ["sim"], nothing)                          # its neighbours stay until it is done


def no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_a_failed_write_ends_the_recording_at_once(tmp_path):
    recorder, log, clocks, failures = make(tmp_path)
    recorder.record("/clock", encode_clock(1))
    recorder.writer.flush()
    recorder.writer.write = no_space
    recorder.record("/clock", encode_clock(2))
    assert recorder.failed and failures == [True] and recorder.end.last_message == 100.0
    bag = str(tmp_path / "run")
    assert log.lines == [("error", f"recording stopped: No space left on device while writing {bag}; the bag keeps "
                                   f"every chunk written before (arm analyze reads it); free space, then "
                                   f"`arm reindex {bag}` makes it complete")]
    recorder.record("/clock", encode_clock(3))       # nothing more is written, nor is the failure said again
    assert failures == [True] and len(log.lines) == 1
    recorder.on_status("sim", ["exit_code"])
    clocks.now += 10.0
    assert not recorder.may_close(lambda: [], lambda: False)
    meta = yaml.safe_load((tmp_path / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == 1                 # what the file holds


def test_a_failure_whose_metadata_cannot_be_written_says_so(tmp_path):
    recorder, log, _, _ = make(tmp_path)
    recorder.writer.abandon = lambda: False
    recorder.fail(OSError(errno.EIO, "Input/output error"))
    (_, text), = log.lines
    assert "Input/output error while writing" in text
    assert "(arm analyze reads it; its metadata.yaml could not be updated)" in text
    recorder, log, _, _ = make(tmp_path / "b")
    recorder.writer.abandon = lambda: True
    recorder.fail(OSError("no errno"))
    assert "recording stopped: no errno while writing" in log.lines[0][1]


def test_lost_messages_go_into_the_bag_and_make_the_exit_code_5_once_the_run_has_ended(tmp_path):
    recorder, log, _, _ = make(tmp_path)
    recorder.on_lost("/joint_states", 3)
    recorder.on_lost("/joint_states", 5.0)            # DDS reports the total so far
    assert recorder.lost == {"/joint_states": 5}
    recorder.on_status("sim", ["exit_code"])
    assert recorder.close() and recorder.closed and recorder.exit_code == EXIT_RECORDING
    assert log.lines == [("info", f"closed {tmp_path / 'run'}: /clock=0, /joint_states=0")]
    assert recorder.close() and len(log.lines) == 1   # closing again does nothing
    assert read_bag(tmp_path / "run").metadata_named(LOST_RECORD) == [{"/joint_states": "5"}]


def test_the_exit_code_follows_the_end_of_the_run(tmp_path):
    ended, _, _, _ = make(tmp_path / "a")
    ended.on_status("sim", ["exit_code"])
    ended.end.on_signal(0.0)
    assert ended.exit_code == 0                        # stopped by the launcher after the run's end
    cut, _, _, _ = make(tmp_path / "b")
    cut.end.on_signal(0.0)
    assert cut.exit_code == 130
    cut.on_lost("/clock", 1)
    assert cut.exit_code == 130                        # cut short: the interruption is what is said
    whole, _, _, _ = make(tmp_path / "c")
    assert whole.close() and whole.exit_code == 0
    assert read_bag(tmp_path / "c" / "run").metadata_named(LOST_RECORD) == []


def test_a_close_that_fails_on_the_disk_is_a_failed_recording(tmp_path):
    recorder, log, _, failures = make(tmp_path)
    recorder.writer.close = no_space
    assert not recorder.close()
    assert recorder.failed and not recorder.closed and failures == [True]
    assert log.lines[0][0] == "error" and "No space left on device" in log.lines[0][1]
