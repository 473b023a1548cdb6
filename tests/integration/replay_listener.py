"""A user's own subscriber in a process of its own: `python replay_listener.py OUT.json TOPIC=TYPE=N ...`.

It subscribes raw (RELIABLE, KEEP_ALL) to each topic, and once it has received its N messages on every one
writes {topic: [hex of each message's CDR, in arrival order]} to OUT.json and exits 0. Exits 1 with
what it had if that has not happened within BOUND_S (a generous bound: a guarantee, not a speed measure)."""
from __future__ import annotations

import importlib
import json
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

BOUND_S = 120.0
QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                 history=HistoryPolicy.KEEP_ALL)


def main(out: str, specs: list[str]) -> int:
    rclpy.init()
    node = rclpy.create_node("replay_listener")
    received: dict[str, list[str]] = {}
    wanted: dict[str, int] = {}
    for spec in specs:
        topic, type_name, count = spec.split("=")
        wanted[topic] = int(count)
        package, kind, name = type_name.split("/")
        cls = getattr(importlib.import_module(f"{package}.{kind}"), name)
        received[topic] = []
        node.create_subscription(cls, topic, lambda raw, t=topic: received[t].append(raw.hex()), QOS, raw=True)
    deadline = time.monotonic() + BOUND_S
    while time.monotonic() < deadline and any(len(received[t]) < n for t, n in wanted.items()):
        rclpy.spin_once(node, timeout_sec=0.1)
    with open(out, "w") as f:
        json.dump(received, f)
    rclpy.shutdown()
    return 0 if all(len(received[t]) >= n for t, n in wanted.items()) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2:]))
