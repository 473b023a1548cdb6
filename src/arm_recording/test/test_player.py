"""`arm play` (arm_recording.player): what it plays and refuses, the publishers' QoS it makes of what the recording
offered, and, started as a process of its own, the recorded bytes it publishes to a subscriber in this one."""
import io
import os
from collections import Counter
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("mcap")

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from arm_common.errors import ArmError  # noqa: E402
from arm_recording import player  # noqa: E402
from arm_recording.bag_writer import BagWriter  # noqa: E402
from arm_recording.message_definitions import MessageDefinition  # noqa: E402
from arm_recording.qos_profiles import qos_profiles_yaml  # noqa: E402
from arm_recording.replay_timing import PlaybackQos  # noqa: E402
from known_bags import N, TS_NS, raw_messages, write_bag  # noqa: E402


def test_arm_play_refuses_a_bad_rate_and_a_missing_recording_in_one_line(tmp_path, capsys):
    from arm_bringup.cli import main
    (tmp_path / "bag").mkdir()
    assert main(["play", str(tmp_path / "nothing")]) == 2
    assert main(["play", str(tmp_path / "bag"), "--rate", "0"]) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 2 and "no recording" in lines[0] and "--rate = 0.0 is invalid" in lines[1]


def test_the_rate_must_be_positive_and_at_most_a_million():
    for rate in (0.0, -1.0, float("nan"), 1.5e6):
        with pytest.raises(ArmError, match=r"--rate = .* is invalid: allowed \(0, 1e6\]"):
            player.play("unused", rate)


def test_a_stop_signal_interrupts_and_a_hang_up_first_leaves_the_terminal(monkeypatch):
    import signal
    left = []
    monkeypatch.setattr(player, "leave_terminal", lambda: left.append(True))
    for signum, leaves in ((signal.SIGTERM, []), (signal.SIGHUP, [True])):
        with pytest.raises(KeyboardInterrupt):
            player._interrupt(signum, None)
        assert left == leaves


def test_a_publishers_qos_is_what_the_recording_offered():
    qos = player._qos_profile(PlaybackQos("best_effort", "transient_local", "keep_all", 3))
    assert (qos.reliability, qos.durability, qos.history, qos.depth) == (
        ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.TRANSIENT_LOCAL, HistoryPolicy.KEEP_ALL, 3)
    assert player._qos_profile(PlaybackQos()).reliability == ReliabilityPolicy.RELIABLE


def test_only_installed_message_types_are_played():
    from sensor_msgs.msg import JointState
    assert player._message_class("sensor_msgs/msg/JointState") is JointState
    for missing in ("no_such_msgs/msg/Thing", "sensor_msgs/msg/NoSuchType", "not a type name"):
        assert player._message_class(missing) is None


@pytest.fixture
def bag(tmp_path):
    """The known flex2-like bag, with a topic of a type no package installs."""
    path = write_bag(tmp_path / "run")
    with BagWriter(tmp_path / "extra") as writer:
        writer.add_topic("/odd", "odd_msgs/msg/Odd", qos_profiles_yaml(),
                         definition=MessageDefinition("odd_msgs/msg/Odd", "int32 x\n", ""))
        writer.write("/odd", b"\x00\x01\x00\x00\x05\x00\x00\x00", 5, 5)
    (path / "run_1.mcap").write_bytes((tmp_path / "extra" / "extra_0.mcap").read_bytes())
    return path


def test_what_cannot_be_played_is_said_and_a_wait_for_it_refused(bag):
    out = io.StringIO()
    topics, classes, counts = player.playable(bag, (), out)
    assert "/odd" in topics and "/odd" not in classes
    assert out.getvalue() == "not played (message type not installed): /odd (odd_msgs/msg/Odd)\n"
    _, every, _ = raw_messages(bag)
    assert counts == Counter(t for _, t, _ in every if t != "/odd") and set(counts) <= set(classes)
    with pytest.raises(ArmError, match="--wait-for /odd: the recording has no playable topic of that name; "
                                       "its topics: /arm/controller_design, /arm/drive"):
        player.playable(bag, ("/joint_states", "/odd"), io.StringIO())


def test_a_truncated_recording_is_played_as_far_as_it_goes(bag, tmp_path):
    data = (bag / "run_0.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:len(data) // 2])
    out = io.StringIO()
    _, _, counts = player.playable(cut, ("/joint_states",), out)
    assert out.getvalue().startswith("note: the recording is truncated (cut.mcap: ") and counts["/joint_states"]
    assert counts == Counter(t for _, t, _ in raw_messages(cut)[1])
    with pytest.raises(ArmError, match="no recording"):
        player.playable(tmp_path / "nothing", (), io.StringIO())


def test_played_as_a_process_a_subscriber_gets_the_recorded_bytes_in_order(bag, tmp_path):
    from arm_bringup.launcher import DomainLease
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    _, messages, _ = raw_messages(bag)
    recorded = [data for _, topic, data in messages if topic == "/joint_states"]
    lease = DomainLease()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=lease.domain)
    try:
        node = rclpy.create_node("listener", context=context)
        received = []
        node.create_subscription(JointState, "/joint_states", received.append, QoSProfile(
            reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL), raw=True)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        code = ("import sys; from pathlib import Path; from arm_recording.player import play; "
                "sys.exit(play(Path(sys.argv[1]), 2.0, ('/joint_states',)))")
        proc = subprocess.Popen([sys.executable, "-c", code, str(bag)], env=env, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60
        while (len(received) < len(recorded) or proc.poll() is None) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        err = proc.communicate(timeout=10)[1]
        assert proc.returncode == 0, err
        assert received == recorded
        assert f"playing {len(messages) - 1} messages on 7 topics from {bag} at rate 2" in err
        # The recording's clock runs from 0 to its last stamp, (N − 1) steps of TS_NS.
        assert err.splitlines()[-1] == f"played {len(messages) - 1} messages: {(N - 1) * TS_NS / 1e9:.3f} s of the " \
                                       "recording's time"
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
        context.destroy()
        lease.release()
