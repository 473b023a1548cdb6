"""The rclpy side every node shares: validated parameters, QoS, stamps, and the executor loop.

rclpy 7.1.6's EventsExecutor is twice as fast as the SingleThreadedExecutor here, but its `spin()` and
`spin_once()` without a timeout never run a callback and leave the process deaf to SIGINT/SIGTERM
(measured on this stack), and its `spin()` takes no timeout. Every node therefore spins with
`spin_until_future_complete(node.finished, timeout_sec=...)` (`spin_until_done`): it handles every event
inside the executor until the node is done, returning only to let Python see signals; `spin_once` would
return to Python after each event.
"""
from __future__ import annotations

import contextlib
import faulthandler
import os
import sys
import time
import traceback
from typing import Callable, Iterable

import rclpy
import rclpy.experimental
import rclpy.signals
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from arm_common import cdr, dds_profile, intra_process, run_description
from arm_common.errors import (EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, STACKS_SIGNAL,
                               announce_exit_code, process_exit_code)
from arm_common.launcher_death import die_with_launcher, launcher_pid
from arm_common.lockstep import StepResponder
from arm_common.parameters import Counters, Param, ParameterError, check_change, validate
from arm_common.run_end import EndAfterRun
from arm_common.readiness import (MATCHED_KEY, MATCHED_WRITERS_KEY, PUBLISHES_KEY, READY_TOPIC, SUBSCRIBES_KEY,
                                  Announcement, matched_value, parse_announcement, publishes_value,
                                  subscribes_value)
from arm_common.stop_request import StopOnSignal

# The per-step topics of a run: reliable, so lockstep never loses a step, with a deep history for a reader
# that falls behind; volatile, so a late `ros2 topic echo` gets the live stream at once and not a history
# replayed under it. Step 0 waits until every writer has matched the run's readers (arm_common.readiness).
RUN_QOS_DEPTH = 1000
RUN_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                     history=HistoryPolicy.KEEP_LAST, depth=RUN_QOS_DEPTH)
ACK_POLL_S = 0.005   # how often a closing node looks whether its subscribers have acknowledged
MATCH_POLL_S = 0.1   # how often an announced node looks whether its endpoints' matches changed
# What describes the run (its description, the controller's design, the announcements on /arm/ready): few
# messages, kept for any reader that joins late, like /robot_description.
LATCHED_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         history=HistoryPolicy.KEEP_LAST, depth=run_description.DEPTH)
# /diagnostics: the latest statuses for a late reader (`arm watch` learns the run's end from the final one).
STATUS_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                        history=HistoryPolicy.KEEP_LAST, depth=10)
# /robot_description: the URDF a simulated arm comes from, as robot_state_publisher latches it (depth 1).
ROBOT_DESCRIPTION_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                                   history=HistoryPolicy.KEEP_LAST, depth=1)
LATCHED_TOPICS = {run_description.TOPIC: LATCHED_QOS, "/arm/controller_design": LATCHED_QOS,
                  "/diagnostics": STATUS_QOS, "/robot_description": ROBOT_DESCRIPTION_QOS}
SPIN_TIMEOUT_S = 0.05
END_POLL_S = 0.25    # how often a node started by hand looks whether the run's end was long enough ago

_TYPE_OF = {"float": Parameter.Type.DOUBLE, "int": Parameter.Type.INTEGER, "bool": Parameter.Type.BOOL,
            "str": Parameter.Type.STRING, "float_array": Parameter.Type.DOUBLE_ARRAY,
            "str_array": Parameter.Type.STRING_ARRAY}


def qos_for(topic: str) -> QoSProfile:
    """The QoS a run's writer of `topic` offers (and its readers ask)."""
    return LATCHED_TOPICS.get(topic, RUN_QOS)


class NodeStartError(RuntimeError):
    """A node cannot start: with the parameters it was given (exit code 2), or `exit_code` (the recorder's
    disk: 5)."""

    def __init__(self, message: str, exit_code: int = EXIT_BAD_INPUT):
        super().__init__(message)
        self.exit_code = exit_code


def _plain(value):
    return list(value) if not isinstance(value, (str, bytes, bool, int, float)) and value is not None else value


def declare_parameters(node: Node, schema: Iterable[Param]) -> dict:
    """Declare the schema on `node`, validate the overrides (params file / --ros-args -p) against it.

    Returns the validated values. Raises NodeStartError naming the parameter, its value and the allowed
    range; `run_node` turns that into exit code 2.
    """
    schema = tuple(schema)
    arrays = {p.name for p in schema if p.type.endswith("array")}
    # A parameter file's `name: []` reaches rclpy as a value of no type (None): for our arrays, the empty one.
    overrides = {name: [] if p.value is None and name in arrays else _plain(p.value)
                 for name, p in node._parameter_overrides.items() if name != "use_sim_time"}
    try:
        values = validate(schema, overrides)
    except ParameterError as err:
        raise NodeStartError(f"{node.get_name()}: {err}") from err
    from rcl_interfaces.msg import ParameterDescriptor
    for p in schema:
        # Read-only unless live: `ros2 param set` then refuses it with the reason instead of a silent no-op.
        # An empty array has no element type for rclpy to infer: its type may change when it is set (the
        # schema checks every value anyway).
        descriptor = ParameterDescriptor(description=p.description + (f" [{p.unit}]" if p.unit else ""),
                                         additional_constraints="allowed " + p.allowed(), read_only=not p.live,
                                         dynamic_typing=p.name in arrays and not values[p.name])
        node.declare_parameter(p.name, values[p.name], descriptor, ignore_override=True)
        assert node.get_parameter(p.name).type_ == _TYPE_OF[p.type] or p.type.endswith("array")
    if isinstance(node, LockstepNode):
        node.describe(schema, values)
    return values


def set_stamp(header, t_ns: int) -> None:
    header.stamp.sec, header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)


class LockstepNode(Node):
    """A node that may finish by itself (`self.done = True`) and keeps an exit code."""

    intra_process = None   # rclpy's own endpoints (/rosout, /parameter_events) are made before it is set
    background_reader = False   # in a container, its readers are served after the loop's (the recorder)
    ends_with_run = True   # started by hand, it ends after the sim's end of run (not the sim, nor the recorder)

    def __init__(self, name: str, **node_options):
        # node_options: e.g. cli_args=["--ros-args", "--params-file", f] when composed in one process.
        super().__init__(name, automatically_declare_parameters_from_overrides=False, **node_options)
        self.finished = Future()   # completed when the node is done: it ends the executor's spin at once
        self.exit_code = 0
        self.malformed = Counters()   # per topic: received bytes that are not the topic's CDR
        self.pending_parameters: dict = {}   # live changes accepted, to take effect at the next step
        self._ready_pub = None        # /arm/ready, once the node has announced itself
        self._announced_values = None
        self.intra_process = intra_process.current()   # in a container: its per-step topics stay in-process
        self.local_subscriptions: list[intra_process.LocalSubscription] = []

    # -- endpoints: in a container, the per-step topics are delivered in-process (arm_common.intra_process) --
    def create_publisher(self, msg_type, topic, qos_profile, **kwargs):
        publisher = super().create_publisher(msg_type, topic, qos_profile, **kwargs)
        if self.intra_process is not None and intra_process.routes_locally(publisher.qos_profile):
            self.intra_process.add_publisher(publisher, self)
        return publisher

    def create_subscription(self, msg_type, topic, callback, qos_profile, *, raw: bool = False, **kwargs):
        if self.intra_process is None or not intra_process.routes_locally(qos_profile, raw):
            return self.create_dds_subscription(msg_type, topic, callback, qos_profile, raw=raw, **kwargs)
        reader = self.intra_process.add_subscription(self, msg_type, topic, callback, qos_profile,
                                                     {"raw": raw, **kwargs}, self.background_reader)
        self.local_subscriptions.append(reader)
        return reader

    def matched_readers(self, publisher) -> int:
        """The readers `publisher` reaches: those DDS matched, and this container's own."""
        local = self.intra_process.local_readers(publisher.topic_name) if self.intra_process is not None else 0
        return publisher.get_subscription_count() + local

    def create_dds_subscription(self, *args, **kwargs):
        """rclpy's own subscription (a reader the container does not route in-process)."""
        return super().create_subscription(*args, **kwargs)

    # -- the node's description and its live parameters (arm_common.run_description) -------------------
    def describe(self, schema: tuple[Param, ...], values: dict) -> None:
        """Publish the node's resolved parameters on /arm/run_description and accept changes to the live ones."""
        from std_msgs.msg import String
        self._schema, self._described = schema, dict(values)
        self._live = [p.name for p in schema if p.live]
        self.description_pub = self.create_publisher(String, run_description.TOPIC, LATCHED_QOS)
        self.description_pub.publish(String(data=run_description.message(self.get_name(), values, self._live)))
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def check_parameters(self, cfg: dict) -> None:
        """Raise ValueError when a configuration with a live change cannot run (a node's own rule)."""

    def apply_parameters(self, changes: dict) -> None:
        """Act on live changes at a step boundary (`self.cfg` already holds them)."""

    def _on_set_parameters(self, params):
        from rcl_interfaces.msg import SetParametersResult
        try:
            changes = {p.name: check_change(self._schema, p.name, _plain(p.value)) for p in params}
            self.check_parameters({**self.cfg, **self.pending_parameters, **changes})
        except (ParameterError, ValueError) as err:
            return SetParametersResult(successful=False, reason=f"{self.get_name()}: {err}")
        self.pending_parameters.update(changes)
        self.get_logger().info(f"live change {changes}: takes effect at the next step")
        return SetParametersResult(successful=True)

    def step_boundary(self, stamp_ns: int) -> None:
        """Call before computing the step of `stamp_ns`: pending live changes take effect here, and the
        description says from which step (the analysis knows when)."""
        if not self.pending_parameters:
            return
        from std_msgs.msg import String
        changes, self.pending_parameters = self.pending_parameters, {}
        self.cfg.update(changes)
        self.apply_parameters(changes)
        self.description_pub.publish(String(data=run_description.message(
            self.get_name(), self.cfg, self._live, changed_at_ns=int(stamp_ns), changed=changes)))

    def end_after_run(self) -> None:
        """Started by hand: end (exit 0) GRACE_S after the sim's final /diagnostics status (arm_common.run_end),
        on the steady clock: a node on simulated time would wait for a /clock that no longer comes."""
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.clock import Clock, ClockType
        end = EndAfterRun()

        def on_statuses(msg) -> None:
            for status in msg.status:
                end.on_status(status.name, [v.key for v in status.values], time.monotonic())

        def end_if_due() -> None:
            if end.due(time.monotonic()):
                self.done = True
        self.create_dds_subscription(DiagnosticArray, "/diagnostics", on_statuses, STATUS_QOS)
        self.create_timer(END_POLL_S, end_if_due, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def on_built(self) -> None:
        """Called once the node is built, so every endpoint of it exists: announce it (the recorder defers)."""
        self.announce_ready()

    def announce_ready(self) -> None:
        """Tell the run (on /arm/ready, transient-local) that this node is up: the topics it publishes and
        reads, and what each of its writers and readers has matched; again whenever a count changes."""
        from diagnostic_msgs.msg import DiagnosticStatus
        if self._ready_pub is None:
            self._ready_pub = self.create_publisher(DiagnosticStatus, READY_TOPIC, LATCHED_QOS)
            # Polled, not on matched events: with a matched-event handler on every endpoint, runs under load
            # crashed (SIGSEGV) or hung at shutdown (cause not isolated; the EventsExecutor is experimental).
            self.create_timer(MATCH_POLL_S, self._announce_matches)
        self._announce_matches(force=True)

    def announcement_values(self) -> dict[str, str]:
        """The announcement's key-values now: topics, and the matches of every writer and reader."""
        def per_topic(endpoints, matches) -> dict[str, int]:
            counts: dict[str, int] = {}
            for e in endpoints:
                counts[e.topic_name] = counts.get(e.topic_name, 0) + matches(e)
            return counts
        readers = per_topic(self.publishers, self.matched_readers)
        subscriptions = [*self.subscriptions, *(s for s in self.local_subscriptions if s.dds is None)]
        writers = per_topic(subscriptions, lambda sub: sub.get_publisher_count())
        return {PUBLISHES_KEY: publishes_value(p.topic_name for p in self.publishers),
                SUBSCRIBES_KEY: subscribes_value(s.topic_name for s in subscriptions),
                MATCHED_KEY: matched_value(readers), MATCHED_WRITERS_KEY: matched_value(writers)}

    def _announce_matches(self, force: bool = False) -> None:
        # Not announced yet (the first announcement carries the counts), or a stop signal shut rclpy down: the
        # poll may still fire once while the node closes, and a closing node has nothing to announce.
        if self._ready_pub is None or not self.context.ok():
            return
        values = self.announcement_values()
        if values == self._announced_values and not force:
            return
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
        self._announced_values = values
        try:
            self._ready_pub.publish(DiagnosticStatus(level=DiagnosticStatus.OK, name=self.get_name(),
                                                     message="ready", values=[KeyValue(key=k, value=v)
                                                                              for k, v in values.items()]))
        except Exception:
            if self.context.ok():
                raise   # a real failure; only a publisher shut down under the poll is what stopping does

    def destroy_node(self) -> None:
        self._ready_pub = None   # a poll that still fires must not publish through a destroyed publisher
        super().destroy_node()

    def own_announcement(self) -> Announcement:
        """What this node announces, as the others read it."""
        return parse_announcement(self.announcement_values())

    def subscribe_ready(self, callback: Callable[[str, Announcement], None]):
        """Every node's announcement: callback(node name, its arm_common.readiness.Announcement)."""
        from diagnostic_msgs.msg import DiagnosticStatus
        return self.create_subscription(DiagnosticStatus, READY_TOPIC, lambda msg: callback(
            msg.name, parse_announcement({v.key: v.value for v in msg.values})), LATCHED_QOS)

    def exit_code_when_stopped(self) -> int:
        """The exit code when SIGINT/SIGTERM stopped the node (as `ros2 launch` and `arm run` stop the others
        once the sim has ended the run): 0, it stopped as asked. The sim says 130 if its run was cut short."""
        return 0

    def malformed_counts(self) -> dict[str, int]:
        """The malformed-message counters as /diagnostics values (``malformed <topic>``)."""
        return {f"malformed {topic}": n for topic, n in self.malformed.values.items()}

    @property
    def done(self) -> bool:
        return self.finished.done()

    @done.setter
    def done(self, value: bool) -> None:
        if value and not self.finished.done():
            self.finished.set_result(True)

    # -- the per-step topics, read from their CDR bytes (arm_common.cdr) --------------------------------
    def subscribe_joint_states(self, topic: str, callback: Callable[[cdr.JointStateData], None], qos=RUN_QOS):
        from sensor_msgs.msg import JointState
        return self._subscribe_raw(JointState, topic, cdr.joint_state_reader(), callback, qos)

    def subscribe_trajectory(self, topic: str, callback: Callable[[cdr.TrajectoryData], None], qos=RUN_QOS):
        from trajectory_msgs.msg import JointTrajectory
        return self._subscribe_raw(JointTrajectory, topic, cdr.trajectory_reader(), callback, qos)

    def subscribe_clock(self, callback: Callable[[int], None], qos=RUN_QOS):
        """/clock as its stamp [ns]."""
        from rosgraph_msgs.msg import Clock
        return self._subscribe_raw(Clock, "/clock", cdr.stamp_of, callback, qos)

    def answer_state_and_reference(self, respond, publish) -> StepResponder:
        """A controller's inputs: /joint_states and /arm/reference paired by stamp; `respond(stamp, inputs)`
        computes each step's answer once, and `publish` sends it (again for a re-sent state)."""
        responder = StepResponder(("state", "reference"), respond, publish)
        self.subscribe_joint_states("/joint_states", lambda m: responder.offer("state", m.stamp_ns, m))
        self.subscribe_trajectory("/arm/reference", lambda m: responder.offer("reference", m.stamp_ns, m))
        return responder

    def _subscribe_raw(self, msg_type, topic, read, callback, qos):
        def on_raw(raw: bytes):
            try:
                value = read(raw)
            except ValueError as err:
                # What a typed subscription would never deliver: dropped, counted and logged.
                self.malformed.add(topic)
                self.get_logger().error(f"malformed {topic} message dropped ({err})", throttle_duration_sec=1.0)
                return
            callback(value)
        return self.create_subscription(msg_type, topic, on_raw, qos, raw=True)

    def close(self, ack_timeout_s: float = 3.0) -> None:
        """Before the process exits, let subscribers (the recorder above all) acknowledge what was sent, for
        `ack_timeout_s` in all: a stopped subscriber (SIGSTOP) never acknowledges, and a wait per publisher
        would hold the end of the run for that long times the number of publishers (the final /diagnostics
        status must not wait behind /clock's acknowledgements)."""
        wait_for_acknowledgements(self.publishers, ack_timeout_s)


def wait_for_acknowledgements(publishers: list, timeout_s: float) -> None:
    """Wait until every subscriber of `publishers` has acknowledged what they sent, `timeout_s` in all, the
    publishers side by side: one slow to be acknowledged (a reader answers at the writer's next heartbeat)
    must not spend the time of the others."""
    if not rclpy.ok():
        return
    deadline = time.monotonic() + timeout_s
    pending = list(publishers)
    while pending:
        try:
            pending = [pub for pub in pending if not pub.wait_for_all_acked(Duration(seconds=0))]
        except Exception:
            if not rclpy.ok():   # a stop signal shut rclpy down meanwhile: stopping is what was asked
                return
            raise
        if not pending or time.monotonic() >= deadline:
            return
        time.sleep(ACK_POLL_S)


def spin_until_done(executor, node: LockstepNode, interrupted: Callable[[], bool] = lambda: False) -> None:
    """Spin until `node` is done, rclpy is shut down or `interrupted()`; these are looked at every
    SPIN_TIMEOUT_S, when the executor hands control back to Python (and its signal handlers)."""
    while node.context.ok() and not node.done and not interrupted():
        executor.spin_until_future_complete(node.finished, timeout_sec=SPIN_TIMEOUT_S)


def dump_stacks_on_request() -> None:
    """On STACKS_SIGNAL, every thread's Python stack to stderr (faulthandler: also from inside C code)."""
    faulthandler.register(STACKS_SIGNAL, all_threads=True)


def run_node(factory: Callable[[], LockstepNode], args=None, own_signals: bool = False) -> int:
    """Create the node, spin it until it is done or interrupted, and return the process exit code.

    `own_signals`: the node installs its own SIGINT/SIGTERM handlers (the recorder drains and closes its
    file instead of letting rclpy tear the context down under it). Otherwise the first signal asks the spin
    to end (`StopOnSignal`; a second raises KeyboardInterrupt): rclpy's own handler raised KeyboardInterrupt
    inside whichever callback ran, which the executor logged as `[FATAL] Exception in 'timers' callback`.
    """
    dump_stacks_on_request()
    if die_with_launcher():
        return EXIT_INTERRUPTED
    dds_profile.use_fast_announcements()
    if not _init_rclpy(args):
        return EXIT_BAD_INPUT
    with contextlib.nullcontext(None) if own_signals else StopOnSignal() as stop:
        return _run(factory, lambda: False if stop is None else stop.requested())


def _run(factory: Callable[[], LockstepNode], interrupted: Callable[[], bool]) -> int:
    """run_node's body, rclpy started: build, spin until done or `interrupted()`, close, release."""
    executor = rclpy.experimental.EventsExecutor()
    node, code = None, EXIT_INTERNAL   # the code an exception that escapes (a callback's failure) leaves
    try:
        node = factory()
        executor.add_node(node)
        if node.ends_with_run and launcher_pid(os.environ) is None:
            node.end_after_run()
        node.on_built()
        spin_until_done(executor, node, interrupted)
        code = node.exit_code if node.done else node.exit_code_when_stopped()
    except NodeStartError as err:
        print(f"error: {err}", file=sys.stderr)
        code = err.exit_code
    except (KeyboardInterrupt, ExternalShutdownException):
        code = _stopped_code(node)
    except Exception:
        if rclpy.ok():
            raise
        code = _stopped_code(node)   # SIGINT/SIGTERM shut rclpy down while a callback was publishing
    finally:
        if node is not None:
            node.close()
        announce_exit_code(code)
        release_middleware(executor, [] if node is None else [node])
    return code


def _init_rclpy(args) -> bool:
    """rclpy.init without its signal handlers; False, said on stderr, when it refuses the arguments (a
    malformed --params-file)."""
    try:
        rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    except Exception as err:
        print(f"error: cannot start: {err}", file=sys.stderr)
        return False
    return True


def _stopped_code(node: LockstepNode | None) -> int:
    """A stop signal's exit code: 130 before the node was built, else the node's own (the sim's says whether
    its run had ended)."""
    return EXIT_INTERRUPTED if node is None else node.exit_code_when_stopped()


def release_middleware(executor, nodes) -> None:
    """The executor, then the nodes' entities, then rclpy. In this order: destroyed the other way round, a
    publisher's QoS event outlived its publisher (its destruction waits while the executor holds it) and
    freeing it later hung the process in the executor's shutdown (its stack dump showed it there)."""
    executor.shutdown()
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown()


def main_for(factory: Callable[[], LockstepNode], own_signals: bool = False) -> Callable[[], None]:
    """A console-script entry point for `factory`."""
    def main(args=None):
        try:
            code = run_node(factory, args, own_signals)
        except Exception:   # a callback's failure: the node failed (its traceback is for its log)
            traceback.print_exc()
            code = 1
        # The node is closed (its participant, the bag). Python's own teardown would take a second or two
        # under load, with the default SIGTERM action back: the launcher's stop signal then would kill the
        # process and lose its exit code.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(process_exit_code(code))
    main.node_factory = factory   # the composed mode builds the same node in its own process
    return main


class ReferenceAheadNode(LockstepNode):
    """A reference publisher one step ahead of /clock (the trajectory is known in advance).

    When /clock announces t_k it sends the reference of t_{k+1} (and at the first step of t_k too), so the
    controllers hold it before the state of t_{k+1} arrives: the reference hop leaves the critical path.
    Subclasses call `start_reference(Ts)` and implement `publish_reference(t_ns)`.
    """

    def start_reference(self, Ts: float) -> None:
        self._ts_ns = int(round(Ts * 1e9))
        self._sent_first = False
        self.subscribe_clock(self._on_clock)

    def publish_reference(self, t_ns: int) -> None:
        raise NotImplementedError

    def _on_clock(self, t_ns: int) -> None:
        if not self._sent_first:
            self.publish_reference(t_ns)
            self._sent_first = True
        self.publish_reference(t_ns + self._ts_ns)
