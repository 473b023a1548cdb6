"""`arm play BAG [--rate R]`: a recording's topics published again, as they were recorded, with its /clock.

It starts once its writers have matched the readers already there (`arm_recording.reader_match`, at most
`--match-timeout` seconds), so a `ros2 topic echo` started before it gets the first message; it says how
many it found.

Every topic whose message type is installed gets a publisher of its recorded QoS (`arm_recording.replay_timing`)
and its messages' recorded CDR bytes, in log order, paced by the recording's simulated clock at R simulated
seconds per wall second. So `ros2 topic echo`, Foxglove or a user's own node consume a past run as if it were
live (with `use_sim_time`, a node follows the replayed /clock). Nothing is decoded or re-serialised.

The recording is read twice, each time as a stream (`BagStream`: one chunk of each file in memory): once for its
topics and counts, once as it is published. So an hour's recording plays in the memory of a 20 s one.
"""
from __future__ import annotations

import os
import signal
import sys
import time
from collections import Counter
from pathlib import Path

from arm_common.errors import ArmError, Interrupted
from arm_common.terminal import leave_terminal
from arm_recording import reader_match
from arm_recording.bag_stream import BagStream
from arm_recording.replay_timing import CLOCK_TOPIC, offered_qos, paced
from arm_recording.recording_path import recording_files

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
    if signum == signal.SIGHUP:   # its terminal closed: what it says on stopping must not fail
        leave_terminal()
    raise KeyboardInterrupt


def play(path: Path, rate: float = 1.0, wait_for: tuple[str, ...] = (), out=sys.stderr,
         match_timeout_s: float = reader_match.TIMEOUT_S) -> int:
    """Publish the recording at `path` once; start when the readers already there have matched (at most
    `match_timeout_s`) and every topic of `wait_for` has a subscriber."""
    if not rate > 0.0 or rate > 1e6:
        raise ArmError(f"--rate = {rate} is invalid: allowed (0, 1e6] simulated seconds per wall second")
    if not 0.0 <= match_timeout_s <= 3600.0:
        raise ArmError(f"--match-timeout = {match_timeout_s} is invalid: allowed [0, 3600] s")
    topics, classes, counts = playable(path, wait_for, out)
    total = sum(counts.values())
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from arm_common import dds_profile
    dds_profile.use_fast_announcements()   # a reader that starts after us hears of us within 0.5 s
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)   # SIGINT stays Python's KeyboardInterrupt
    signal.signal(signal.SIGTERM, _interrupt)
    signal.signal(signal.SIGHUP, _interrupt)   # its terminal closed
    try:
        node = rclpy.create_node("arm_play")
        pubs = {t: node.create_publisher(c, t, _qos_profile(offered_qos(topics[t].offered_qos_profiles)))
                for t, c in classes.items()}
        domain = os.environ.get("ROS_DOMAIN_ID", "0")
        print(f"playing {total} messages on {len(pubs)} topics from {path} at rate {rate:g}, "
              f"ROS_DOMAIN_ID={domain}: watch it with `ROS_DOMAIN_ID={domain} ros2 topic echo /joint_states`",
              file=out, flush=True)
        wait_for_readers(node, pubs, match_timeout_s, out)
        messages = paced(BagStream(path, topics=classes), rate, by_clock=counts[CLOCK_TOPIC] > 0)
        played, last_due = _publish(pubs, messages, wait_for, out)
        print(f"played {played} messages: {last_due * rate:.3f} s of the recording's time", file=out)
        node.destroy_node()
        return 0
    except KeyboardInterrupt:
        raise Interrupted("playback interrupted") from None
    finally:
        rclpy.try_shutdown()


def playable(path: Path, wait_for: tuple[str, ...], out) -> tuple[dict, dict, Counter]:
    """(the recording's topics, {topic: its installed message class} of the playable ones, {playable topic: its
    message count}) of the recording at `path`, read as a stream; what cannot be played is said on `out`.
    ArmError when `path` holds no recording or a topic of `wait_for` cannot be played."""
    recording_files(path)   # a path that holds no recording: one line, exit 2
    stream = BagStream(path)
    counts = Counter(topic for _, topic, _ in stream)
    topics, truncated = dict(stream.topics_seen), stream.truncation_reason
    if truncated:
        print(f"note: the recording is truncated ({truncated}); playing what was recorded", file=out)
    classes = {t: _message_class(info.type) for t, info in topics.items()}
    skipped = sorted(t for t, c in classes.items() if c is None)
    if skipped:
        print("not played (message type not installed): " + ", ".join(f"{t} ({topics[t].type})" for t in skipped),
              file=out)
    classes = {t: c for t, c in classes.items() if c is not None}
    for topic in wait_for:
        if topic not in classes:
            raise ArmError(f"--wait-for {topic}: the recording has no playable topic of that name; "
                           f"its topics: {', '.join(sorted(classes))}")
    return topics, classes, Counter({t: n for t, n in counts.items() if t in classes})


def wait_for_readers(node, pubs: dict, timeout_s: float, out) -> None:
    """Until every writer has matched the readers the graph shows on its topic (`reader_match`), and say so."""
    if timeout_s <= 0.0:
        return
    print(f"waiting up to {timeout_s:g} s for the readers already there to match (--match-timeout)", file=out,
          flush=True)
    t0 = time.monotonic()
    while True:
        elapsed = time.monotonic() - t0
        readers = {t: node.count_subscribers(t) for t in pubs}
        matched = {t: pub.get_subscription_count() for t, pub in pubs.items()}
        if reader_match.may_start(elapsed, readers, matched, timeout_s):
            break
        time.sleep(0.02)
    print(reader_match.summary(readers, matched, elapsed), file=out, flush=True)


def _publish(pubs: dict, messages, wait_for: tuple[str, ...], out) -> tuple[int, float]:
    """Each (due [s after the start], topic, data) of `messages` at its due time, once every `wait_for` topic has
    a subscriber; then reliable readers get ACK_TIMEOUT_S to acknowledge the last ones. (How many were published,
    the last one's due time.)"""
    from arm_common.node_runtime import wait_for_acknowledgements
    if wait_for:
        print(f"waiting for a subscriber on {', '.join(wait_for)}...", file=out, flush=True)
        while any(pubs[t].get_subscription_count() == 0 for t in wait_for):
            time.sleep(0.05)
    t0, played, at = time.monotonic(), 0, 0.0
    for at, topic, data in messages:
        delay = t0 + at - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        pubs[topic].publish(data)
        played += 1
    wait_for_acknowledgements(list(pubs.values()), ACK_TIMEOUT_S)
    return played, at
