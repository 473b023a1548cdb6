"""The executor loop every node uses: rclpy 7.1.6's EventsExecutor works with spin_until_future_complete
(and spin_once) given a timeout; `spin_until_done` spins on the node's `finished` future."""
import os
import signal
import subprocess
import time

import pytest

rclpy = pytest.importorskip("rclpy")


def test_spin_until_done_delivers_messages_and_returns_when_the_node_is_done(free_domain):
    from rclpy.experimental import EventsExecutor
    from std_msgs.msg import String
    from arm_common.node_runtime import RUN_QOS, LockstepNode, spin_until_done
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=free_domain)
    try:
        executor = EventsExecutor(context=context)
        talker = rclpy.create_node("talker", context=context)
        listener = LockstepNode("listener", context=context)
        got = []

        def on_message(msg):
            got.append(msg.data)
            if len(got) == 50:
                listener.done = True
        listener.create_subscription(String, "/chatter", on_message, RUN_QOS)
        pub = talker.create_publisher(String, "/chatter", RUN_QOS)
        talker.create_timer(0.001, lambda: pub.publish(String(data=str(len(got)))))
        executor.add_node(talker)
        executor.add_node(listener)
        t0 = time.monotonic()
        spin_until_done(executor, listener, interrupted=lambda: time.monotonic() - t0 > 20)
        assert len(got) == 50 and listener.done
        # Done completes the future the executor spins on: no message is handled after it.
        executor.spin_once(timeout_sec=0.01)
        assert len(got) <= 51
        executor.shutdown()
        talker.destroy_node()
        listener.destroy_node()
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
def test_a_node_process_stops_within_10_s_of_a_signal(sig, free_domain):
    """10 s is a generous bound that documents the guarantee (it stops in well under a second here)."""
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
