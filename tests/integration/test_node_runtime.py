"""The executor loop every node uses: rclpy 7.1.6's EventsExecutor only works with spin_once(timeout_sec)."""
import os
import signal
import subprocess
import time

import pytest

rclpy = pytest.importorskip("rclpy")


def test_events_executor_with_spin_once_timeout_delivers_messages(free_domain):
    from rclpy.experimental import EventsExecutor
    from std_msgs.msg import String
    from arm_common.node_runtime import RUN_QOS
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=free_domain)
    try:
        executor = EventsExecutor(context=context)
        pub_node = rclpy.create_node("talker", context=context)
        sub_node = rclpy.create_node("listener", context=context)
        got = []
        sub_node.create_subscription(String, "/chatter", lambda m: got.append(m.data), RUN_QOS)
        pub = pub_node.create_publisher(String, "/chatter", RUN_QOS)
        executor.add_node(pub_node)
        executor.add_node(sub_node)
        deadline = time.monotonic() + 20
        i = 0
        while len(got) < 5 and time.monotonic() < deadline:
            pub.publish(String(data=str(i)))
            i += 1
            executor.spin_once(timeout_sec=0.05)
        assert len(got) >= 5
        executor.shutdown()
        pub_node.destroy_node()
        sub_node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def wait_for_node(name, domain, timeout=30.0):
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        probe = rclpy.create_node("probe", context=context)
        deadline = time.monotonic() + timeout
        while name not in probe.get_node_names():
            assert time.monotonic() < deadline, f"node {name} never appeared"
            time.sleep(0.05)
        probe.destroy_node()
    finally:
        rclpy.shutdown(context=context)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_node_process_stops_promptly_on_signal(sig, free_domain):
    from arm_bringup.launcher import find_executable
    env = dict(os.environ, ROS_DOMAIN_ID=str(free_domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.Popen([str(find_executable("arm_control", "reference"))], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        wait_for_node("reference", free_domain)   # it is up and spinning
        assert proc.poll() is None
        os.killpg(proc.pid, sig)
        code = proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert code in (0, 130, -sig), code
