"""The fault matrix: each fault with the real processes; the report and /diagnostics name what happened."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from arm_bringup.flex2_analysis import load_recording
from arm_bringup.offline import run_flex2
from arm_bringup.scenarios import load

from conftest import REPO, arm


def start_run(out, *sets):
    args = [sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--no-plots", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    return subprocess.Popen(args, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_until(condition, timeout=60.0, what="condition"):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


def sim_step(work):
    try:
        hits = [l for l in (work / "logs" / "sim.log").read_text().splitlines() if l.startswith("progress")]
    except OSError:
        return 0
    return int(hits[-1].split()[1].split("/")[0]) if hits else 0


def test_controller_killed_mid_run_watchdog_safe_current_and_clean_end(bags):
    out = bags / "kill"
    proc = start_run(out, "duration=60", "controller=pd", "watchdog_s=1.0", "command=zoh", "Ts=0.0001")
    work = bags / ".kill.run"
    wait_until(lambda: (work / "pids.json").exists() and sim_step(work) > 200, what="the run to step")
    os.kill(json.loads((work / "pids.json").read_text())["lqr_pid"], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 4, stderr
    report = json.loads((out / "report.json").read_text())
    assert "lqr_pid stopped answering" in report["sim_message"]
    assert "lqr_pid" in stderr and "exited with code -9" in stderr
    rec = load_recording(out)
    assert len(rec.t) == report["steps"] + 1 and not rec.truncated
    # The last step got the safe (zero) current: the sim's last state reports zero motor torque... of the
    # step it applied; and the driver said so on /diagnostics.
    assert np.all(rec.motor_torque[-1] == 0.0)
    assert any("watchdog" in d["message"] for d in rec.diagnostics if d["name"] == "current_driver")


def inject(domain, topic, stamps, make):
    """Publish injected messages from a process of our own (the test), transient-local like the stack."""
    import rclpy
    from arm_common.node_runtime import RUN_QOS
    from sensor_msgs.msg import JointState
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node("injector", context=ctx)
    pub = node.create_publisher(JointState, topic, RUN_QOS)
    for s in stamps:
        pub.publish(make(s))
    return ctx, node, pub


def test_nan_and_out_of_range_commands_are_rejected_counted_and_never_reach_the_plant(bags, run_domain):
    from arm_common import messages
    free_domain = run_domain
    out = bags / "nan"
    # Bad feedback for steps 50..52 (NaN) and 53..54 (1e12 A), waiting in the driver before the real ones.
    bad = {**{50 + i: float("nan") for i in range(3)}, 53: 1e12, 54: 1e12}
    ctx, node, pub = inject(free_domain, "/arm/current/feedback", [k * 1_000_000 for k in bad],
                            lambda s: messages.joint_state(s, ["motor1", "motor2"], effort=[bad[s // 1_000_000]] * 2))
    try:
        proc = arm("run", "flex2-point", "--set", "controller=pd", "--set", "command=zoh", "--set", "Ts=0.001",
                   "--set", "duration=0.2", "--set", "gains=dlqr", "--set", "variant=physical", "--no-plots",
                   "--out", str(out), env={"ARM_ROS_DOMAIN_ID": str(free_domain)})
    finally:
        node.destroy_node()
        rclpy_shutdown(ctx)
    report = json.loads((out / "report.json").read_text())
    assert report["counts"]["rejected"] == 5 and report["sim_exit_code"] == 0
    rec = load_recording(out)
    assert np.all(np.isfinite(rec.x)) and np.all(np.abs(rec.motor_torque) < 1e6)


def rclpy_shutdown(ctx):
    import rclpy
    rclpy.shutdown(context=ctx)


def test_sigint_to_the_launcher_stops_every_node_and_closes_the_bag(bags):
    out = bags / "sigint"
    proc = start_run(out, "duration=60", "controller=pd")
    work = bags / ".sigint.run"
    wait_until(lambda: (work / "pids.json").exists() and sim_step(work) > 100, what="the run to step")
    pids = json.loads((work / "pids.json").read_text())
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    assert proc.returncode == 130
    for pid in pids.values():
        assert not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] == "Z"
    assert (out / "metadata.yaml").exists()
    assert not load_recording(out).truncated      # closed with its summary (validated again by conftest)


def test_two_runs_at_once_do_not_cross_talk(bags):
    runs = [start_run(bags / f"twin{i}", "duration=0.3", f"controller={c}") for i, c in enumerate(("pd", "pid_ff"))]
    for p in runs:
        p.communicate(timeout=300)
        assert p.returncode == 0
    for i, c in enumerate(("pd", "pid_ff")):
        rec = load_recording(bags / f"twin{i}")
        twin = run_flex2(load("flex2-point").with_overrides({"controller": c, "duration": 0.3}).settings)
        assert np.array_equal(rec.x, twin.x)


@pytest.mark.allow_truncated
def test_recorder_killed_bag_readable_by_all_and_reported_truncated(bags):
    out = bags / "reckill"
    proc = start_run(out, "duration=4", "controller=pd")
    work = bags / ".reckill.run"
    wait_until(lambda: (work / "pids.json").exists() and sim_step(work) > 1000, what="the run to step")
    os.kill(json.loads((work / "pids.json").read_text())["recorder"], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1 and "recorder failed (exit -9); bag reindexed" in stderr
    # The truncated original as killed: mcap_ros2's streaming reader reads it up to its last chunk.
    from mcap.stream_reader import StreamReader
    from mcap.exceptions import EndOfFile
    from mcap.records import Message
    n = 0
    with open(out / "reckill_0.mcap.truncated", "rb") as f:
        try:
            for record in StreamReader(f).records:
                n += isinstance(record, Message)
        except EndOfFile:
            pass
    assert n > 1000
    # The reindexed bag: rosbags reads all of it, counts match metadata.yaml; arm analyze says truncated.
    from conftest import validate_bag
    validate_bag(out)
    report = json.loads(arm("analyze", str(out), "--json", "--no-plots").stdout)
    assert report["truncated"] and "reindexed after" in report["truncation_reason"]
    assert 1000 < report["samples"] < 4001


def test_late_and_duplicated_messages_are_ignored_by_stamp(bags, run_domain):
    """Once the run is past t = 50 ms, a late state and a late command for t = 20 ms arrive; the recording
    must equal the numpy twin, and the sim counts the stale command."""
    import threading
    import rclpy
    import rclpy.experimental
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from arm_common import messages
    from arm_common.node_runtime import RUN_QOS
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=run_domain)
    node = rclpy.create_node("injector", context=ctx)
    state_pub = node.create_publisher(JointState, "/joint_states", RUN_QOS)
    cmd_pub = node.create_publisher(JointState, "/arm/motor_current", RUN_QOS)
    sent = []

    def on_clock(msg):
        t = msg.clock.sec * 10**9 + msg.clock.nanosec
        # Only once our writers are matched with the sim and recorder (and controller, driver): a message
        # nobody has matched yet would simply never arrive.
        matched = cmd_pub.get_subscription_count() >= 2 and state_pub.get_subscription_count() >= 3
        if t >= 50_000_000 and matched and not sent:
            late = 20_000_000
            state_pub.publish(messages.joint_state(late, ["link1", "link2", "motor1", "motor2"],
                                                   [9.0] * 4, [9.0] * 4, [0.0] * 4))
            cmd_pub.publish(messages.joint_state(late, ["motor1", "motor2"], effort=[1e4, 1e4]))
            sent.append(t)
    node.create_subscription(Clock, "/clock", on_clock, RUN_QOS)
    executor = rclpy.experimental.EventsExecutor(context=ctx)
    executor.add_node(node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.05) for _ in iter(stop.is_set, True)])
    spinner.start()
    try:
        settings = ["controller=pd", "command=zoh", "Ts=0.001", "duration=1.0", "gains=dlqr", "variant=physical"]
        args = [a for s in settings for a in ("--set", s)]
        arm("run", "flex2-point", *args, "--no-plots", "--out", str(bags / "late"),
            env={"ARM_ROS_DOMAIN_ID": str(run_domain)})
    finally:
        stop.set()
        spinner.join()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    assert sent, "the injector never saw the run pass 50 ms"
    report = json.loads((bags / "late" / "report.json").read_text())
    assert report["counts"]["stale"] >= 1
    rec = load_recording(bags / "late")
    twin = run_flex2(load("flex2-point").with_overrides(
        {"controller": "pd", "command": "zoh", "Ts": 0.001, "duration": 1.0, "gains": "dlqr",
         "variant": "physical"}).settings)
    assert np.array_equal(rec.x, twin.x)
