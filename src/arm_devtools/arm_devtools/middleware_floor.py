"""The middleware's ceiling for our lockstep loop: the stack's processes, topics, QoS, message sizes and
executor loop, with every computation taken out. Run:
    eval "$(./arm env)"; python -m arm_devtools.middleware_floor [--seconds 10]

Each role is a process of its own (this file, started with `--role`) that answers its inputs with
pre-encoded CDR bytes of the real message sizes, joined by stamp as the real nodes are:
    sim -> /clock, /joint_states; reference: /clock -> /arm/reference (one step ahead);
    lqr_pid: /joint_states + /arm/reference -> feedback; feedforward: /arm/reference -> feedforward;
    current_driver: /joint_states + feedback + feedforward -> /arm/motor_command -> sim;
    recorder: subscribes to all of them (raw, KEEP_ALL) and writes nothing.
Variants: the full topology; without the recorder; the 3-process critical chain alone (sim, lqr_pid, driver);
the full topology on best-effort volatile QoS; every role a node of one process on one EventsExecutor
(the composed layout's ceiling); and the roles in the processes of `layout=containers` (sim and driver, the
controllers, the recorder). The messages have flex2's sizes, or with `--joints`, `--motors` and `--command` those
of another arm (`arm bench --scenario` passes its scenario's; with `--command zoh` /arm/motor_command carries
the bytes of /arm/motor_current). With ROS_DOMAIN_ID set, every variant runs on that domain. Prints steps/s and
CPU µs per step of each process: figures, never pass/fail. What `arm bench`'s distributed run costs beyond these is
our code.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from arm_common.errors import EXIT_BAD_INPUT

ROLES = {  # role: (subscriptions, publications)
    "sim": (("/arm/motor_command",), ("/clock", "/joint_states")),
    "reference": (("/clock",), ("/arm/reference",)),
    "lqr_pid": (("/joint_states", "/arm/reference"), ("/arm/current/feedback",)),
    "feedforward": (("/arm/reference",), ("/arm/current/feedforward",)),
    "current_driver": (("/joint_states", "/arm/current/feedback", "/arm/current/feedforward"),
                       ("/arm/motor_command",)),
    "recorder": (("/clock", "/joint_states", "/arm/reference", "/arm/current/feedback",
                  "/arm/current/feedforward", "/arm/motor_command"), ()),
}
VARIANTS = {
    "full": (tuple(ROLES), "reliable"),
    "no_recorder": (("sim", "reference", "lqr_pid", "feedforward", "current_driver"), "reliable"),
    "chain_only": (("sim", "lqr_pid", "current_driver"), "reliable"),
    "full_best_effort": (tuple(ROLES), "best_effort"),
    "composed": (tuple(ROLES), "reliable"),   # every role a node of one process
    "containers": (tuple(ROLES), "reliable"),   # the roles grouped as `layout=containers` groups the nodes
}
# Variants whose roles share processes (every other variant: a process per role), as the layouts place nodes.
GROUPS = {"composed": (tuple(ROLES),),
          "containers": (("sim", "current_driver"), ("reference", "lqr_pid", "feedforward"), ("recorder",))}


@dataclass(frozen=True)
class Shape:
    """What sets the messages' sizes: the state's joints, the driven motors (None: flex2's) and the command's
    mode (policy: the labelled law, 2n + 2nm + m entries for n joints and m motors; zoh: a current per motor)."""
    joints: tuple[str, ...] | None = None
    motors: tuple[str, ...] | None = None
    command: str = "policy"

    def names(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """(joints, motors), flex2's where not given."""
        from arm_flex2.model import JOINT_NAMES, MOTOR_NAMES
        return tuple(self.joints or JOINT_NAMES), tuple(self.motors or MOTOR_NAMES)

    def argv(self) -> list[str]:
        """The options that give a role process this shape."""
        given = [("--joints", self.joints), ("--motors", self.motors)]
        return [a for option, names in given if names for a in (option, ",".join(names))] + ["--command",
                                                                                              self.command]


def payloads(shape: Shape = Shape()) -> dict[str, object]:
    """Encoders of each topic at the real sizes of a run of that shape, stamped per step."""
    import numpy as np

    from arm_common import cdr, messages
    from arm_common.motor_law import MotorLaw
    joints, motors = shape.names()
    x = np.zeros(2 * len(joints))
    law = MotorLaw(current=np.zeros(len(motors)), gain=np.zeros((len(motors), x.size)), reference=x,
                   reference_rate=x, current_limit=np.inf)
    if shape.command == "policy":
        command = lambda t: messages.law_message(t, joints, motors, law)
    else:   # the controller's feedback and the driver's command: a current per motor
        command = lambda t: messages.joint_state(t, motors, effort=law.current)
    return {"/clock": cdr.encode_clock,
            "/joint_states": lambda t: messages.state_message(t, joints, x, np.zeros(len(joints))),
            "/arm/reference": lambda t: messages.reference_message(t, joints, x, x),
            "/arm/current/feedback": command,
            "/arm/current/feedforward": lambda t: messages.joint_state(t, motors, effort=law.current),
            "/arm/motor_command": command}


TS_NS = 1_000_000   # the loop's period [ns]


def inputs(role: str, members) -> tuple[str, ...]:
    """The topics `role` reads that a member of the run sends (a missing role's topic is not waited for)."""
    return tuple(t for t in ROLES[role][0] if any(t in ROLES[m][1] for m in members))


def readers(role: str, members) -> dict[str, int]:
    """How many members other than the sim read each topic `role` sends: what its start waits for."""
    return {t: sum(t in ROLES[m][0] for m in members if m != "sim") for t in ROLES[role][1]}


class Responder:
    """A role's answers on `node`: the sim steps the loop (`start()`, then a step per command, until `seconds`),
    the recorder only reads, every other role answers once every input of a stamp has arrived.

    Parameters
    ----------
    node : arm_common.node_runtime.LockstepNode
        The role's node (done once the sim has stepped for `seconds`).
    message_type : type
        The message class every endpoint is made with (the bytes are what counts).
    encode : dict
        topic -> a function of the stamp [ns] giving that topic's CDR bytes (`payloads()`).
    """

    def __init__(self, node, role: str, members, seconds: float, encode: dict, qos, message_type):
        self.node, self.role, self.members, self.seconds, self.encode = node, role, members, seconds, encode
        self.inputs = inputs(role, members)
        self.publishers = {t: node.create_publisher(message_type, t, qos) for t in ROLES[role][1]}
        self.pending: dict[int, set] = {}
        self.k, self.t0 = 0, None
        for topic in self.inputs:
            node.create_subscription(message_type, topic, lambda raw, tp=topic: self.on_message(tp, raw), qos,
                                     raw=True)

    def send(self, t_ns: int) -> None:
        """Every output of the step at `t_ns` (the reference's one step ahead)."""
        for topic, pub in self.publishers.items():
            pub.publish(self.encode[topic](t_ns + TS_NS if self.role == "reference" else t_ns))

    def on_message(self, topic: str, raw: bytes) -> None:
        from arm_common import cdr
        t = cdr.stamp_of(raw)
        if self.role == "sim":
            self.on_command(t)
        elif self.role != "recorder":
            got = self.pending.setdefault(t, set())
            got.add(topic)
            if got >= set(self.inputs):
                del self.pending[t]
                if self.role == "reference" and t == 0:   # the reference of step 0 itself, before step 1's
                    self.publishers["/arm/reference"].publish(self.encode["/arm/reference"](0))
                self.send(t)

    def on_command(self, t: int) -> None:
        """The sim: the command of its step moves it on; after `seconds` it prints its figures and is done."""
        if t != self.k * TS_NS:
            return
        self.k += 1
        if time.monotonic() - self.t0 >= self.seconds:
            print(json.dumps({"steps": self.k, "wall_s": time.monotonic() - self.t0, "cpu_s": time.process_time()}),
                  flush=True)
            self.node.done = True
            return
        self.send(self.k * TS_NS)

    def ready(self) -> bool:
        """Every reader of its outputs matched, a command publisher there, and every member in the graph."""
        wanted = readers(self.role, self.members)
        return (all(self.publishers[t].get_subscription_count() >= n for t, n in wanted.items())
                and self.node.count_publishers("/arm/motor_command") >= 1
                and len(set(self.node.get_node_names()) & set(self.members)) == len(self.members))

    def start(self) -> None:
        self.t0 = time.monotonic()
        self.send(0)


def role_node(role: str, variant: str, seconds: float, encode: dict, qos):
    """The role's node, answering its inputs; the sim's node also gets `ready()` and `start()`."""
    from sensor_msgs.msg import JointState

    from arm_common.node_runtime import LockstepNode
    node = LockstepNode(role)
    # Any topic type will do for the bytes; JointState is what most of them are.
    responder = Responder(node, role, VARIANTS[variant][0], seconds, encode, qos, JointState)
    node.ready, node.start = responder.ready, responder.start
    return node


def run_roles(roles: list[str], variant: str, seconds: float, shape: Shape = Shape()) -> int:
    """The given roles as nodes of this process, on one EventsExecutor (one role: a process per node)."""
    import rclpy
    import rclpy.experimental
    import rclpy.signals
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    from arm_common.node_runtime import RUN_QOS, spin_until_done
    qos = RUN_QOS if VARIANTS[variant][1] == "reliable" else QoSProfile(
        reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE,
        history=HistoryPolicy.KEEP_LAST, depth=100)
    from arm_common import dds_profile
    dds_profile.use_fast_announcements()   # as every process of the stack
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    encode = payloads(shape)
    executor = rclpy.experimental.EventsExecutor()
    nodes = {r: role_node(r, variant, seconds, encode, qos) for r in roles}
    for node in nodes.values():
        executor.add_node(node)
    main = nodes.get("sim") or next(iter(nodes.values()))
    signal.signal(signal.SIGINT, lambda *_: setattr(main, "done", True))
    if "sim" in nodes:
        wait_until = time.monotonic() + 30
        while time.monotonic() < wait_until and not main.ready():
            executor.spin_once(timeout_sec=0.05)
        t_settle = time.monotonic() + 1.0   # let the others' own matching settle
        while time.monotonic() < t_settle:
            executor.spin_once(timeout_sec=0.05)
        main.start()
    spin_until_done(executor, main)
    executor.shutdown()
    rclpy.try_shutdown()
    return 0


def process_name(group: tuple[str, ...]) -> str:
    """As the launcher names processes: the role, `composed` for every role, else the roles joined by '+'."""
    return group[0] if len(group) == 1 else "composed" if set(group) == set(ROLES) else "+".join(group)


def groups_of(variant: str) -> tuple[tuple[str, ...], ...]:
    """The processes of a variant, each a tuple of roles."""
    return GROUPS.get(variant) or tuple((r,) for r in VARIANTS[variant][0])


def start_processes(variant: str, seconds: float, env: dict, logs: Path, shape: Shape = Shape()) -> tuple[dict, str]:
    """A process per group of the variant (this module with `--role`), the sim's stdout piped for its figures;
    (the processes by name, the sim's process's name)."""
    groups = groups_of(variant)
    sim = process_name(next(g for g in groups if "sim" in g))
    procs = {}
    for group in groups:
        name = process_name(group)
        argv = [sys.executable, "-m", "arm_devtools.middleware_floor", "--role", ",".join(group), "--variant", variant,
                "--seconds", str(seconds), *shape.argv()]
        procs[name] = subprocess.Popen(argv, env=env, start_new_session=True, text=True,
                                       stdout=subprocess.PIPE if name == sim else subprocess.DEVNULL,
                                       stderr=open(logs / f"{name}.log", "w"))
    return procs, sim


def stop_processes(procs: dict) -> None:
    """SIGINT to every process still there, SIGKILL to one that does not end within 10 s."""
    for p in procs.values():
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
    for p in procs.values():
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)


def run_variant(variant: str, seconds: float, shape: Shape = Shape()) -> dict:
    """One variant's steps/s and each process's CPU per step, on the caller's ROS_DOMAIN_ID or a leased one."""
    from arm_bringup.domain_lease import DomainLease
    from arm_bringup.process_plan import node_environment
    from arm_bringup.run_process import process_cpu_s
    given = os.environ.get("ROS_DOMAIN_ID")   # a domain the caller chose, else a free one of ours
    lease = DomainLease(int(given), exact=True) if given else DomainLease()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            procs, sim = start_processes(variant, seconds, node_environment(lease.domain), Path(tmp),
                                          shape)
            try:
                out, _ = procs[sim].communicate(timeout=seconds + 90)
                cpu = {r: process_cpu_s(p.pid) for r, p in procs.items() if r != sim and p.poll() is None}
            finally:
                stop_processes(procs)
    finally:
        lease.release()
    result = json.loads(out.strip().splitlines()[-1])
    cpu[sim] = result["cpu_s"]
    return {"variant": variant, "steps_per_s": round(result["steps"] / result["wall_s"], 1),
            "cpu_us_per_step": {r: round(1e6 * c / result["steps"]) for r, c in cpu.items()}}


def names_option(text: str | None, option: str) -> tuple[str, ...] | None:
    """A comma-separated list of names (None: not given); ValueError in one line for an empty one."""
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(","))
    if not all(names):
        raise ValueError(f"{option} = {text!r} is invalid: allowed one or more comma-separated names, none empty")
    return names


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0, help="wall seconds of stepping per variant")
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--joints", help="the state's joints, comma-separated (default flex2's: link1,link2,motor1,"
                    "motor2)")
    ap.add_argument("--motors", help="the driven motors, comma-separated (default flex2's: motor1,motor2)")
    ap.add_argument("--command", choices=("policy", "zoh"), default="policy",
                    help="the command's mode: the labelled law, or a current per motor")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--role", help=argparse.SUPPRESS)   # comma-separated roles of one process
    ap.add_argument("--variant", help=argparse.SUPPRESS)
    return ap


def main(argv=None) -> int:
    """The ceilings as text, or with --json as one JSON list; 2 for a bad list of names."""
    a = parser().parse_args(argv)
    try:
        shape = Shape(names_option(a.joints, "--joints"), names_option(a.motors, "--motors"), a.command)
    except ValueError as err:
        print(f"middleware_floor: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if a.role:
        return run_roles(a.role.split(","), a.variant, a.seconds, shape)
    results = [run_variant(v, a.seconds, shape) for v in a.variants]
    if a.json:
        print(json.dumps(results))
        return 0
    for r in results:
        print(f"{r['variant']:17s} {r['steps_per_s']:8.0f} steps/s   CPU µs/step (startup included): "
              f"{r['cpu_us_per_step']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
