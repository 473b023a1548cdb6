"""How long a node takes to see another on localhost, with our Fast DDS profile and with Fast DDS's defaults.

    eval "$(./arm env)"; python benchmarks/discovery_time.py [--tries 10] [--periods 0.5,3]

A running node (its own process) publishes /bench_discovery at 200 Hz. Each try starts a new process that
creates a node and a reader of the topic (reliable, volatile) and reports, from the node's creation: when the
writer appeared in its graph (participant and endpoint discovery) and when its first message arrived. Both
processes use a profile whose announcement period is each of `--periods` (0.5 s: `arm_common.dds_profile`;
3 s: Fast DDS's own default), the tries of the periods interleaved. Prints the median and the 90th
percentile of each: figures, not a pass/fail.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

WRITER = """
import time, rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("bench_writer")
pub = node.create_publisher(String, "/bench_discovery", 10)
print("up", flush=True)
while True:
    pub.publish(String(data="x"))
    time.sleep(0.005)
"""
READER = """
import time, rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("bench_reader")
t0 = time.monotonic()   # from the node's creation on: discovery, not the participant's own start-up
got = []
node.create_subscription(String, "/bench_discovery", lambda m: got or got.append(time.monotonic()), 10)
seen = None
while not got and time.monotonic() - t0 < 30:
    rclpy.spin_once(node, timeout_sec=0.005)
    if seen is None and node.count_publishers("/bench_discovery"):
        seen = time.monotonic()
print(f"{(seen or got[0]) - t0} {got[0] - t0 if got else float('nan')}", flush=True)
"""


def profile(period_s: float, folder: Path) -> Path:
    """A Fast DDS profile file like arm_common.dds_profile's, with this announcement period."""
    from arm_common import dds_profile
    sec, nsec = int(period_s), int(round((period_s - int(period_s)) * 1e9))
    text = dds_profile.PROFILE.replace("<sec>0</sec>", f"<sec>{sec}</sec>").replace(
        f"<nanosec>{dds_profile.ANNOUNCEMENT_PERIOD_NS}</nanosec>", f"<nanosec>{nsec}</nanosec>")
    path = folder / f"profile_{period_s:g}.xml"
    path.write_text(text)
    return path


def environment(period_s: float, folder: Path, domain: int) -> dict:
    return {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "FASTRTPS_DEFAULT_PROFILES_FILE": str(profile(period_s, folder))}


def one_try(env: dict) -> tuple[float, float]:
    out = subprocess.run([sys.executable, "-c", READER], env=env, capture_output=True, text=True, timeout=60)
    seen, first = out.stdout.split()
    return float(seen), float(first)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tries", type=int, default=10)
    p.add_argument("--periods", default="0.5,3")
    a = p.parse_args(argv)
    from arm_bringup.launcher import DomainLease
    periods = [float(v) for v in a.periods.split(",")]
    results = {period: [] for period in periods}
    with tempfile.TemporaryDirectory() as tmp:
        leases = {period: DomainLease() for period in periods}
        writers = {period: subprocess.Popen([sys.executable, "-c", WRITER], stdout=subprocess.PIPE, text=True,
                                            env=environment(period, Path(tmp), leases[period].domain))
                   for period in periods}
        try:
            for w in writers.values():
                w.stdout.readline()
            time.sleep(1.0)
            for _ in range(a.tries):
                for period in periods:   # interleaved: the machine's load falls on each alike
                    results[period].append(one_try(environment(period, Path(tmp), leases[period].domain)))
        finally:
            for w in writers.values():
                w.kill()
            for lease in leases.values():
                lease.release()
    print(f"{a.tries} tries per period, load {os.getloadavg()[0]:.1f}; seconds after the node was created")
    for period, rows in results.items():
        seen, first = np.array(rows).T
        print(f"announcement period {period:g} s: writer in the graph median {np.median(seen):.2f}, "
              f"p90 {np.percentile(seen, 90):.2f}; first message median {np.median(first):.2f}, "
              f"p90 {np.percentile(first, 90):.2f}, max {first.max():.2f}")


if __name__ == "__main__":
    main()
