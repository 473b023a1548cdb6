"""A reader that joins a running stack late, as `ros2 topic echo` does with no QoS flags, and what it gets.

    python benchmarks/late_reader.py [--duration 20] [--join-after-steps 3000] [--listen 3] [--topic /joint_states]

Starts `arm run flex2-point` in a free ROS_DOMAIN_ID, joins it once the sim is past `--join-after-steps`, and
prints: the QoS the reader chose from the publishers' (echo's rule), how long its first message took, how many
it got in `--listen` seconds, the message-lost events DDS reported, and whether the stamps were one
forward-only live stream (no history replayed). Figures, not a pass/fail: the test of the same reader
is tests/integration/test_late_reader.py.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def echo_qos(node, topic: str, timeout_s: float = 30.0):
    """The QoS `ros2 topic echo` subscribes with when given no QoS flag (ros2topic's `choose_qos`): the
    `sensor_data` profile's depth 5, reliable if every publisher is, transient-local if every publisher is."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    deadline = time.monotonic() + timeout_s
    while not (infos := node.get_publishers_info_by_topic(topic)):
        if time.monotonic() > deadline:
            raise TimeoutError(f"no publisher of {topic} discovered within {timeout_s} s")
        time.sleep(0.05)
    reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class LateReader:
    """Joins `domain` now and subscribes to `topic` with echo's QoS; `stop()` returns what it got."""

    def __init__(self, domain: int, topic: str = "/joint_states"):
        import rclpy
        import rclpy.experimental
        from rclpy.event_handler import SubscriptionEventCallbacks
        from sensor_msgs.msg import JointState

        from arm_common import cdr
        self.started = time.monotonic()
        self.arrivals: list[tuple[float, int]] = []   # (seconds since started, stamp [ns])
        self.lost_events: list[int] = []              # each event's count of lost messages
        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("late_reader", context=self.ctx)
        self.executor = rclpy.experimental.EventsExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.qos = echo_qos(self.node, topic)
        self.subscribed = time.monotonic() - self.started
        self.node.create_subscription(
            JointState, topic, lambda raw: self.arrivals.append((time.monotonic() - self.started, cdr.stamp_of(raw))),
            self.qos, raw=True,
            event_callbacks=SubscriptionEventCallbacks(message_lost=lambda s: self.lost_events.append(s.total_count_change)))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def stop(self) -> dict:
        import rclpy
        self._stop.set()
        self._thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)
        stamps = [s for _, s in self.arrivals]
        steps = {b - a for a, b in zip(stamps, stamps[1:])}
        return {"reliability": self.qos.reliability.name.lower(), "durability": self.qos.durability.name.lower(),
                "discovered_after_s": round(self.subscribed, 3),
                "first_message_after_s": round(self.arrivals[0][0], 3) if self.arrivals else None,
                "messages": len(stamps), "lost_events": len(self.lost_events), "lost": sum(self.lost_events),
                "stamp_steps_ns": sorted(steps), "first_stamp_ns": stamps[0] if stamps else None}


def sim_step(work: Path, layout: str = "distributed") -> int:
    """The last step the sim's progress line announced (the log of its process in the run's work folder)."""
    try:
        lines = (work / "logs" / ("sim.log" if layout == "distributed" else f"{layout}.log")).read_text().splitlines()
    except OSError:
        return 0
    hits = [line for line in lines if line.startswith("progress")]
    return int(hits[-1].split()[1].split("/")[0]) if hits else 0


def start_run(out: Path, domain: int, duration: float, layout: str = "distributed") -> subprocess.Popen:
    """`arm run` in `domain`; its output goes to <out>.log (a pipe nobody reads would stall it)."""
    env = {**os.environ, "ARM_ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out.parent / f"{out.name}.log", "w") as log:
        return subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--no-plots",
                                 "--set", f"duration={duration}", "--set", f"layout={layout}", "--out", str(out)],
                                cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)


def run_output(out: Path) -> str:
    return (out.parent / f"{out.name}.log").read_text()[-2000:]


def join_late(out: Path, domain: int, duration: float, after_steps: int, listen_s: float,
              topic: str = "/joint_states", layout: str = "distributed") -> tuple[dict, subprocess.Popen]:
    """Start a run (`layout`: distributed or composed), join it with a LateReader once the sim is past
    `after_steps`, listen, then wait for the run's end. Returns (what the reader got, the finished run)."""
    run = start_run(out, domain, duration, layout)
    work = out.parent / f".{out.name}.run"
    try:
        while sim_step(work, layout) < after_steps:
            if run.poll() is not None:
                raise RuntimeError(f"the run ended (exit {run.returncode}) before step {after_steps}:\n"
                                   f"{run_output(out)}")
            time.sleep(0.05)
        reader = LateReader(domain, topic)
        time.sleep(listen_s)
        got = reader.stop()
        run.wait(timeout=600)
    finally:
        if run.poll() is None:
            run.kill()
    return got, run


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=20.0, help="the run's simulated seconds")
    p.add_argument("--join-after-steps", type=int, default=3000)
    p.add_argument("--listen", type=float, default=3.0, help="wall seconds the reader listens")
    p.add_argument("--topic", default="/joint_states")
    p.add_argument("--repeat", type=int, default=1)
    args = p.parse_args(argv)
    sys.path.insert(0, str(REPO / "src" / "arm_bringup"))
    from arm_bringup.launcher import DomainLease
    for i in range(args.repeat):
        lease = DomainLease()
        domain = lease.domain
        lease.release()
        with tempfile.TemporaryDirectory() as tmp:
            got, run = join_late(Path(tmp) / "run", domain, args.duration, args.join_after_steps, args.listen,
                                 args.topic)
        got["run_exit"] = run.returncode
        steps = got.pop("stamp_steps_ns")
        got["stamps_forward_only"] = bool(steps) and min(steps) > 0
        got["skipped_samples"] = bool(steps) and max(steps) > min(steps)   # the depth-5 reader fell behind
        print(json.dumps(got), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
