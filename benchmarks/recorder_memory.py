"""The recorder streams: its peak memory must not grow with the run's length, and at 4 topics × 1 kHz it
must lose nothing. Run:
    eval "$(./arm env)"; python benchmarks/recorder_memory.py [--seconds 20 200]
It starts the real `recorder` executable in a free ROS_DOMAIN_ID, publishes 4 JointState topics at 1 kHz
from this process for each length, ends the run as the sim does (a final `sim` status), and prints the
recorder's peak RSS, the messages published and recorded, and the MCAP size.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TOPICS = ("/joint_states", "/arm/current/feedback", "/arm/current/feedforward", "/arm/motor_current")
RATE_HZ = 1000.0


def record(seconds: float, workdir: Path) -> dict:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from arm_recording.bag_reader import read_bag
    from arm_bringup.launcher import DomainLease, find_executable, node_environment, write_params_file
    from arm_common import messages
    from arm_common.node_runtime import RUN_QOS, STATUS_QOS
    from sensor_msgs.msg import JointState

    lease = DomainLease()
    bag = workdir / f"rec_{int(seconds)}s"
    params = workdir / f"recorder_{int(seconds)}s.yaml"
    write_params_file(params, "recorder", {"bag": str(bag), "topics": ",".join(TOPICS)})
    proc = subprocess.Popen([str(find_executable("arm_recording", "recorder")), "--ros-args", "--params-file",
                             str(params)], env=node_environment(lease.domain), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=lease.domain)
    node = rclpy.create_node("bench_publisher", context=ctx)
    pubs = [node.create_publisher(JointState, t, RUN_QOS) for t in TOPICS]
    diag = node.create_publisher(DiagnosticArray, "/diagnostics", STATUS_QOS)
    deadline = time.monotonic() + 60
    while not all(p.get_subscription_count() >= 1 for p in pubs) or diag.get_subscription_count() < 1:
        assert time.monotonic() < deadline, "the recorder never subscribed"
        time.sleep(0.05)
    names = ["link1", "link2", "motor1", "motor2"]
    n = int(seconds * RATE_HZ)
    t0 = time.monotonic()
    for k in range(n):
        wait = t0 + k / RATE_HZ - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        msg = messages.joint_state(k * 1_000_000, names, [0.1 * k] * 4, [0.2] * 4, [0.3] * 4)
        for p in pubs:
            p.publish(msg)
    status = DiagnosticStatus(name="sim", message="run complete", values=[KeyValue(key="exit_code", value="0")])
    end = DiagnosticArray(status=[status])
    diag.publish(end)
    for p in pubs + [diag]:
        p.wait_for_all_acked(rclpy.duration.Duration(seconds=10))
    node.destroy_node()
    rclpy.shutdown(context=ctx)
    _, code, usage = os.wait4(proc.pid, 0)
    lease.release()
    assert not read_bag(bag, topics=[]).truncated, f"{bag}: the recorder left a truncated file"
    recorded = _recorded(bag)
    return {"seconds": seconds, "published": n * len(TOPICS), "recorded": sum(recorded[t] for t in TOPICS),
            "peak_rss_mb": usage.ru_maxrss / 1024, "mcap_mb": sum(f.stat().st_size for f in bag.glob("*.mcap")) / 2**20,
            "exit": os.waitstatus_to_exitcode(code)}


def _recorded(bag: Path) -> dict:
    import yaml
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, nargs="+", default=[20.0, 200.0])
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seconds in args.seconds:
            rows.append(record(seconds, Path(tmp)))
    print("| run | messages published | recorded | lost | recorder peak RSS | MCAP |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['seconds']:g} s at 4 × 1 kHz | {r['published']} | {r['recorded']} | "
              f"{r['published'] - r['recorded']} | {r['peak_rss_mb']:.1f} MB | {r['mcap_mb']:.1f} MB |")
    if len(rows) > 1:
        print(f"peak RSS ratio {rows[-1]['seconds'] / rows[0]['seconds']:g}× longer run: "
              f"{rows[-1]['peak_rss_mb'] / rows[0]['peak_rss_mb']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
