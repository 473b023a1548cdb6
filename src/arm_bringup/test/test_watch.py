"""A live view of a run (arm_bringup.watch): the state it shows, paired by stamp, when it ends, what it renders,
and the listener's subscriptions fed with real messages."""
import pytest

from arm_bringup.watch import LiveState


def test_live_state_pairs_state_and_reference_by_stamp_and_renders():
    s = LiveState()
    s.on_reference(10, ["link1", "link2"], [1.0, 2.0])
    s.on_reference(20, ["link1", "link2"], [5.0, 5.0])
    s.on_state(10, ["link1", "link2"], [1.5, 1.0], [3.0, 4.0])
    assert s.errors == {"link1": 0.5, "link2": -1.0}
    s.on_diagnostic("current_driver", "ok", {"steps": "1", "rejected": "2", "saturated": "0"})
    text = s.render()
    assert "link1" in text and "0.5" in text and "rejected 2" in text


def test_the_view_ends_on_the_sims_final_status_or_when_the_sim_has_left_the_graph():
    s = LiveState()
    s.on_graph(["recorder"])                  # the sim not yet there: nothing has ended
    assert not s.ended
    s.on_graph(["recorder", "sim"])
    s.on_diagnostic("sim", "stepping", {"steps": "3"})
    assert not s.ended
    s.on_diagnostic("sim", "run complete", {"exit_code": "0"})
    assert s.ended and "sim: run complete" in s.render()

    lost = LiveState()
    lost.on_graph(["sim"])
    lost.on_graph(["recorder"])               # gone, its final status never heard
    assert lost.ended and "without a final status" in lost.render()


def test_a_listener_that_fails_ends_arm_watch_with_its_error(monkeypatch):
    """A dead listener must not look like a quiet run: arm watch would wait for an end it can never see."""
    from arm_bringup import watch

    def broken(self):
        raise RuntimeError("no context")
    monkeypatch.setattr(watch.Watcher, "_run", broken)
    with pytest.raises(RuntimeError, match="no context"):
        watch.watch_domain(7)


def test_a_stamp_is_seconds_and_nanoseconds_in_nanoseconds():
    import types
    from arm_bringup.watch import stamp_ns
    message = types.SimpleNamespace(header=types.SimpleNamespace(stamp=types.SimpleNamespace(sec=3, nanosec=25)))
    assert stamp_ns(message) == 3_000_000_025


def test_the_view_keeps_the_last_64_references_and_shows_an_unpaired_state_without_error():
    s = LiveState()
    for stamp in range(100):
        s.on_reference(stamp, ["link1"], [float(stamp)])
    assert list(s.references) == list(range(36, 100))
    s.on_state(10, ["link1"], [1.0], [])          # its reference is gone: no error shown, no effort given
    assert s.errors == {} and s.t == 10e-9 and s.steps == 1
    line = s.render().splitlines()[3]
    assert line.startswith("link1") and line.endswith("nan") and "1" in line


def test_the_listener_feeds_the_view_from_real_messages():
    pytest.importorskip("rclpy")
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from arm_bringup.watch import listen

    class Node:
        def __init__(self):
            self.subscriptions = {}

        def create_subscription(self, msg_type, topic, callback, qos):
            self.subscriptions[topic] = (msg_type, callback, qos)

    node, s = Node(), LiveState()
    listen(node, s)
    assert {t: v[0] for t, v in node.subscriptions.items()} == {
        "/joint_states": JointState, "/arm/reference": JointTrajectory, "/diagnostics": DiagnosticArray}
    assert node.subscriptions["/joint_states"][2].reliability == ReliabilityPolicy.BEST_EFFORT
    assert node.subscriptions["/diagnostics"][2].durability == DurabilityPolicy.TRANSIENT_LOCAL
    reference = JointTrajectory(joint_names=["link1"], points=[JointTrajectoryPoint(positions=[0.25])])
    reference.header.stamp.nanosec = 5
    node.subscriptions["/arm/reference"][1](reference)
    node.subscriptions["/arm/reference"][1](JointTrajectory(joint_names=["link1"]))   # no point: nothing
    state = JointState(name=["link1"], position=[1.0], effort=[2.0])
    state.header.stamp.nanosec = 5
    node.subscriptions["/joint_states"][1](state)
    assert s.errors == {"link1": 0.75} and s.effort == [2.0]
    status = DiagnosticStatus(name="sim", message="run complete", values=[KeyValue(key="exit_code", value="0")])
    node.subscriptions["/diagnostics"][1](DiagnosticArray(status=[status]))
    assert s.ended and s.sim_message == "run complete"
