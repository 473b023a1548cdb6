"""`arm play BAG [--rate R]`: a recording's topics published again, as they were recorded, with its /clock.

Every topic whose message type is installed gets a publisher of its recorded QoS (`arm_recording.playback`)
and its messages' recorded CDR bytes, in log order, paced by the recording's simulated clock at R simulated
seconds per wall second. So `ros2 topic echo`, Foxglove or a user's own node consume a past run as if it were
live (with `use_sim_time`, a node follows the replayed /clock). Nothing is decoded or re-serialised.
"""
from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

from arm_common.errors import ArmError, Interrupted
from arm_recording.bag_reader import raw_messages
from arm_recording.playback import due_times, offered_qos
from arm_recording.recording_path import recording_files
from arm_recording.sqlite_bag import is_sqlite_bag

ACK_TIMEOUT_S = 5.0   # at the end: how long reliable readers get to acknowledge the last messages


def _qos_profile(qos):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(reliability=ReliabilityPolicy[qos.reliability.upper()],
                      durability=DurabilityPolicy[qos.durability.upper()],
                      history=HistoryPolicy[qos.history.upper()], depth=qos.depth)


def _message_class(type_name: str):
    """The installed class of a recorded type, None when it is not installed (or the name is not pkg/msg/Name)."""
    from arm_recording.recorder_node import message_class
    try:
        return message_class(type_name)
    except (ImportError, AttributeError, ValueError):
        return None


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def play(path: Path, rate: float = 1.0, wait_for: tuple[str, ...] = (), out=sys.stderr) -> int:
    """Publish the recording at `path` once; start when every topic of `wait_for` has a subscriber."""
    if not rate > 0.0 or rate > 1e6:
        raise ArmError(f"--rate = {rate} is invalid: allowed (0, 1e6] simulated seconds per wall second")
    if not is_sqlite_bag(path):
        recording_files(path)   # a path that holds no recording: one line, exit 2
    topics, messages, truncated = raw_messages(path)
    if truncated:
        print(f"note: the recording is truncated ({truncated}); playing what was recorded", file=out)
    classes = {t: _message_class(info.type) for t, info in topics.items()}
    skipped = sorted(t for t, c in classes.items() if c is None)
    if skipped:
        print("not played (message type not installed): " + ", ".join(f"{t} ({topics[t].type})" for t in skipped),
              file=out)
    for topic in wait_for:
        if classes.get(topic) is None:
            raise ArmError(f"--wait-for {topic}: the recording has no playable topic of that name; "
                           f"its topics: {', '.join(sorted(t for t, c in classes.items() if c))}")
    messages = [m for m in messages if classes[m[1]] is not None]
    due = due_times(messages, rate)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from arm_common import dds_profile
    dds_profile.use_fast_announcements()   # a reader that starts after us hears of us within 0.5 s
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from arm_common.node_runtime import wait_for_acknowledgements
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)   # SIGINT stays Python's KeyboardInterrupt
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        node = rclpy.create_node("arm_play")
        pubs = {t: node.create_publisher(c, t, _qos_profile(offered_qos(topics[t].offered_qos_profiles)))
                for t, c in classes.items() if c is not None}
        domain = os.environ.get("ROS_DOMAIN_ID", "0")
        print(f"playing {len(messages)} messages on {len(pubs)} topics from {path} at rate {rate:g}, "
              f"ROS_DOMAIN_ID={domain}: watch it with `ROS_DOMAIN_ID={domain} ros2 topic echo /joint_states`",
              file=out, flush=True)
        if wait_for:
            print(f"waiting for a subscriber on {', '.join(wait_for)}...", file=out, flush=True)
            while any(pubs[t].get_subscription_count() == 0 for t in wait_for):
                time.sleep(0.05)
        t0 = time.monotonic()
        for (_, topic, data), at in zip(messages, due):
            delay = t0 + at - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            pubs[topic].publish(data)
        wait_for_acknowledgements(list(pubs.values()), ACK_TIMEOUT_S)
        print(f"played {len(messages)} messages: {(due[-1] if due else 0.0) * rate:.3f} s of the recording's time",
              file=out)
        node.destroy_node()
        return 0
    except KeyboardInterrupt:
        raise Interrupted("playback interrupted") from None
    finally:
        rclpy.try_shutdown()
