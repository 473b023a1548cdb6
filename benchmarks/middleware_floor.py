"""The middleware's ceiling for our lockstep loop: the stack's processes, topics, QoS, message sizes and
executor loop, with every computation taken out. Run:
    eval "$(./arm env)"; python benchmarks/middleware_floor.py [--seconds 10]

Each role is a process of its own (this file, started with `--role`) that answers its inputs with
pre-encoded CDR bytes of the real message sizes, joined by stamp as the real nodes are:
    sim -> /clock, /joint_states; reference: /clock -> /arm/reference (one step ahead);
    lqr_pid: /joint_states + /arm/reference -> feedback; feedforward: /arm/reference -> feedforward;
    current_driver: /joint_states + feedback + feedforward -> /arm/motor_command -> sim;
    recorder: subscribes to all of them (raw, KEEP_ALL) and writes nothing.
Variants: the full topology; without the recorder; the 3-process critical chain alone (sim, lqr_pid, driver);
the full topology on best-effort volatile QoS; every role a node of one process on one EventsExecutor
(the composed layout's ceiling); and the roles in the processes of `layout=containers` (sim and driver, the
controllers, the recorder). With ROS_DOMAIN_ID set, every variant runs on that domain. Prints steps/s and CPU µs per step of each process:
figures, never pass/fail. What `arm bench`'s distributed run costs beyond these is our code.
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
from pathlib import Path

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


def payloads() -> dict[str, object]:
    """Encoders of each topic at the real sizes (flex2 policy mode), stamped per step."""
    import numpy as np

    from arm_common import cdr, messages
    from arm_common.motor_law import MotorLaw
    from arm_models.flex2.model import JOINT_NAMES, MOTOR_NAMES
    x, law = np.zeros(8), MotorLaw(current=np.zeros(2), gain=np.zeros((2, 8)), reference=np.zeros(8),
                                   reference_rate=np.zeros(8), current_limit=np.inf)
    return {"/clock": cdr.encode_clock,
            "/joint_states": lambda t: messages.state_message(t, JOINT_NAMES, x, np.zeros(4)),
            "/arm/reference": lambda t: messages.reference_message(t, JOINT_NAMES, x, x),
            "/arm/current/feedback": lambda t: messages.law_message(t, JOINT_NAMES, MOTOR_NAMES, law),
            "/arm/current/feedforward": lambda t: messages.joint_state(t, MOTOR_NAMES, effort=np.zeros(2)),
            "/arm/motor_command": lambda t: messages.law_message(t, JOINT_NAMES, MOTOR_NAMES, law)}


def role_node(role: str, variant: str, seconds: float, encode: dict, qos):
    """The role's node, answering its inputs; the sim's node also gets `start()`."""
    from sensor_msgs.msg import JointState

    from arm_common import cdr
    from arm_common.node_runtime import LockstepNode
    members = VARIANTS[variant][0]
    subs, pubs = ROLES[role]
    subs = tuple(t for t in subs if any(t in ROLES[m][1] for m in members))   # inputs someone in the run sends
    node = LockstepNode(role)
    # Any topic type will do for the bytes; JointState is what most of them are.
    publishers = {t: node.create_publisher(JointState, t, qos) for t in pubs}
    pending: dict[int, set] = {}
    ts = 1_000_000
    state = {"k": 0, "t0": None}

    def send(t_ns):
        for topic, pub in publishers.items():
            pub.publish(encode[topic](t_ns + ts if role == "reference" else t_ns))

    def on_message(topic, raw):
        t = cdr.stamp_of(raw)
        if role == "sim":
            if t != state["k"] * ts:
                return
            state["k"] += 1
            if time.monotonic() - state["t0"] >= seconds:
                print(json.dumps({"steps": state["k"], "wall_s": time.monotonic() - state["t0"],
                                  "cpu_s": time.process_time()}), flush=True)
                node.done = True
                return
            send(state["k"] * ts)
            return
        if role == "recorder":
            return
        got = pending.setdefault(t, set())
        got.add(topic)
        if got >= set(subs):
            del pending[t]
            if role == "reference" and t == 0:
                publishers["/arm/reference"].publish(encode["/arm/reference"](0))
            send(t)

    for topic in subs:
        node.create_subscription(JointState, topic, lambda raw, tp=topic: on_message(tp, raw), qos, raw=True)

    def ready() -> bool:
        readers = {t: sum(t in ROLES[m][0] for m in members if m != "sim") for t in pubs}
        return (all(publishers[t].get_subscription_count() >= n for t, n in readers.items())
                and node.count_publishers("/arm/motor_command") >= 1
                and len(set(node.get_node_names()) & set(members)) == len(members))

    def start():
        state["t0"] = time.monotonic()
        send(0)
    node.ready, node.start = ready, start
    return node


def run_roles(roles: list[str], variant: str, seconds: float) -> int:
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
    encode = payloads()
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


def run_variant(variant: str, seconds: float) -> dict:
    from arm_bringup.launcher import DomainLease, node_environment, process_cpu_s
    given = os.environ.get("ROS_DOMAIN_ID")   # a domain the caller chose, else a free one of ours
    lease = DomainLease(int(given), exact=True) if given else DomainLease()
    env = node_environment(lease.domain)
    groups = GROUPS.get(variant) or tuple((r,) for r in VARIANTS[variant][0])
    sim = process_name(next(g for g in groups if "sim" in g))
    procs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for group in groups:
            name = process_name(group)
            procs[name] = subprocess.Popen([sys.executable, __file__, "--role", ",".join(group), "--variant", variant,
                                            "--seconds", str(seconds)], env=env, start_new_session=True,
                                           stdout=subprocess.PIPE if name == sim else subprocess.DEVNULL,
                                           stderr=open(Path(tmp) / f"{name}.log", "w"), text=True)
        try:
            out, _ = procs[sim].communicate(timeout=seconds + 90)
            cpu = {r: process_cpu_s(p.pid) for r, p in procs.items() if r != sim and p.poll() is None}
        finally:
            for role, p in procs.items():
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGINT)
            for p in procs.values():
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
    lease.release()
    result = json.loads(out.strip().splitlines()[-1])
    steps = result["steps"]
    cpu[sim] = result["cpu_s"]
    return {"variant": variant, "steps_per_s": round(steps / result["wall_s"], 1),
            "cpu_us_per_step": {r: round(1e6 * c / steps) for r, c in cpu.items()}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0, help="wall seconds of stepping per variant")
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--role", help=argparse.SUPPRESS)   # comma-separated roles of one process
    ap.add_argument("--variant", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.role:
        return run_roles(a.role.split(","), a.variant, a.seconds)
    results = [run_variant(v, a.seconds) for v in a.variants]
    if a.json:
        print(json.dumps(results))
        return 0
    for r in results:
        print(f"{r['variant']:17s} {r['steps_per_s']:8.0f} steps/s   CPU µs/step (startup included): "
              f"{r['cpu_us_per_step']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
