"""flex1 recordings for its tests: the twin's run written as the stack writes it, and Recordings of known
arrays."""
from pathlib import Path

import numpy as np

from arm_analysis.recording import Recording
from arm_common.cdr import encode_joint_state
from arm_flex1.controller import controller_from_config
from arm_flex1.model import JOINT_NAMES, MOTOR_NAMES
from arm_flex1.plant import plant_from_config
from arm_flex1.system import SYSTEM
from known_bags import open_bag, write_run

SETTINGS = {"setpoint": 0.8, "duration": 1.0}
TOPICS = {"/joint_states": "sensor_msgs/msg/JointState", "/arm/motor_current": "sensor_msgs/msg/JointState",
          "/arm/controller_design": "std_msgs/msg/String"}


def write_twin_bag(bag_dir, settings=SETTINGS, loop=False):
    """The twin's states and currents as the sim and the driver publish them; the driver also answers the last state
    (never applied), and the sim re-sends state 10 (a copy); with `loop`, a /arm/loop_timing series of varied
    latencies and periods, as a real-time run records it."""
    nodes = SYSTEM.resolve(settings)
    run = SYSTEM.load("twin")(nodes)
    cfg = {n.name: n.params for n in nodes}
    plant = plant_from_config(cfg["sim"])
    _, design = controller_from_config(cfg["flex1_controller"])
    writer = open_bag(bag_dir, {**TOPICS, **({"/arm/loop_timing": "sensor_msgs/msg/JointState"} if loop else {})})
    write_run(writer, "flex1-step", "flex1", settings, cfg, design)
    currents = np.append(run.current[:, 0], design["i_star"])
    for k, x in enumerate(run.x):
        t_ns, log = int(round(run.t[k] * 1e9)), 10 + 3 * k
        position, velocity, effort = plant.measure(x, run.current[k - 1] if k else np.zeros(1))
        state = encode_joint_state(t_ns, JOINT_NAMES, position, velocity, effort)
        for copy in range(2 if k == 10 else 1):
            writer.write("/joint_states", state, log + copy, log + copy)
        writer.write("/arm/motor_current", encode_joint_state(t_ns, MOTOR_NAMES, effort=[currents[k]]), log + 2,
                     log + 2)
        if loop:
            timing = [1e-4 * (k % 7), 1e-6 * (k % 5), 0.01 + 1e-5 * (k % 3 - 1), float(k % 11 == 0)]
            writer.write("/arm/loop_timing", encode_joint_state(t_ns, ("latency_s", "tick_late_s", "period_s", "held"),
                                                                effort=timing), log + 2, log + 2)
    writer.close()
    return run, design


def recording(t_ns, q, current=None, design=None, run_info=None, diagnostics=(), extra=None):
    """A Recording of flex1's topics made of known arrays (q: (n, 2) link and motor angles)."""
    raw = {"/joint_states": [encode_joint_state(int(t), JOINT_NAMES, qk, np.zeros(2), np.zeros(2))
                             for t, qk in zip(t_ns, q)]}
    types = {"/joint_states": "sensor_msgs/msg/JointState"}
    if current is not None:
        raw["/arm/motor_current"] = [encode_joint_state(int(t), MOTOR_NAMES, effort=[i]) for t, i in zip(t_ns, current)]
        types["/arm/motor_current"] = "sensor_msgs/msg/JointState"
    for topic, messages in (extra or {}).items():
        raw[topic], types[topic] = messages, "sensor_msgs/msg/JointState"
    return Recording(Path("/nowhere/run"), run_info=run_info or {}, design=design, diagnostics=list(diagnostics),
                     topic_types=types, raw=raw)


T_NS = np.arange(11) * 100_000_000                 # 0 … 1 s
LINK = np.array([0.0, 0.3, 0.6, 0.8, 0.9, 0.95, 0.98, 1.0, 1.0, 1.0, 1.0])
Q = np.column_stack([LINK, LINK + 0.05])
CURRENT = np.linspace(2.0, 0.5, 11)
DESIGN = {"controller": "lqr_gravity_ff", "setpoint": 1.0, "i_star": 0.5, "K": [1.23456, 2.0, 3.0, 4.0],
          "Q": [100.0, 1.0, 1.0, 0.01], "R": 1.0, "closed_loop_poles": [[-1.0, 2.0], [-3.5, 0.0]]}


def realtime_recording(settings=None):
    """flex1's twin of `settings` (default: 0.5 s at Ts = 10 ms) recorded as a real-time run: every step on time."""
    from arm_common.system import simulate
    settings = settings or {"setpoint": 1.0, "duration": 0.5, "Ts": 0.01}
    twin = simulate("flex1", settings)
    t_ns = np.round(twin.t * 1e9).astype(np.int64)
    timing = [encode_joint_state(int(t), ("latency_s", "tick_late_s", "period_s", "held"),
                                 effort=[1e-4, 1e-5, 0.01, 0.0]) for t in t_ns]
    return recording(t_ns, twin.x[:, 0::2], np.append(twin.current[:, 0], np.nan), DESIGN,
                     {"settings": settings, "nodes": {"sim": {"Ts": 0.01}}}, extra={"/arm/loop_timing": timing})
