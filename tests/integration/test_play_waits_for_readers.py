"""`arm play` to a reader that was there first (reliable, depth 1 000, in a process of its own): each play is a
new DDS participant, which learns of the reader only at the reader's next announcement, so a player that
published at once lost the recording's start. It waits until its writer has matched the readers the graph
shows (arm_recording.reader_match): the reader's first message of every play is the recording's first, in
20 of 20 plays (`-m slow`; 3 in the default suite), and the player says how many readers it matched."""
import io
import os
import signal
import subprocess
import sys
import time

import pytest
from arm_common import cdr, messages
from arm_recording.bag_writer import BagWriter
from arm_recording.player import play
from arm_recording.qos_profiles import qos_profiles_yaml

STEPS = 50
READER = """
import sys
import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node("first_reader")
qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                 history=HistoryPolicy.KEEP_LAST, depth=1000)
out = open(sys.argv[1], "w")
node.create_subscription(JointState, "/joint_states", lambda raw: (out.write(raw.hex() + "\\n"), out.flush()),
                         qos, raw=True)
print("subscribed", flush=True)
try:
    rclpy.spin(node)
except Exception:
    pass
"""


def write_bag(path):
    """/joint_states at 1 ms steps, stamps 0 … STEPS-1 ms (no /clock: paced by the log time)."""
    with BagWriter(path) as writer:
        writer.add_topic("/joint_states", "sensor_msgs/msg/JointState", qos_profiles_yaml(depth=1000))
        for k in range(STEPS):
            t = k * 1_000_000
            writer.write("/joint_states", messages.joint_state(t, ["j"], [0.1 * k]), t, t)


@pytest.mark.parametrize("plays", [3, pytest.param(20, marks=pytest.mark.slow)])
def test_a_reader_started_first_gets_the_first_message_of_every_play(plays, tmp_path, free_domain, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", str(free_domain))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    write_bag(tmp_path / "bag")
    got = tmp_path / "received.txt"
    reader = subprocess.Popen([sys.executable, "-c", READER, str(got)], env=dict(os.environ), stdout=subprocess.PIPE,
                              text=True, start_new_session=True)
    said = []
    try:
        assert reader.stdout.readline().strip() == "subscribed"
        for _ in range(plays):
            out = io.StringIO()
            assert play(tmp_path / "bag", rate=1.0, out=out) == 0
            said.append(out.getvalue())
        time.sleep(0.5)
    finally:
        os.killpg(reader.pid, signal.SIGINT)
        reader.wait(timeout=30)
    stamps = [cdr.stamp_of(bytes.fromhex(line)) for line in got.read_text().split()]
    starts = [i for i, s in enumerate(stamps) if s == 0]
    assert len(starts) == plays and starts[0] == 0   # every play's first message, and nothing before it
    assert stamps == list(range(0, STEPS * 1_000_000, 1_000_000)) * plays   # and each play whole, in order
    assert all("matched 1 reader on 1 topic in" in text for text in said), said
