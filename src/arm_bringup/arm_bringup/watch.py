"""A live terminal view of a run: `arm run ... --watch`, or `arm watch --domain N` beside a running stack.

A listener node in the run's ROS_DOMAIN_ID (it only subscribes) pairs /joint_states with /arm/reference by
stamp and shows, a few times a second: simulated time, step rate, the position error of every joint, the
motor currents and torques, and the driver's counters (rejected, saturated, slew-limited) from /diagnostics.
"""
from __future__ import annotations

import sys
import threading
import time
from collections import OrderedDict

REFRESH_S = 0.25
CLEAR = "\x1b[H\x1b[2J"


class LiveState:
    """What the view shows, updated from messages (plain Python: rendering is testable without ROS)."""

    def __init__(self):
        self.t = 0.0
        self.steps = 0
        self.names: list[str] = []
        self.position: list[float] = []
        self.effort: list[float] = []
        self.errors: dict[str, float] = {}
        self.references: OrderedDict[int, dict] = OrderedDict()
        self.driver: dict[str, str] = {}
        self.sim_message = ""
        self.ended = False     # the sim's final status (it carries an exit code) has arrived, or the sim left
        self.sim_seen = False  # in the DDS graph
        self.started = time.monotonic()
        self.rate_mark = (time.monotonic(), 0)
        self.rate = 0.0

    def on_reference(self, stamp: int, names, positions) -> None:
        self.references[stamp] = dict(zip(names, positions))
        while len(self.references) > 64:
            self.references.popitem(last=False)

    def on_state(self, stamp: int, names, position, effort) -> None:
        self.t, self.steps = stamp * 1e-9, self.steps + 1
        self.names, self.position, self.effort = list(names), list(position), list(effort)
        ref = self.references.get(stamp)
        if ref is not None:
            self.errors = {n: p - ref[n] for n, p in zip(names, position) if n in ref}
        now = time.monotonic()
        if now - self.rate_mark[0] >= 1.0:
            self.rate = (self.steps - self.rate_mark[1]) / (now - self.rate_mark[0])
            self.rate_mark = (now, self.steps)

    def on_diagnostic(self, name: str, message: str, values: dict) -> None:
        if name == "current_driver":
            self.driver = values
        elif name == "sim":
            self.sim_message = message
            self.ended = self.ended or "exit_code" in values

    def on_graph(self, node_names) -> None:
        """The graph's node names: a sim that has left it has ended the run, even if its final status never
        reached this view (it exits a few seconds after sending it, whether or not this view acknowledged)."""
        if "sim" in node_names:
            self.sim_seen = True
        elif self.sim_seen and not self.ended:
            self.ended = True
            self.sim_message = self.sim_message or "left the run without a final status this view received"

    def render(self) -> str:
        lines = [f"arm watch  t = {self.t:9.3f} s   {self.rate:7.0f} steps/s   states seen {self.steps}",
                 "", f"{'joint':10s} {'position':>14s} {'error (x - ref)':>16s} {'effort':>14s}"]
        for i, n in enumerate(self.names):
            err = self.errors.get(n)
            eff = self.effort[i] if i < len(self.effort) else float("nan")
            lines.append(f"{n:10s} {self.position[i]:14.6g} {'' if err is None else f'{err:16.6g}':>16s} {eff:14.6g}")
        d = self.driver
        lines += ["", f"driver: steps {d.get('steps', '-')}  rejected {d.get('rejected', 0)}  saturated "
                      f"{d.get('saturated', 0)}  slew-limited {d.get('slew_limited', 0)}  malformed "
                      f"{d.get('malformed', 0)}"]
        if self.sim_message:
            lines.append(f"sim: {self.sim_message}")
        lines.append("position and error [rad or m]; effort: the joint's torque [N·m] or force [N] "
                     "(/joint_states effort)")
        return "\n".join(lines)


class Watcher:
    """Listens in `domain` on a thread of its own; `start()`, then `stop()`."""

    def __init__(self, domain: int, stream=sys.stderr, clear: bool | None = None):
        self.domain, self.stream = domain, stream
        self.clear = stream.isatty() if clear is None else clear
        self.state = LiveState()
        self._stop = threading.Event()
        self.error: BaseException | None = None   # what ended the listener, if it failed
        self._thread = threading.Thread(target=self._listen, daemon=True)

    def start(self):
        self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=5)
        self.stream.write(("" if self.clear else "\n") + self.state.render() + "\n")
        self.stream.flush()

    @property
    def listening(self) -> bool:
        return self._thread.is_alive()

    def _listen(self):
        try:
            self._run()
        except BaseException as err:   # handed to the caller's thread: a dead listener must not look idle
            self.error = err

    def _run(self):
        import rclpy
        import rclpy.executors

        from arm_common import dds_profile
        dds_profile.use_fast_announcements()   # the run's nodes, started after this view, hear of it at once
        context = rclpy.context.Context()
        rclpy.init(context=context, domain_id=self.domain)
        node = rclpy.create_node("arm_watch", context=context)
        listen(node, self.state)
        # A viewer needs no speed: the stable executor, not the experimental EventsExecutor of the nodes.
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        try:
            self._show_until_stopped(executor, node)
        finally:
            executor.shutdown()
            node.destroy_node()
            rclpy.shutdown(context=context)

    def _show_until_stopped(self, executor, node) -> None:
        """Spin, and draw the view every REFRESH_S, until `stop()`."""
        last = 0.0
        while not self._stop.is_set():
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if now - last >= REFRESH_S:
                last = now
                self.state.on_graph(node.get_node_names())
                self.stream.write((CLEAR if self.clear else "\n") + self.state.render() + "\n")
                self.stream.flush()


def stamp_ns(message) -> int:
    """A message's header stamp [ns]."""
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def listen(node, state: LiveState) -> None:
    """`node`'s subscriptions that feed `state`: the states and references (best effort: a viewer never holds
    the run back) and the diagnostics."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.BEST_EFFORT)
    node.create_subscription(JointState, "/joint_states",
                             lambda m: state.on_state(stamp_ns(m), m.name, m.position, m.effort), qos)
    node.create_subscription(JointTrajectory, "/arm/reference",
                             lambda m: state.on_reference(stamp_ns(m), m.joint_names, m.points[0].positions)
                             if m.points else None, qos)
    # Transient local like the sim's publisher: a view that matches the sim late (discovery under load) still
    # gets the final status that ends it.
    status_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: [
        state.on_diagnostic(st.name, st.message, {v.key: v.value for v in st.values}) for st in m.status],
        status_qos)


def watch_domain(domain: int) -> int:
    """`arm watch --domain N`: until the run it watches ends (the sim's final status), or Ctrl-C."""
    w = Watcher(domain).start()
    try:
        while not w.state.ended and w.listening:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    w.stop()
    if w.error is not None:
        raise w.error
    print("the run ended" if w.state.ended else "stopped (the run goes on)", file=sys.stderr)
    return 0
